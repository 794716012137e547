"""The one way to build an env: the ``env`` config section plus how many sims, the seed, and which
global env ids.  Training, collector workers, evaluation, tournaments, play and the config checks all
call these functions and nothing else.

    make_task   the NumPy task (N sims in one MuJoCo batch): the Gymnasium adapter and scripted tools
    make_env    the task as a TorchRL env (optionally wrapped in a curriculum)
    env_maker   a picklable callable that makes the env inside a collector worker
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, cast

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.envs import EnvBase, TransformedEnv

from torchrl_nav.curriculum import CurriculumTransform
from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.task import MujocoTask
from torchrl_nav.errors import ConfigError
from torchrl_nav.kernels import configure_torch
from torchrl_nav.schema import check_section, dataclass_keys
from torchrl_nav.tasks import TASKS, register_task, task_class, task_names

# the env keys the core reads; every other env key is a parameter of the task
ENV_CORE_KEYS = ("name", "num_envs", "nthread", "action_mode", "mjcf", "task")


def task_overrides(env_cfg: Mapping | DictConfig) -> dict:
    """The task's own parameters: every env key but the core ones."""
    return {k: v for k, v in plain_mapping(env_cfg).items() if k not in ENV_CORE_KEYS}


def plain_mapping(env_cfg: Mapping | DictConfig) -> dict[str, Any]:
    """The env section as a plain dict (resolved), whichever form it came in."""
    if isinstance(env_cfg, DictConfig):
        return cast(dict[str, Any], OmegaConf.to_container(env_cfg, resolve=True))
    return dict(env_cfg)


def register_from_config(env_cfg: Mapping | DictConfig) -> None:
    """A task from outside torchrl_nav/tasks names its class in its env YAML (``task: package.module:Class``).
    Registering it here, where every entry point and every collector worker checks or builds its env, means
    no launcher has to import it first (the package must be importable: installed, or on PYTHONPATH)."""
    target, name = env_cfg.get("task"), env_cfg.get("name")
    if not target or (name in TASKS and TASKS[name].target == target):
        return
    if not isinstance(target, str) or ":" not in target or not isinstance(name, str):
        raise ConfigError("env.task", target, "expected package.module:TaskClass (and env.name set)")
    previous = TASKS.get(name)
    register_task(name, target)
    try:
        task_class(name)
    except (ImportError, AttributeError) as err:
        if previous is None:
            del TASKS[name]
        else:
            TASKS[name] = previous
        raise ConfigError("env.task", target, f"expected an importable package.module:TaskClass ({err})") from None


def task_of(env_cfg: Mapping | DictConfig) -> type[MujocoTask]:
    """The task class an env config names (registering a ``task:`` of its own first)."""
    register_from_config(env_cfg)
    check_task_name(env_cfg.get("name"))
    return task_class(str(env_cfg.get("name")))


def check_task_name(name: Any, key: str = "env.name") -> None:
    if name not in TASKS:
        raise ConfigError(key, name, f"choose one of {', '.join(task_names())}")


def param_keys(name: str) -> dict:
    """The declaration of every parameter of a task (its dataclass's fields and limits)."""
    return dataclass_keys(task_class(name).params_cls)


def task_params(name: str, params: Mapping[str, Any]):
    """The task's parameter dataclass from a mapping, refusing unknown or ill-typed keys."""
    check_task_name(name)
    check_section("env.", dict(params), param_keys(name), owner=f"env {name}")
    return task_class(name).params_cls(**params)


def make_task(
    env_cfg: Mapping | DictConfig,
    num_envs: int,
    seed: int = 0,
    *,
    env_offset: int = 0,
    env_ids: np.ndarray | None = None,
    action_mode: str = "continuous",
    nthread: int | None = None,
) -> MujocoTask:
    """``num_envs`` sims of the task ``env_cfg`` names, with the global env ids ``env_offset + row`` (or
    ``env_ids``) keying their random streams; ``nthread`` defaults to ``env.nthread`` (0: all cores)."""
    task_cls = task_of(env_cfg)
    p = task_params(str(env_cfg.get("name")), task_overrides(env_cfg))
    extra: dict[str, Any] = {}
    if env_cfg.get("mjcf"):
        extra["mjcf"] = env_cfg["mjcf"]
    if env_ids is not None:
        extra["env_ids"] = env_ids
    threads = int(env_cfg.get("nthread") or 0) if nthread is None else int(nthread)
    return task_cls(
        p, num_envs=num_envs, seed=seed, nthread=threads, env_offset=env_offset, action_mode=action_mode, **extra
    )


def make_env(
    env_cfg: Mapping | DictConfig,
    num_envs: int,
    seed: int = 0,
    *,
    env_offset: int = 0,
    env_ids: np.ndarray | None = None,
    action_mode: str = "continuous",
    nthread: int | None = None,
    device: str | torch.device = "cpu",
    curriculum: tuple[list[dict], int] | None = None,
) -> EnvBase:
    """The task as a batched TorchRL env; with ``curriculum`` = (stages, starting stage), wrapped in a
    CurriculumTransform."""
    task = make_task(
        env_cfg, num_envs, seed, env_offset=env_offset, env_ids=env_ids, action_mode=action_mode, nthread=nthread
    )
    env = BatchedMujocoEnv(task, device=device)
    if curriculum is None:
        return env
    stages, stage = curriculum
    return TransformedEnv(env, CurriculumTransform(stages, stage))


def env_maker(
    env_cfg: Mapping | DictConfig, num_envs: int, seed: int = 0, *, torch_seed: int | None = None, **kwargs: Any
) -> Callable[[], EnvBase]:
    """``make_env`` as a picklable callable for a collector worker.  A worker process passes ``torch_seed``:
    its policy samples actions from torch's global generator, which a fresh process would otherwise seed
    from the OS."""
    plain = plain_mapping(env_cfg)

    def make() -> EnvBase:
        if torch_seed is not None:
            configure_torch()  # a worker process runs its policy on the learner's kernels
            torch.manual_seed(torch_seed)
        return make_env(plain, num_envs, seed, **kwargs)

    return make
