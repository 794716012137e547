"""What every algorithm gives the training loop: policies, an update step, checkpoint parts.

An algorithm builds its networks from the env's specs and never imports a task.
"""

from __future__ import annotations

from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import LossModule, SoftUpdate

from torchrl_nav.algos.multistep import NStep
from torchrl_nav.models.mlp import ACTIVATIONS
from torchrl_nav.numerics import backward_and_step
from torchrl_nav.schema import Choice, Float, Int, Key, List, Str


def scaled_reward(batch: TensorDictBase, scale: float) -> TensorDictBase:
    """A shallow copy whose ("next", "reward") is multiplied by ``scale`` (logged returns stay raw)."""
    if scale == 1.0:
        return batch
    batch = batch.copy()
    batch["next"] = batch["next"].copy()
    batch["next", "reward"] = batch["next", "reward"] * scale
    return batch


def adam(groups: list[tuple[Any, float]]) -> torch.optim.Adam:
    """One Adam with a learning rate per parameter group."""
    return torch.optim.Adam([{"params": list(p), "lr": lr} for p, lr in groups])


# the algo.* keys every algorithm reads; each agent class adds its own in ``config_keys``
COMMON_KEYS: dict[str, Key] = {
    "name": Str(),
    "total_frames": Int(ge=1),
    "frames_per_batch": Int(ge=1),
    "grad_clip": Float(gt=0, nullable=True, doc="no clipping"),
    "hidden": List(Int(ge=1)),
    "activation": Choice(*ACTIVATIONS),
}
RETURN_KEYS: dict[str, Key] = {"gamma": Float(ge=0, le=1), "reward_scale": Float(gt=0)}
REPLAY_KEYS: dict[str, Key] = {  # the replay buffer and update schedule (OffPolicyAgent, imitation)
    "buffer_size": Int(ge=1),
    "batch_size": Int(ge=1),
    "utd_ratio": Float(gt=0),
}
OFF_POLICY_KEYS: dict[str, Key] = {
    **COMMON_KEYS,
    **RETURN_KEYS,
    **REPLAY_KEYS,
    "warmup_frames": Int(ge=0),
    "n_step": Int(ge=1),
    "tau": Float(gt=0, le=1),
}


class Agent:
    """Base of the algorithms: ``policy`` explores (collectors run it), ``eval_policy`` is
    deterministic, ``update(batch)`` learns from one collected batch and returns scalar losses."""

    name = "agent"
    on_policy = True
    config_keys: dict[str, Key] = COMMON_KEYS  # every algo.* key it reads, with its type and range
    policy: TensorDictModuleBase
    eval_policy: TensorDictModuleBase

    def update(self, batch: TensorDictBase) -> dict[str, float]:
        raise NotImplementedError

    def components(self) -> dict[str, Any]:
        """Objects with state_dict/load_state_dict that a checkpoint must hold."""
        raise NotImplementedError


class ReplayBufferState:
    """A replay buffer as a checkpoint component that saves only its filled rows.

    The storage is preallocated to capacity, so its own state_dict would write the
    whole capacity (168 MB for a 1M-frame drone2d buffer holding 30k frames).  The
    rows are saved oldest first and re-inserted with ``extend``, which keeps the
    buffer's first-in-first-out eviction order.
    """

    def __init__(self, buffer: TensorDictReplayBuffer):
        self.buffer = buffer

    def state_dict(self) -> dict:
        n = len(self.buffer)
        if not n:
            return {"rows": {}, "count": 0}
        capacity = self.buffer.storage.max_size
        start = self.buffer.write_count % capacity if self.buffer.write_count > capacity else 0
        order = torch.cat([torch.arange(start, n), torch.arange(0, start)])
        rows = self.buffer.storage[order].exclude("index", "_weight")
        return {"rows": rows.flatten_keys("/").to_dict(), "count": n}

    def load_state_dict(self, state: dict) -> None:
        self.buffer.empty()
        if state["count"]:
            rows = TensorDict(dict(state["rows"]), batch_size=[int(state["count"])])
            self.buffer.extend(rows.unflatten_keys("/"))


def total_loss(loss_td: TensorDictBase) -> torch.Tensor:
    return sum(v for k, v in loss_td.items() if k.startswith("loss"))


class OffPolicyAgent(Agent):
    """Replay buffer, warm-up, updates-to-data ratio, n-step returns and target networks, shared by
    SAC, DQN and DDPG.

    TorchRL's losses detach the critic inside the actor loss, so one optimiser over the
    summed loss terms (with one learning rate per parameter group) is exact.
    """

    on_policy = False

    def __init__(self, cfg, loss: LossModule, optimizer: torch.optim.Optimizer, exploration=None):
        self.cfg = cfg
        self.loss = loss
        self.optimizer = optimizer
        self.exploration = exploration
        self.target_updater = SoftUpdate(loss, tau=cfg.tau)
        self.buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(int(cfg.buffer_size)), batch_size=int(cfg.batch_size)
        )
        self.frames_seen = 0
        self.n_step = NStep(cfg.gamma, cfg.get("n_step", 1))

    def update(self, batch: TensorDictBase) -> dict[str, float]:
        flat = self.n_step(batch).reshape(-1)
        self.buffer.extend(flat)
        self.frames_seen += flat.numel()
        if self.exploration is not None:
            self.exploration.step(flat.numel())
        # warm-up counts the (checkpointed) replay buffer: frames_seen restarts at 0 on resume,
        # which used to repeat the whole warm-up without updates
        if len(self.buffer) < self.cfg.warmup_frames:
            return {}
        n_updates = max(1, round(flat.numel() * self.cfg.utd_ratio))
        sums: dict[str, float] = {}
        for _ in range(n_updates):
            sample = scaled_reward(self.buffer.sample(), self.cfg.reward_scale)
            loss_td = self.loss(sample)
            backward_and_step(
                self.optimizer, total_loss(loss_td), self.loss.parameters(), self.cfg.grad_clip, f"the {self.name} loss"
            )
            self.target_updater.step()
            for k, v in loss_td.items():
                if k.startswith("loss") or k in ("alpha", "entropy"):
                    sums[k] = sums.get(k, 0.0) + float(v.detach().mean())
        return {k: v / n_updates for k, v in sums.items()}

    def components(self) -> dict[str, Any]:
        parts = {"loss": self.loss, "optimizer": self.optimizer, "replay_buffer": ReplayBufferState(self.buffer)}
        if self.exploration is not None:
            parts["exploration"] = self.exploration
        return parts
