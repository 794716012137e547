"""Task names -> task classes and their parameter dataclasses, used by the config layer."""
from __future__ import annotations

from typing import Any, Callable

import gymnasium as gym
import torch

from torchrl.envs import EnvBase, TransformedEnv

from torchrl_nav.curriculum import CurriculumTransform
from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.drone2d import Drone2DParams, Drone2DTask
from torchrl_nav.envs.kuka_grasp import KukaGraspParams, KukaGraspTask
from torchrl_nav.envs.maze import MazeParams, MazeTask
from torchrl_nav.envs.social_nav import SocialNavParams, SocialNavTask
from torchrl_nav.envs.target_follow import TargetFollowParams, TargetFollowTask
from torchrl_nav.envs.task import MujocoTask
from torchrl_nav.errors import ConfigError
from torchrl_nav.schema import check_section, dataclass_keys

TASKS: dict[str, tuple[type[MujocoTask], type]] = {
    "drone2d": (Drone2DTask, Drone2DParams),
    "kuka_grasp": (KukaGraspTask, KukaGraspParams),
    "maze": (MazeTask, MazeParams),
    "social_nav": (SocialNavTask, SocialNavParams),
    "target_follow": (TargetFollowTask, TargetFollowParams),
}
GYM_IDS = {"drone2d": "torchrl_nav/Drone2D-v0", "maze": "torchrl_nav/Maze-v0", "social_nav": "torchrl_nav/SocialNav-v0",
           "target_follow": "torchrl_nav/TargetFollow-v0", "kuka_grasp": "torchrl_nav/KukaGrasp-v0"}


def task_params(name: str, params: dict[str, Any]):
    """The task's parameter dataclass from a config mapping, rejecting unknown keys."""
    if name not in TASKS:
        raise ConfigError("env.name", name, f"choose one of {', '.join(sorted(TASKS))}")
    check_section("env.", params, param_keys(name), owner=f"env {name}")
    return TASKS[name][1](**params)


def param_keys(name: str) -> dict:
    """The declaration of every parameter of a task (its dataclass's fields and limits)."""
    return dataclass_keys(TASKS[name][1])


def make_task(name: str, params: dict[str, Any], num_envs: int, seed: int = 0, nthread: int = 0,
              env_offset: int = 0, action_mode: str = "continuous", mjcf: str | None = None,
              env_ids=None) -> MujocoTask:
    p = task_params(name, params)  # also rejects an unknown task name
    task_cls = TASKS[name][0]
    extra = {"mjcf": mjcf} if mjcf else {}
    if env_ids is not None:
        extra["env_ids"] = env_ids
    return task_cls(p, num_envs=num_envs, seed=seed, nthread=nthread, env_offset=env_offset,
                    action_mode=action_mode, **extra)


def env_factory(name: str, params: dict[str, Any], num_envs: int, seed: int, nthread: int = 0,
                env_offset: int = 0, action_mode: str = "continuous", mjcf: str | None = None,
                curriculum: tuple[list[dict], int] | None = None, torch_seed: int | None = None) -> Callable[[], EnvBase]:
    """A picklable-by-closure callable that builds the batched env (for collector workers);
    with ``curriculum`` = (stages, starting stage), wrapped in a CurriculumTransform. A worker
    process passes ``torch_seed``: its policy samples actions from torch's global generator, which
    a fresh process would otherwise seed from the OS."""
    params = dict(params)

    def make() -> EnvBase:
        if torch_seed is not None:
            torch.manual_seed(torch_seed)
        env = BatchedMujocoEnv(make_task(name, params, num_envs, seed, nthread, env_offset, action_mode, mjcf))
        if curriculum is None:
            return env
        stages, stage = curriculum
        return TransformedEnv(env, CurriculumTransform(stages, stage))

    return make


for _name, _gym_id in GYM_IDS.items():
    if _gym_id not in gym.registry:
        gym.register(_gym_id, entry_point="torchrl_nav.envs.gym_env:TaskGymEnv", kwargs={"task_name": _name})
