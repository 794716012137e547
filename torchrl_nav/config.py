"""Turns a composed Hydra config into a checked run plan, before any work starts.

Every bad value stops here with one sentence naming the key, the value and what
is allowed (``ConfigError``); nothing is created before these checks pass.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import cast

from omegaconf import DictConfig, ListConfig, OmegaConf

from torchrl_nav.algos import ACTION_MODES, ALGOS
from torchrl_nav.checkpoints import resolve_verified
from torchrl_nav.curriculum import Curriculum, parse_curriculum
from torchrl_nav.early_stop import EARLY_STOP_KEYS, EarlyStop
from torchrl_nav.envs.builder import (
    ENV_CORE_KEYS,
    make_task,
    task_of,
    task_overrides,
    task_params,
)
from torchrl_nav.envs.task import load_mjcf
from torchrl_nav.errors import ConfigError
from torchrl_nav.run_lock import RunLock
from torchrl_nav.schema import Bool, Choice, Dict, Float, Int, List, Str, check_section

COLLECTORS = ("sync", "multisync", "multiasync", "ray")  # built in torchrl_nav/collectors.py
LOGGER_BACKENDS = ("csv", "rerun")
SEED = Int(ge=0, le=2**32 - 1)  # NumPy's seed range
# the run's own keys (train.py reads them); each group's keys are declared by the code that reads them
RUN_KEYS = {
    "seed": SEED,
    "total_frames": Int(ge=1),
    "torch_threads": Int(ge=1),
    "progress": Bool(),
    "run_dir": Str(),
    "resume": Str(nullable=True, doc="a new run"),
    "init_from": Str(nullable=True, doc="fresh networks"),
    **{
        group: Dict()
        for group in ("env", "algo", "curriculum", "collector", "logger", "checkpoint", "early_stop", "eval")
    },
}
CHECKPOINT_KEYS = {"interval": Int(ge=1), "keep_last": Int(ge=1), "keep_best": Bool(), "fallback": Bool()}
EVAL_KEYS = {"interval": Int(ge=1), "episodes": Int(ge=1), "seed": SEED, "record_envs": Int(ge=0), "env": Dict()}
LOGGER_KEYS = {"backends": List(Choice(*LOGGER_BACKENDS))}
COLLECTOR_KEYS = {
    "name": Choice(*COLLECTORS),
    "num_workers": Int(ge=1),
    "sync": Bool(),
    "ray": Dict(),
    "worker_env": List(Dict()),
}
RAY_KEYS = {
    "address": Str(nullable=True, doc="a local Ray on 127.0.0.1"),
    "num_cpus": Float(gt=0),
    "memory_mb": Int(ge=1),
    "object_store_mb": Int(ge=100),
}
ENV_CORE = {
    "name": Str(),
    "num_envs": Int(ge=1),
    "nthread": Int(ge=0),
    "action_mode": Choice("auto", "continuous", "discrete"),
    "mjcf": Str(nullable=True, doc="the task's own"),
    "task": Str(nullable=True, doc="a shipped task, or one registered in code"),
}


def check_run_keys(cfg: DictConfig) -> None:
    """Every key outside the env's task parameters and the curriculum: declared, typed, in range."""
    check_section("", cfg, RUN_KEYS, owner="the training config")
    for prefix, keys in (
        ("checkpoint.", CHECKPOINT_KEYS),
        ("eval.", EVAL_KEYS),
        ("logger.", LOGGER_KEYS),
        ("early_stop.", EARLY_STOP_KEYS),
        ("collector.", COLLECTOR_KEYS),
    ):
        check_section(prefix, cfg[prefix[:-1]], keys)
    if isinstance(cfg.collector.get("ray"), DictConfig):
        check_section("collector.ray.", cfg.collector.ray, RAY_KEYS)


def resolve_action_mode(env_cfg: DictConfig, algo_name: str) -> str:
    allowed = ACTION_MODES[algo_name]
    has_discrete = task_of(env_cfg).discrete_actions is not None
    mode = env_cfg.get("action_mode", "auto")
    if mode not in ("auto", "continuous", "discrete"):
        raise ConfigError("env.action_mode", mode, "choose auto, continuous or discrete")
    if mode == "auto":
        mode = "continuous" if "continuous" in allowed else "discrete"
    if mode not in allowed:
        raise ConfigError("env.action_mode", mode, f"algo {algo_name} runs on {' or '.join(allowed)} actions")
    if mode == "discrete" and not has_discrete:
        raise ConfigError(
            "algo.name",
            algo_name,
            f"{algo_name} needs discrete actions and env {env_cfg.name} "
            f"has a continuous action space with no discrete action set; choose "
            f"{', '.join(a for a, m in ACTION_MODES.items() if 'continuous' in m)}",
        )
    return mode


