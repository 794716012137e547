"""The tasks by name.  A task's package is imported only when the task is asked for, so importing
torchrl_nav (or building one task) never loads the others or their compiled kernels.

Each entry names the task class as "module:Class" and its Gymnasium id.  ``register_task`` adds a
task of your own (docs/add_a_task.md); every entry point then accepts ``env.name=<your task>``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from torchrl_nav.envs.task import MujocoTask


@dataclass(frozen=True)
class TaskEntry:
    target: str  # "package.module:TaskClass"
    gym_id: str


TASKS: dict[str, TaskEntry] = {
    "drone2d": TaskEntry("torchrl_nav.tasks.drone2d.task:Drone2DTask", "torchrl_nav/Drone2D-v0"),
    "kuka_grasp": TaskEntry("torchrl_nav.tasks.kuka_grasp.task:KukaGraspTask", "torchrl_nav/KukaGrasp-v0"),
    "maze": TaskEntry("torchrl_nav.tasks.maze.task:MazeTask", "torchrl_nav/Maze-v0"),
    "social_nav": TaskEntry("torchrl_nav.tasks.social_nav.task:SocialNavTask", "torchrl_nav/SocialNav-v0"),
    "target_follow": TaskEntry("torchrl_nav.tasks.target_follow.task:TargetFollowTask", "torchrl_nav/TargetFollow-v0"),
}


def task_names() -> list[str]:
    return sorted(TASKS)


def task_class(name: str) -> type[MujocoTask]:
    """The task class registered as ``name`` (imports its module on first use)."""
    module, _, cls = TASKS[name].target.partition(":")
    return getattr(importlib.import_module(module), cls)


def register_task(name: str, target: str, gym_id: str | None = None) -> None:
    """Make ``name`` a task every entry point accepts; ``target`` is "module:TaskClass"."""
    TASKS[name] = TaskEntry(target, gym_id or f"torchrl_nav/{name}-v0")
    register_gym_ids()


def register_gym_ids() -> None:
    """Every task as a Gymnasium id (``gymnasium.make("torchrl_nav/Drone2D-v0")``); the task itself is
    built only when an env is made.  Without Gymnasium (a robot computer with only what torchrl_nav.deploy
    needs) there is nothing to register."""
    try:
        import gymnasium as gym
    except ImportError:
        return

    for name, entry in TASKS.items():
        if entry.gym_id not in gym.registry:
            gym.register(entry.gym_id, entry_point="torchrl_nav.envs.gym_env:TaskGymEnv", kwargs={"task_name": name})
