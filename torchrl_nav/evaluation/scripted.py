"""Scripted policies by task, for evaluation and tournaments (never imported by the tasks)."""

from __future__ import annotations

from collections.abc import Callable

from tensordict.nn import TensorDictModule
from torch import nn

from torchrl_nav.tasks.drone2d.pid import pid_policy
from torchrl_nav.tasks.social_nav.planners import PLANNERS, planner_policy
from torchrl_nav.tasks.target_follow.pursuers import PURSUERS, pursuer_policy


def label_policy() -> TensorDictModule:
    """Acts as the env's own expert labels say (``expert_action``, from tasks with ``has_expert``)."""
    return TensorDictModule(nn.Identity(), in_keys=["expert_action"], out_keys=["action"])


# task -> policy name -> builder(env_cfg) -> TensorDictModule (observation -> action)
EXPERT_POLICIES: dict[str, dict[str, Callable]] = {
    "drone2d": {"pid": lambda env_cfg: pid_policy(differential=env_cfg.differential, px_per_m=env_cfg.px_per_m)},
    # the right-hand expert's walk, pursued by the student's body (the labels imitation learns)
    "maze": {"right_hand": lambda env_cfg: label_policy()},
    # classical robot policies on the learned policy's observation (tasks/social_nav/planners.py)
    "social_nav": {name: (lambda env_cfg, name=name: planner_policy(name, env_cfg)) for name in PLANNERS},
    # classical pursuers on the egocentric observation (tasks/target_follow/pursuers.py)
    "target_follow": {name: (lambda env_cfg, name=name: pursuer_policy(name, env_cfg)) for name in PURSUERS},
}