def check_env(env_cfg: DictConfig) -> None:
    task_of(env_cfg)  # registers a task of the user's own (env.task), refuses an unknown name
    check_section("env.", {k: env_cfg[k] for k in ENV_CORE_KEYS if k in env_cfg}, ENV_CORE)
    task_params(env_cfg.name, task_overrides(env_cfg))  # unknown or ill-typed task keys
    if env_cfg.get("mjcf"):  # null: the task picks its own file (target_follow: diffdrive_<robot>.xml)
        load_mjcf(env_cfg.mjcf)


def probe_task(env_cfg: DictConfig, action_mode: str):
    """Build the task once with a single env: its own value checks (e.g. an unknown robot) stop
    the run here, before a run folder exists."""
    return make_task(env_cfg, 1, 0, action_mode=action_mode, nthread=1)


def eval_env_config(cfg: DictConfig) -> DictConfig:
    """The env evaluations run on: ``cfg.env`` with the keys of ``eval.env`` replaced."""
    return env_with_changes(cfg.env, cfg.eval.get("env") or {}, "eval.env", "evaluations")


def worker_env_configs(cfg: DictConfig) -> list[DictConfig]:
    """Each collector worker's env: ``cfg.env``, or with ``collector.worker_env[w]``'s keys replaced when that
    list is given (one entry per worker: e.g. a different layout per worker, so one batch mixes rooms)."""
    c = cfg.collector
    changes = list(c.get("worker_env") or [])
    workers = int(c.get("num_workers", 1))
    if not changes:
        return [cfg.env] * workers
    given = OmegaConf.to_container(c.worker_env) if isinstance(c.worker_env, ListConfig) else changes
    if c.name == "sync":
        raise ConfigError(
            "collector.worker_env",
            given,
            "the sync collector steps one env in this process; workers with their own envs need "
            "collector=multisync (or multiasync, ray)",
        )
    if len(changes) != workers:
        raise ConfigError(
            "collector.worker_env", given, f"it needs one entry per worker (collector.num_workers={workers})"
        )
    if cfg.get("curriculum") and cfg.curriculum.get("stages"):
        raise ConfigError(
            "collector.worker_env", given, "a curriculum sets the env of every worker; use one or the other"
        )
    return [env_with_changes(cfg.env, ch, f"collector.worker_env.{w}", f"worker {w}") for w, ch in enumerate(changes)]


def env_with_changes(env_cfg: DictConfig, changes, where: str, who: str) -> DictConfig:
    """``env_cfg`` with the keys of ``changes`` replaced (only keys it has; never its name or size), checked."""
    for key in changes:
        if key not in env_cfg or key in ("name", "num_envs"):
            allowed = sorted(str(k) for k in env_cfg if k not in ("name", "num_envs"))
            raise ConfigError(
                f"{where}.{key}",
                changes[key],
                f"{who} may change an env key of {env_cfg.name}: {', '.join(allowed)}",
            )
    if not changes:
        return env_cfg
    env = cast(DictConfig, OmegaConf.merge(env_cfg, changes))
    with named_as_typed(changes, where):
        check_env(env)
    return env


def check_algo(algo_cfg: DictConfig) -> None:
    name = algo_cfg.get("name")
    if name not in ALGOS:
        raise ConfigError("algo.name", name, f"choose one of {', '.join(sorted(ALGOS))}")
    check_section("algo.", algo_cfg, ALGOS[name].config_keys, owner=f"algo {name}")


def check_networks(algo_cfg: DictConfig, task) -> None:
    """Image observations need a network with a conv trunk: PPO's and DQN's (not the dueling head)."""
    if len(task.observation_shape) != 3:
        return
    if algo_cfg.name not in ("ppo", "dqn"):
        raise ConfigError(
            "algo.name", algo_cfg.name, f"env {task.name} observes images, which train with algo=ppo or algo=dqn"
        )
    if algo_cfg.get("dueling", False):
        raise ConfigError(
            "algo.dueling",
            True,
            f"the dueling head takes flat observations and env {task.name} observes images; set algo.dueling=false",
        )


