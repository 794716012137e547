"""Imitation: behaviour cloning (TorchRL's BCLoss) with DAgger relabelling of the student's own states.

The env labels every state with its expert's action (``expert_action`` beside the observation, from
tasks with ``has_expert``). Each collected step is stored as (observation, expert action) in one
growing dataset (DAgger aggregates all iterations) and the student regresses on it. Who drives
while collecting is a per-step coin: the expert with probability beta, else the student, with
beta = beta_start x beta_decay^iteration (beta = 1 throughout is plain behaviour cloning from
demonstrations; decaying beta moves collection onto the states the student itself reaches).
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import BCLoss

from torchrl_nav.algos.base import (
    COMMON_KEYS,
    REPLAY_KEYS,
    Agent,
    ReplayBufferState,
    adam,
)
from torchrl_nav.errors import ConfigError
from torchrl_nav.models.heads import obs_dim
from torchrl_nav.models.mlp import mlp
from torchrl_nav.numerics import backward_and_step
from torchrl_nav.schema import Choice, Float


class ExpertMixer(TensorDictModuleBase):
    """Replaces the student's ``action`` by the ``expert_action`` with probability ``beta`` per env and
    step, then adds Gaussian noise of std ``noise`` (clipped to [-1, 1]). ``beta`` is a buffer, so it
    travels to collector workers with the policy weights."""

    in_keys = ["action", "expert_action"]
    out_keys = ["action"]

    def __init__(self, beta: float, noise: float):
        super().__init__()
        self.register_buffer("beta", torch.tensor(float(beta)))
        self.noise = float(noise)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        student, expert = td["action"], td["expert_action"]
        use_expert = torch.rand(student.shape[:-1] + (1,), device=student.device) < self.beta
        action = torch.where(use_expert, expert, student)
        if self.noise > 0:
            action = action + self.noise * torch.randn_like(action)
        td["action"] = action.clamp(-1.0, 1.0)
        return td


class BetaSchedule:
    """The DAgger mixing schedule's position; a checkpoint component."""

    def __init__(self, mixer: ExpertMixer, start: float, decay: float, minimum: float):
        self.mixer, self.start, self.decay, self.minimum = mixer, start, decay, minimum
        self.iteration = 0
        self.apply()

    def apply(self) -> None:
        self.mixer.beta.fill_(max(self.minimum, self.start * self.decay**self.iteration))

    def step(self) -> None:
        self.iteration += 1
        self.apply()

    def state_dict(self) -> dict:
        return {"iteration": self.iteration}

    def load_state_dict(self, state: dict) -> None:
        self.iteration = int(state["iteration"])
        self.apply()


class ImitationAgent(Agent):
    name = "imitation"
    on_policy = False
    config_keys = {
        **COMMON_KEYS,
        **REPLAY_KEYS,
        "lr": Float(gt=0),
        "loss_function": Choice("l2", "l1", "smooth_l1"),
        "beta_start": Float(ge=0, le=1),
        "beta_decay": Float(ge=0, le=1),
        "beta_min": Float(ge=0, le=1),
        "noise_std": Float(ge=0),
    }

    def __init__(self, cfg, env):
        if "expert_action" not in env.observation_spec.keys():
            raise ConfigError(
                "algo.name",
                "imitation",
                f"env {env.task.name} has no expert to imitate; "
                "imitation runs on tasks whose states the expert labels (maze)",
            )
        label = getattr(getattr(env.task, "expert_params", None), "label", "always")
        if label != "always":
            raise ConfigError("env.expert.label", label, "imitation learns from every state: use always")
        for key in ("beta_start", "beta_decay", "beta_min"):
            if not 0.0 <= float(cfg[key]) <= 1.0:
                raise ConfigError(f"algo.{key}", cfg[key], "it must be in [0, 1]")
        self.cfg = cfg
        net = nn.Sequential(mlp(obs_dim(env), env.action_spec.shape[-1], cfg.hidden, cfg.activation), nn.Tanh())
        self.actor = TensorDictModule(net, in_keys=["observation"], out_keys=["action"])
        self.loss = BCLoss(self.actor, loss_function=cfg.loss_function)
        self.optimizer = adam([(self.loss.parameters(), cfg.lr)])
        self.mixer = ExpertMixer(cfg.beta_start, cfg.noise_std)
        self.schedule = BetaSchedule(self.mixer, cfg.beta_start, cfg.beta_decay, cfg.beta_min)
        self.dataset = TensorDictReplayBuffer(
            storage=LazyTensorStorage(int(cfg.buffer_size)), batch_size=int(cfg.batch_size)
        )
        self.policy = TensorDictSequential(self.actor, self.mixer)
        self.eval_policy = self.actor

    def update(self, batch: TensorDictBase) -> dict[str, float]:
        flat = batch.reshape(-1)
        # the label is the expert's action in the state the step started from, whoever drove
        self.dataset.extend(
            TensorDict(observation=flat["observation"], action=flat["expert_action"], batch_size=flat.batch_size)
        )
        n_updates = max(1, round(flat.numel() * self.cfg.utd_ratio))
        total = 0.0
        for _ in range(n_updates):
            loss = self.loss(self.dataset.sample())["loss_bc"]
            backward_and_step(self.optimizer, loss, self.loss.parameters(), self.cfg.grad_clip, "the imitation loss")
            total += float(loss.detach())
        beta = float(self.mixer.beta)
        self.schedule.step()
        return {"loss_bc": total / n_updates, "beta": beta, "dataset": float(len(self.dataset))}

    def components(self):
        return {
            "loss": self.loss,
            "optimizer": self.optimizer,
            "schedule": self.schedule,
            "replay_buffer": ReplayBufferState(self.dataset),
        }
