"""The network builders the algorithms share: a flat observation's width, stochastic actors (PPO, SAC)
and Q(s, a) critics (SAC, DDPG), over the MLP and convolutional trunks of models/mlp.py and models/vision.py."""

from __future__ import annotations

import torch
from tensordict.nn import (
    AddStateIndependentNormalScale,
    NormalParamExtractor,
    TensorDictModule,
)
from torch import nn
from torchrl.envs import EnvBase
from torchrl.modules import (
    IndependentNormal,
    OneHotCategorical,
    ProbabilisticActor,
    TanhNormal,
    ValueOperator,
)

from torchrl_nav.errors import ConfigError
from torchrl_nav.models.mlp import mlp
from torchrl_nav.models.vision import observation_net


def obs_dim(env: EnvBase) -> int:
    """The width of a flat observation (networks over images build through models/vision.py)."""
    shape = env.observation_spec["observation"].shape
    if env.task.policy_features() is not None:
        raise ConfigError(
            "env.policy_features",
            env.task.p.policy_features,
            "only algo=ppo and algo=dqn (not dueling) networks compute them",
        )
    if len(shape) != 2:
        raise ConfigError(
            "env.name", env.task.name, "its observation is an image; image observations train with algo=ppo or algo=dqn"
        )
    return int(shape[-1])


def is_discrete(env: EnvBase) -> bool:
    return not env.action_spec.dtype.is_floating_point


DISTRIBUTIONS = ("tanh_normal", "normal")


def state_independent_std(cfg) -> bool:
    return cfg.get("distribution", "tanh_normal") == "normal"


def actor_outputs(cfg, env) -> int:
    """Logits (discrete), loc and scale (tanh_normal) or loc alone (normal: the scale is a parameter)."""
    n = env.action_spec.shape[-1]
    return n if is_discrete(env) or state_independent_std(cfg) else 2 * n


def action_bounds(env) -> dict[str, torch.Tensor]:
    """One action's low and high: the batched env's spec repeats them per sim, and bounds of shape
    (num_envs, dim) would not broadcast against a replay sample of another batch size."""
    n = env.action_spec.shape[-1]
    return {"low": env.action_spec.space.low.reshape(-1, n)[0], "high": env.action_spec.space.high.reshape(-1, n)[0]}


def make_stochastic_actor(cfg, env, net: nn.Module | None = None, in_key: str = "observation") -> ProbabilisticActor:
    """A categorical actor (discrete actions) or, for continuous ones, ``algo.distribution``:
    tanh_normal, a tanh-squashed Gaussian whose std the network outputs (samples stay in bounds), or
    normal, a Gaussian with a state-independent std whose samples the env clips to [-1, 1] (as
    Stable-Baselines3's PPO).  ``net`` maps ``in_key`` to the distribution's parameters."""
    net = net if net is not None else observation_net(cfg, env, actor_outputs(cfg, env))
    if is_discrete(env):
        module = TensorDictModule(net, in_keys=[in_key], out_keys=["logits"])
        return ProbabilisticActor(
            module, in_keys=["logits"], spec=env.action_spec, distribution_class=OneHotCategorical, return_log_prob=True
        )
    if state_independent_std(cfg):
        scale = AddStateIndependentNormalScale(env.action_spec.shape[-1])  # log-std 0: std 1 at the start
        module = TensorDictModule(nn.Sequential(net, scale), in_keys=[in_key], out_keys=["loc", "scale"])
        return ProbabilisticActor(
            module, in_keys=["loc", "scale"], distribution_class=IndependentNormal, return_log_prob=True
        )
    module = TensorDictModule(nn.Sequential(net, NormalParamExtractor()), in_keys=[in_key], out_keys=["loc", "scale"])
    return ProbabilisticActor(
        module,
        in_keys=["loc", "scale"],
        spec=env.action_spec,
        distribution_class=TanhNormal,
        distribution_kwargs=action_bounds(env),
        return_log_prob=True,
    )


class _Concat(nn.Module):
    """Q(s, a) from the observation and the action."""

    def __init__(self, net: nn.Module):
        super().__init__()
        self.net = net

    def forward(self, observation, action):
        return self.net(torch.cat([observation, action.to(observation.dtype)], -1))


def make_q_network(cfg, env, out_features: int = 1, out_key: str = "state_action_value") -> TensorDictModule:
    n_in = obs_dim(env) + env.action_spec.shape[-1]
    return ValueOperator(
        _Concat(mlp(n_in, out_features, cfg.hidden, cfg.activation)),
        in_keys=["observation", "action"],
        out_keys=[out_key],
    )
