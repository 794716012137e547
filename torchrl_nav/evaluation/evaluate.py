"""Scores a policy on a task's evaluation episodes, with 95% confidence intervals.

One episode per env of a fresh batch seeded with the evaluation seed: env i
always faces the same episode (for drone2d, the same balloon sequence), so every
agent is scored on identical cases.  The values come from the env's info keys at
each episode's last step; nothing is recomputed here.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np
import torch
from omegaconf import DictConfig
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.builder import make_env, plain_mapping, task_of
from torchrl_nav.logging.metrics import mean_ci95


@dataclass
class EvalResult:
    per_episode: dict[str, np.ndarray]
    headline: str

    def summary(self) -> dict[str, tuple[float, float]]:
        return {k: mean_ci95(v) for k, v in self.per_episode.items()}

    def scalars(self, prefix: str = "eval/") -> dict[str, float]:
        out = {}
        for k, (mean, half) in self.summary().items():
            out[prefix + k] = mean
            out[prefix + k + "_ci95"] = half
        return out


def make_eval_env(
    env_cfg: DictConfig, episodes: int, seed: int, action_mode: str, copies: int = 1, explicit: Collection[str] = ()
) -> BatchedMujocoEnv:
    """``episodes`` evaluation cases; with ``copies`` > 1, that many rows play each case
    (row ``k * episodes + i`` plays case i), for tournaments. The task's evaluation settings
    (``eval_params``: maze's test mazes, kuka's held-out shapes) apply except to the keys in
    ``explicit``, which the user set for this evaluation."""
    forced = {k: v for k, v in task_of(env_cfg).eval_params.items() if k not in explicit}
    env_ids = np.tile(np.arange(episodes), copies) if copies > 1 else None
    return make_env(
        {**plain_mapping(env_cfg), **forced},
        episodes * copies,
        seed,
        env_ids=env_ids,
        action_mode=action_mode,
    )


def evaluation_notes(env: BatchedMujocoEnv, explicit: Collection[str] = ()) -> list[str]:
    """What a reader of the scores must know: the task's evaluation settings in force (or set aside
    on request), and when every episode is one and the same case."""
    task, notes = env.task, []
    for key, value in type(task).eval_params.items():
        now = getattr(task.p, key, value)
        if key in explicit and now != value:
            notes.append(f"env.{key}={now} as asked: not the task's evaluation setting ({key}={value})")
        elif key not in explicit:
            notes.append(
                f"env.{key}={value}: the task's evaluation setting (env_overrides='{{{key}: ...}}' sets another)"
            )
    if task.fixed_case:
        notes.append(
            f"1 distinct case, {task.num_envs} repeats: every episode is the same case "
            f"({task.fixed_case}), so the interval says nothing of other cases"
        )
    return notes


@torch.no_grad()
def evaluate(
    policy, env: BatchedMujocoEnv, recorder=None, record_rows: int | list[int] = 0, agents: list[str] | None = None
) -> EvalResult:
    """Run every env of ``env`` to the end of its first episode under ``policy``;
    ``record_rows`` (a count from row 0, or row indices) are drawn into ``recorder``."""
    task = env.task
    env.set_seed(task.streams.seed)  # restart the streams: the same episodes on every call
    td = env.reset()
    finished = np.zeros(task.num_envs, bool)
    last: dict[str, np.ndarray] = {}
    rows = (
        np.arange(min(record_rows, task.num_envs))
        if isinstance(record_rows, int)
        else np.asarray(record_rows, np.int64)
    )
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        for t in range(task.max_steps):
            td = env.step(policy(td))
            if recorder is not None and len(rows):
                recorder.set_time(step=t)
                task.log_scene(recorder, rows, agents)
            done = td["next", "done"].reshape(-1).numpy()
            newly = done & ~finished
            if newly.any():
                info = td["next", "info"].flatten_keys("/")
                for k, v in info.items():
                    arr = last.setdefault(k, np.zeros(task.num_envs, v.numpy().dtype))
                    arr[newly] = v.numpy()[newly]
            finished |= done
            if finished.all():
                break
            td = step_mdp(td)
    return EvalResult(task.episode_metrics(last), task.headline_metric)
