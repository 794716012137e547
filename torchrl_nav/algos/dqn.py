"""DQN: TorchRL's DQNLoss (double DQN, soft-updated target) with epsilon-greedy exploration."""

from __future__ import annotations

from tensordict.nn import TensorDictSequential
from torch import nn
from torchrl.modules import EGreedyModule, QValueActor
from torchrl.modules.models.models import DuelingMlpDQNet
from torchrl.objectives import DQNLoss

from torchrl_nav.algos.base import OFF_POLICY_KEYS, OffPolicyAgent, adam
from torchrl_nav.models.heads import obs_dim
from torchrl_nav.models.mlp import ACTIVATIONS
from torchrl_nav.models.vision import VISION_KEYS, observation_net
from torchrl_nav.schema import Bool, Choice, Float, Int

LOSS_FUNCTIONS = ("l2", "smooth_l1")  # of the TD error


def q_network(cfg, env, n_actions: int) -> nn.Module:
    """The observation net with one output per action, or TorchRL's dueling net (value + advantage
    heads over a shared trunk: the small action gaps of a 5-frame hold are learned apart from V)."""
    if not cfg.get("dueling", False):
        return observation_net(cfg, env, n_actions)
    *trunk, width = list(cfg.hidden)  # flat observations only: config.check_networks
    activation = ACTIVATIONS[cfg.activation]
    return DuelingMlpDQNet(
        n_actions,
        mlp_kwargs_feature={
            "in_features": obs_dim(env),
            "num_cells": trunk,
            "out_features": width,
            "activation_class": activation,
        },
        mlp_kwargs_output={"in_features": width, "depth": 1, "num_cells": width, "activation_class": activation},
    )  # sized: no lazy layers to load into


class DQNAgent(OffPolicyAgent):
    name = "dqn"
    config_keys = {
        **OFF_POLICY_KEYS,
        **VISION_KEYS,
        "lr": Float(gt=0),
        "eps_start": Float(ge=0, le=1),
        "eps_end": Float(ge=0, le=1),
        "eps_annealing_frames": Int(ge=1),
        "loss_function": Choice(*LOSS_FUNCTIONS),
        "dueling": Bool(),
    }

    def __init__(self, cfg, env):
        self.qnet = QValueActor(
            q_network(cfg, env, env.action_spec.shape[-1]), in_keys=["observation"], spec=env.action_spec
        )
        loss = DQNLoss(
            self.qnet,
            loss_function=cfg.get("loss_function", "l2"),
            delay_value=True,
            double_dqn=True,
            action_space=env.action_spec,
        )
        loss.make_value_estimator(gamma=cfg.gamma)
        greedy = EGreedyModule(
            env.action_spec,
            eps_init=cfg.eps_start,
            eps_end=cfg.eps_end,
            annealing_num_steps=int(cfg.eps_annealing_frames),
        )
        super().__init__(cfg, loss, adam([(loss.parameters(), cfg.lr)], fused=True), exploration=greedy)
        self.policy = TensorDictSequential(self.qnet, greedy)
        self.eval_policy = self.qnet
