"""Scripted policies by task, for evaluation and tournaments (never imported by the tasks)."""
from __future__ import annotations

from typing import Callable

from torchrl_nav.experts.pid import pid_policy

# task -> policy name -> builder(env_cfg) -> TensorDictModule (observation -> action)
EXPERT_POLICIES: dict[str, dict[str, Callable]] = {
    "drone2d": {"pid": lambda env_cfg: pid_policy(differential=env_cfg.differential,
                                                  px_per_m=env_cfg.px_per_m)},
}
