"""PPO: TorchRL's ClipPPOLoss with GAE, for continuous (tanh-Gaussian) or discrete actions.

With ``bc_coeff`` > 0 on an env whose expert labels states (``expert_action``), each minibatch also pulls
the policy's deterministic action towards the expert's label, where there is one (a NaN label: none), by
``bc_coeff`` x the mean squared difference: PPO keeps what its own reward teaches, the expert adds what
the reward alone did not find (social_nav's privileged teacher in close encounters).
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from tensordict.nn import TensorDictModule
from torchrl.modules import ActorValueOperator, ValueOperator
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from torchrl_nav.algos.base import COMMON_KEYS, RETURN_KEYS, Agent, adam, scaled_reward
from torchrl_nav.errors import ConfigError
from torchrl_nav.models.heads import DISTRIBUTIONS, actor_outputs, make_stochastic_actor
from torchrl_nav.models.mlp import mlp
from torchrl_nav.models.vision import (
    VISION_KEYS,
    image_shape,
    make_trunk,
    observation_net,
)
from torchrl_nav.numerics import checked_backward
from torchrl_nav.schema import Bool, Choice, Float, Int


def make_actor_critic(cfg, env):
    """(actor, critic): separate networks, or with ``shared_trunk`` on images one convolutional trunk
    feeding both heads (TorchRL's ActorValueOperator), trained by the summed PPO loss."""
    shape = image_shape(env)
    if not (cfg.get("shared_trunk") and shape):
        return make_stochastic_actor(cfg, env), ValueOperator(observation_net(cfg, env, 1), in_keys=["observation"])
    trunk = make_trunk(cfg, shape)
    common = TensorDictModule(trunk, in_keys=["observation"], out_keys=["features"])
    actor_head = make_stochastic_actor(
        cfg, env, mlp(trunk.features, actor_outputs(cfg, env), cfg.hidden, cfg.activation), "features"
    )
    value_head = ValueOperator(mlp(trunk.features, 1, cfg.hidden, cfg.activation), in_keys=["features"])
    both = ActorValueOperator(common, actor_head, value_head)
    return both.get_policy_operator(), both.get_value_operator()


class PPOAgent(Agent):
    name = "ppo"
    on_policy = True
    config_keys = {
        **COMMON_KEYS,
        **RETURN_KEYS,
        **VISION_KEYS,
        "lr": Float(gt=0),
        "gae_lambda": Float(ge=0, le=1),
        "clip_epsilon": Float(gt=0),
        "entropy_coeff": Float(ge=0),
        "critic_coeff": Float(gt=0),
        "epochs": Int(ge=1),
        "minibatch_size": Int(ge=1),
        "distribution": Choice(*DISTRIBUTIONS),
        "shared_trunk": Bool(),
        "bc_coeff": Float(ge=0),
    }

    def __init__(self, cfg, env):
        self.cfg = cfg
        self.actor, self.critic = make_actor_critic(cfg, env)
        self.advantage = GAE(gamma=cfg.gamma, lmbda=cfg.gae_lambda, value_network=self.critic, average_gae=False)
        self.loss = ClipPPOLoss(
            self.actor,
            self.critic,
            clip_epsilon=cfg.clip_epsilon,
            entropy_coeff=cfg.entropy_coeff,
            critic_coeff=cfg.critic_coeff,
            loss_critic_type="l2",
            normalize_advantage=True,
        )
        self.optimizer = adam([(self.loss.parameters(), cfg.lr)])
        keys = self.loss.tensor_keys
        self.loss_keys = [*self.loss.in_keys, keys.advantage, keys.value_target]
        self.bc_coeff = float(cfg.get("bc_coeff", 0.0))
        if self.bc_coeff > 0:
            if "expert_action" not in env.observation_spec.keys():
                raise ConfigError(
                    "algo.bc_coeff",
                    self.bc_coeff,
                    f"env {env.task.name} labels no states with an expert; use 0 or enable its expert",
                )
            self.loss_keys.append("expert_action")
        self.policy = self.actor
        self.eval_policy = self.actor  # deterministic under ExplorationType.DETERMINISTIC

    def update(self, batch):
        batch = scaled_reward(batch, self.cfg.reward_scale)
        terms = []
        for _ in range(self.cfg.epochs):
            with torch.no_grad():
                batch = self.advantage(batch)  # recomputed each epoch with the current critic
            # only what the loss reads: indexing every info leaf of the batch per minibatch cost 3 of 23 ms
            flat = batch.reshape(-1).select(*self.loss_keys, strict=False)
            terms += [
                self.minibatch_step(flat[idx]) for idx in torch.randperm(flat.numel()).split(self.cfg.minibatch_size)
            ]
        # one read of the loss terms per batch, not one per minibatch and key
        # nanmean: loss_bc is NaN in a minibatch without a labelled step
        return {k: float(torch.stack([t[k] for t in terms]).double().nanmean()) for k in terms[0]}

    def minibatch_step(self, minibatch, clock: Callable[[str], None] = lambda phase: None) -> dict[str, torch.Tensor]:
        """One gradient step of the clipped objective on a minibatch (with its advantages); returns the
        loss terms it logs.  ``clock(phase)`` ends each phase (benchmarks/learner_cost.py times them)."""
        loss_td = self.loss(minibatch)
        clock("loss forward")
        loss = loss_td["loss_objective"] + loss_td["loss_critic"] + loss_td["loss_entropy"]
        bc = self.bc_term(minibatch) if self.bc_coeff > 0 else None
        if bc is not None:
            loss = loss + self.bc_coeff * bc
        checked_backward(self.optimizer, loss, self.loss.parameters(), self.cfg.grad_clip, "the ppo loss")
        clock("backward")
        self.optimizer.step()
        clock("optimizer step")
        keys = ("loss_objective", "loss_critic", "loss_entropy", "entropy")
        terms = {k: loss_td[k].detach().mean() for k in keys if k in loss_td.keys()}
        if self.bc_coeff > 0:
            terms["loss_bc"] = bc.detach() if bc is not None else torch.tensor(float("nan"))
        return terms

    def bc_term(self, minibatch) -> torch.Tensor | None:
        """Mean squared distance of the deterministic action from the expert's, over labelled steps (None: no label)."""
        label = minibatch["expert_action"]
        labelled = torch.isfinite(label).all(-1)
        if not labelled.any():
            return None
        rows = minibatch[labelled]
        action = self.actor.get_dist(rows.select("observation")).deterministic_sample
        return (action - label[labelled]).pow(2).sum(-1).mean()

    def components(self):
        return {"loss": self.loss, "optimizer": self.optimizer}
