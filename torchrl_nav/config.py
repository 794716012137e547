"""Turns a composed Hydra config into a checked run plan, before any work starts.

Every bad value stops here with one sentence naming the key, the value and what
is allowed (``ConfigError``); nothing is created before these checks pass.
"""
from __future__ import annotations

import importlib.util
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from torchrl_nav.algos import ACTION_MODES, ALGOS
from torchrl_nav.algos.dqn import LOSS_FUNCTIONS
from torchrl_nav.algos.ppo import DISTRIBUTIONS
from torchrl_nav.curriculum import Curriculum, parse_curriculum
from torchrl_nav.early_stop import EarlyStop
from torchrl_nav.envs.registry import TASKS, make_task, task_params
from torchrl_nav.envs.task import load_mjcf
from torchrl_nav.errors import ConfigError

ENV_CORE_KEYS = ("name", "num_envs", "nthread", "action_mode", "mjcf")
COLLECTORS = ("sync", "multisync", "multiasync", "ray")  # built in torchrl_nav/collectors.py
LOGGER_BACKENDS = ("csv", "rerun")


def task_overrides(env_cfg: DictConfig) -> dict:
    """The task's own parameters: every env key but the core ones."""
    d = OmegaConf.to_container(env_cfg, resolve=True)
    return {k: v for k, v in d.items() if k not in ENV_CORE_KEYS}


def resolve_action_mode(env_cfg: DictConfig, algo_name: str) -> str:
    allowed = ACTION_MODES[algo_name]
    has_discrete = TASKS[env_cfg.name][0].discrete_actions is not None
    mode = env_cfg.get("action_mode", "auto")
    if mode not in ("auto", "continuous", "discrete"):
        raise ConfigError("env.action_mode", mode, "choose auto, continuous or discrete")
    if mode == "auto":
        mode = "continuous" if "continuous" in allowed else "discrete"
    if mode not in allowed:
        raise ConfigError("env.action_mode", mode, f"algo {algo_name} runs on {' or '.join(allowed)} actions")
    if mode == "discrete" and not has_discrete:
        raise ConfigError("algo.name", algo_name, f"{algo_name} needs discrete actions and env {env_cfg.name} "
                          f"has a continuous action space with no discrete action set; choose "
                          f"{', '.join(a for a, m in ACTION_MODES.items() if 'continuous' in m)}")
    return mode