def check_collector(cfg: DictConfig) -> None:
    c = cfg.collector
    if c.get("name") not in COLLECTORS:
        raise ConfigError("collector.name", c.get("name"), f"choose one of {', '.join(COLLECTORS)}")
    workers = c.get("num_workers", 1)
    if c.name == "ray":
        check_ray(c)
    # a batch is one rollout of every worker, or (async) one worker's whole rollout
    each = c.name == "multiasync" or (c.name == "ray" and not c.sync)
    per_batch = cfg.env.num_envs * (1 if each else workers)
    if cfg.algo.frames_per_batch % per_batch:
        what = "env.num_envs" if each else "env.num_envs x collector.num_workers"
        raise ConfigError(
            "algo.frames_per_batch", cfg.algo.frames_per_batch, f"it must be a multiple of {what} = {per_batch}"
        )


def probe_worker_task(cfg: DictConfig, worker: int, env_cfg: DictConfig, action_mode: str):
    """``probe_task`` for worker ``worker``'s env."""
    with named_as_typed(cfg.collector.worker_env[worker], f"collector.worker_env.{worker}"):
        return probe_task(env_cfg, action_mode)


@contextlib.contextmanager
def named_as_typed(changes, where: str):
    """A bad env value that ``changes`` brought is refused under the key the user typed (``where``.key)."""
    try:
        yield
    except ConfigError as err:
        key = err.key.removeprefix("env.")
        if key.split(".")[0] in changes:
            raise ConfigError(f"{where}.{key}", err.value, err.allowed) from None
        raise


def check_worker_specs(cfg: DictConfig, worker: int, main_task, task) -> None:
    """A worker's env must observe and act as the main env does: one policy runs on every worker."""
    for what in ("observation_shape", "action_dim"):
        ours, theirs = getattr(main_task, what), getattr(task, what)
        if ours != theirs:
            raise ConfigError(
                f"collector.worker_env.{worker}",
                OmegaConf.to_container(cfg.collector.worker_env[worker]),
                f"that env's {what} is {theirs} and env's is {ours}: one policy runs on every worker",
            )


def check_ray(c: DictConfig) -> None:
    if not isinstance(c.get("ray"), DictConfig):  # collector.name=ray on another group's settings
        raise ConfigError(
            "collector.name",
            c.name,
            "pick the Ray collector with collector=ray, which brings its collector.ray settings",
        )
    if not isinstance(c.get("sync"), bool):
        raise ConfigError(
            "collector.sync",
            c.get("sync"),
            "it must be true (one rollout of every worker per batch) or false (the first-ready worker's rollout)",
        )
    if importlib.util.find_spec("ray") is None:
        raise ConfigError("collector", "ray", "Ray is not installed here; pip install -e '.[distributed]' brings it")
    address = c.ray.get("address")
    if address is not None and not address.strip():
        raise ConfigError(
            "collector.ray.address",
            address,
            "use null (a local Ray on 127.0.0.1), auto (the cluster `ray start` made) or host:port",
        )


def curriculum_of(cfg: DictConfig) -> Curriculum | None:
    """The run's curriculum (None for curriculum=none), its stages checked against what the task
    lets a curriculum change."""
    ccfg = cfg.get("curriculum") or {}
    if ccfg.get("name", "none") == "none":
        return None
    task_cls = task_of(cfg.env)
    if not task_cls.stage_params:
        raise ConfigError(
            "curriculum",
            ccfg.get("name"),
            f"env {cfg.env.name} has no parameters a curriculum can change; use curriculum=none",
        )
    stages, gates, window, regress = parse_curriculum(ccfg, set(task_cls.stage_params))
    return Curriculum(stages, gates, window, regress)


def check_writable_dir(key: str, path: Path) -> None:
    """The nearest existing ancestor of ``path`` must be a folder we can really write in
    (tried with a scratch file, since permission bits say little to root)."""
    probe = path.absolute()
    while not probe.exists():
        probe = probe.parent
    try:
        if not probe.is_dir():
            raise OSError
        fd, scratch = tempfile.mkstemp(dir=probe, prefix=".write_test_")
        os.close(fd)
        os.remove(scratch)
    except OSError:
        raise ConfigError(key, str(path), f"{probe} is not writable; choose a writable location") from None


# what a run folder holds, and of which kind each part must be
RUN_PARTS = {
    "checkpoints": "folder",
    "rollouts": "folder",
    "logs": "folder",
    "metrics.csv": "file",
    "run.json": "file",
    "config.yaml": "file",
    "metrics.rrd": "file",
    "learning_curve.png": "file",
    ".lock": "file",
}


