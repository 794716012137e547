"""Algorithm names -> agent classes, and which action space each one needs."""

from __future__ import annotations

from torchrl_nav.algos.base import Agent
from torchrl_nav.algos.crossq import CrossQAgent
from torchrl_nav.algos.ddpg import DDPGAgent
from torchrl_nav.algos.dqn import DQNAgent
from torchrl_nav.algos.imitation import ImitationAgent
from torchrl_nav.algos.ppo import PPOAgent
from torchrl_nav.algos.sac import SACAgent
from torchrl_nav.models.portable_init import portable_init

ALGOS: dict[str, type[Agent]] = {
    "ppo": PPOAgent,
    "sac": SACAgent,
    "crossq": CrossQAgent,
    "dqn": DQNAgent,
    "ddpg": DDPGAgent,
    "imitation": ImitationAgent,
}
# the action space each algorithm runs on; PPO runs on both and defaults to continuous
ACTION_MODES: dict[str, tuple[str, ...]] = {
    "ppo": ("continuous", "discrete"),
    "sac": ("continuous",),
    "crossq": ("continuous",),
    "dqn": ("discrete",),
    "ddpg": ("continuous",),
    "imitation": ("continuous",),
}


def make_agent(cfg, env) -> Agent:
    with portable_init():  # the same initial weights on every CPU
        return ALGOS[cfg.name](cfg, env)