def _positive_int(key: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(key, value, "it must be an integer >= 1")
    return value


def check_env(env_cfg: DictConfig) -> None:
    if env_cfg.get("name") not in TASKS:
        raise ConfigError("env.name", env_cfg.get("name"), f"choose one of {', '.join(sorted(TASKS))}")
    _positive_int("env.num_envs", env_cfg.get("num_envs"))
    nthread = env_cfg.get("nthread", 0)
    if not isinstance(nthread, int) or nthread < 0:
        raise ConfigError("env.nthread", nthread, "it must be an integer >= 0 (0 = all CPUs)")
    task_params(env_cfg.name, task_overrides(env_cfg))  # unknown or ill-typed task keys
    if env_cfg.get("mjcf"):  # null: the task picks its own file (target_follow: diffdrive_<robot>.xml)
        load_mjcf(env_cfg.mjcf)


def probe_task(env_cfg: DictConfig, action_mode: str):
    """Build the task once with a single env: its own value checks (e.g. an unknown robot) stop
    the run here, before a run folder exists."""
    return make_task(env_cfg.name, task_overrides(env_cfg), num_envs=1, seed=0, nthread=1, action_mode=action_mode,
              mjcf=env_cfg.mjcf)


def eval_env_config(cfg: DictConfig) -> DictConfig:
    """The env evaluations run on: ``cfg.env`` with the keys of ``eval.env`` replaced."""
    changes = cfg.eval.get("env") or {}
    for key in changes:
        if key not in cfg.env or key in ("name", "num_envs"):
            allowed = sorted(k for k in cfg.env if k not in ("name", "num_envs"))
            raise ConfigError(f"eval.env.{key}", changes[key], f"evaluations may change an env key of "
                              f"{cfg.env.name}: {', '.join(allowed)}")
    if not changes:
        return cfg.env
    env = OmegaConf.merge(cfg.env, changes)
    check_env(env)
    return env


def check_algo(algo_cfg: DictConfig) -> None:
    if algo_cfg.get("name") not in ALGOS:
        raise ConfigError("algo.name", algo_cfg.get("name"), f"choose one of {', '.join(sorted(ALGOS))}")
    for key, value in algo_cfg.items():
        if str(key).endswith("lr") and (not isinstance(value, (int, float)) or value <= 0):
            raise ConfigError(f"algo.{key}", value, "a learning rate must be a number > 0")
    _positive_int("algo.frames_per_batch", algo_cfg.get("frames_per_batch"))
    for key, allowed in (("distribution", DISTRIBUTIONS), ("loss_function", LOSS_FUNCTIONS)):
        if key in algo_cfg and algo_cfg[key] not in allowed:
            raise ConfigError(f"algo.{key}", algo_cfg[key], f"choose one of {', '.join(allowed)}")
    if "n_step" in algo_cfg:
        _positive_int("algo.n_step", algo_cfg.n_step)


def check_networks(algo_cfg: DictConfig, task) -> None:
    """Image observations need a network with a conv trunk: PPO's and DQN's (not the dueling head)."""
    if len(task.observation_shape) != 3:
        return
    if algo_cfg.name not in ("ppo", "dqn"):
        raise ConfigError("algo.name", algo_cfg.name, f"env {task.name} observes images, which train with "
                          "algo=ppo or algo=dqn")
    if algo_cfg.get("dueling", False):
        raise ConfigError("algo.dueling", True, f"the dueling head takes flat observations and env {task.name} "
                          "observes images; set algo.dueling=false")


def check_collector(cfg: DictConfig) -> None:
    c = cfg.collector
    if c.get("name") not in COLLECTORS:
        raise ConfigError("collector.name", c.get("name"), f"choose one of {', '.join(COLLECTORS)}")
    workers = _positive_int("collector.num_workers", c.get("num_workers", 1))
    if c.name == "ray":
        check_ray(c)
    # a batch is one rollout of every worker, or (async) one worker's whole rollout
    each = c.name == "multiasync" or (c.name == "ray" and not c.sync)
    per_batch = cfg.env.num_envs * (1 if each else workers)
    if cfg.algo.frames_per_batch % per_batch:
        what = "env.num_envs" if each else "env.num_envs x collector.num_workers"
        raise ConfigError("algo.frames_per_batch", cfg.algo.frames_per_batch,
                          f"it must be a multiple of {what} = {per_batch}")


def check_ray(c: DictConfig) -> None:
    if not isinstance(c.get("ray"), DictConfig):  # collector.name=ray on another group's settings
        raise ConfigError("collector.name", c.name, "pick the Ray collector with collector=ray, which brings its "
                          "collector.ray settings")
    if not isinstance(c.get("sync"), bool):
        raise ConfigError("collector.sync", c.get("sync"), "it must be true (one rollout of every worker per "
                          "batch) or false (the first-ready worker's rollout)")
    if importlib.util.find_spec("ray") is None:
        raise ConfigError("collector", "ray", "Ray is not installed here; pip install -e '.[distributed]' brings it")
    address = c.ray.get("address")
    if address is not None and (not isinstance(address, str) or not address.strip()):
        raise ConfigError("collector.ray.address", address, "use null (a local Ray on 127.0.0.1), auto (the "
                          "cluster `ray start` made) or host:port")
    cpus = c.ray.get("num_cpus")
    if isinstance(cpus, bool) or not isinstance(cpus, (int, float)) or cpus <= 0:
        raise ConfigError("collector.ray.num_cpus", cpus, "it must be a number > 0 (Ray CPUs per worker)")
    _positive_int("collector.ray.memory_mb", c.ray.get("memory_mb"))
    store = c.ray.get("object_store_mb")
    if isinstance(store, bool) or not isinstance(store, int) or store < 100:
        raise ConfigError("collector.ray.object_store_mb", store, "it must be an integer >= 100 (Ray's minimum "
                          "is about 75 MB)")


def curriculum_of(cfg: DictConfig) -> Curriculum | None:
    """The run's curriculum (None for curriculum=none), its stages checked against what the task
    lets a curriculum change."""
    ccfg = cfg.get("curriculum") or {}
    if ccfg.get("name", "none") == "none":
        return None
    task_cls = TASKS[cfg.env.name][0]
    if not task_cls.stage_params:
        raise ConfigError("curriculum", ccfg.get("name"), f"env {cfg.env.name} has no parameters a curriculum "
                          "can change; use curriculum=none")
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


@dataclass
class RunPlan:
    cfg: DictConfig
    run_dir: Path
    action_mode: str
    resume: bool


def plan_run(cfg: DictConfig) -> RunPlan:
    """Check everything a training run needs; return where and how it will run."""
    check_env(cfg.env)
    check_algo(cfg.algo)
    action_mode = resolve_action_mode(cfg.env, cfg.algo.name)
    check_networks(cfg.algo, probe_task(cfg.env, action_mode))
    eval_env = eval_env_config(cfg)
    if eval_env is not cfg.env:  # evaluations change some keys: that env must build too
        probe_task(eval_env, action_mode)
    check_collector(cfg)
    _positive_int("total_frames", cfg.total_frames)
    for backend in cfg.logger.backends:
        if backend not in LOGGER_BACKENDS:
            raise ConfigError("logger.backends", backend, f"choose from {', '.join(LOGGER_BACKENDS)}")
    curriculum_of(cfg)  # a malformed curriculum stops here
    EarlyStop.from_config(cfg)
    run_dir = Path(cfg.run_dir)
    resume = cfg.get("resume") is not None
    if resume:
        if not (run_dir / "checkpoints").is_dir():
            raise ConfigError("resume", cfg.resume, "it must be a run folder holding checkpoints/")
    elif run_dir.exists() and any(run_dir.iterdir()):
        raise ConfigError("run_dir", str(run_dir), "that folder already holds a run; choose a new run_dir "
                          "or continue it with resume=<run dir>")
    check_writable_dir("run_dir", run_dir)
    if cfg.get("init_from") and not Path(cfg.init_from).exists():
        raise ConfigError("init_from", cfg.init_from, "it must be an existing checkpoint or run folder")
    return RunPlan(cfg, run_dir, action_mode, resume)