def check_run_parts(key: str, run_dir: Path) -> None:
    """A run writes only its own files: the folder and each of its parts must be no link (a write through
    one would land in another run, and pruning would delete that run's checkpoints) and of its kind."""
    if run_dir.is_symlink():
        raise ConfigError(key, str(run_dir), f"it is a link (to {os.readlink(run_dir)}); give the run folder itself")
    if not run_dir.is_dir():
        return
    parts: list[tuple[Path, str | None]] = [(run_dir / name, kind) for name, kind in RUN_PARTS.items()]
    if (run_dir / "checkpoints").is_dir() and not (run_dir / "checkpoints").is_symlink():
        parts += [(p, None) for p in (run_dir / "checkpoints").iterdir()]
    for path, kind in parts:
        name = path.relative_to(run_dir)
        if path.is_symlink():
            raise ConfigError(
                key, str(run_dir), f"its {name} is a link (to {os.readlink(path)}); a run writes only its own files"
            )
        if kind is not None and path.exists() and path.is_dir() != (kind == "folder"):
            raise ConfigError(key, str(run_dir), f"its {name} must be a {kind}, and it is not")


@dataclass
class RunPlan:
    cfg: DictConfig
    run_dir: Path
    action_mode: str
    resume: bool


def check_init_from(cfg: DictConfig) -> None:
    """init_from= must be a verified checkpoint of a run of the same task and algorithm."""
    path = Path(cfg.init_from)
    run = path if (path / "checkpoints").is_dir() else path.parent.parent
    resolve_verified(path / "checkpoints" if (path / "checkpoints").is_dir() else path, "init_from")
    saved = run / "config.yaml"
    if not saved.is_file():
        raise ConfigError(
            "init_from", cfg.init_from, "it must be a run folder (or one of its checkpoints) with its config.yaml"
        )
    other = OmegaConf.load(saved)
    for key in ("env.name", "algo.name"):
        theirs, ours = OmegaConf.select(other, key), OmegaConf.select(cfg, key)
        if theirs != ours:
            raise ConfigError(
                "init_from",
                cfg.init_from,
                f"that run trained {key}={theirs} and this one is {key}={ours}: its weights do not fit",
            )


def plan_run(cfg: DictConfig) -> RunPlan:
    """Check everything a training run needs; return where and how it will run. Only reads."""
    check_run_keys(cfg)
    check_env(cfg.env)
    check_algo(cfg.algo)
    action_mode = resolve_action_mode(cfg.env, cfg.algo.name)
    main_task = probe_task(cfg.env, action_mode)
    check_networks(cfg.algo, main_task)
    eval_env = eval_env_config(cfg)
    if eval_env is not cfg.env:  # evaluations change some keys: that env must build too
        probe_task(eval_env, action_mode)
    check_collector(cfg)
    for w, env in enumerate(worker_env_configs(cfg)):
        if env is not cfg.env:  # a worker of its own env: it builds, and its specs are the main env's
            check_worker_specs(cfg, w, main_task, probe_worker_task(cfg, w, env, action_mode))
    curriculum_of(cfg)  # a malformed curriculum stops here
    EarlyStop.from_config(cfg)
    run_dir = Path(cfg.run_dir)
    resume = cfg.get("resume") is not None
    check_run_parts("resume" if resume else "run_dir", run_dir)
    if run_dir.exists() and not run_dir.is_dir():
        raise ConfigError("run_dir", str(run_dir), "that is a file; choose a folder path")
    if resume:
        if not (run_dir / "config.yaml").is_file():
            raise ConfigError("resume", cfg.resume, "it must be a training run folder (config.yaml, checkpoints/)")
        if RunLock.holder(run_dir) is not None:
            raise ConfigError("resume", cfg.resume, RunLock.busy_message(run_dir))
    elif run_dir.exists() and any(run_dir.iterdir()):
        raise ConfigError(
            "run_dir",
            str(run_dir),
            "that folder already holds a run; choose a new run_dir or continue it with resume=<run dir>",
        )
    check_writable_dir("run_dir", run_dir)
    if cfg.get("init_from"):
        if not Path(cfg.init_from).exists():
            raise ConfigError("init_from", cfg.init_from, "it must be an existing checkpoint or run folder")
        check_init_from(cfg)
    return RunPlan(cfg, run_dir, action_mode, resume)
