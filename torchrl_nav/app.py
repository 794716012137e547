"""Entry-point logic behind launch/*.py: config checks, one-line errors, resume."""

from __future__ import annotations

import errno
import os
import sys
import traceback
from pathlib import Path
from typing import NoReturn, cast

from omegaconf import DictConfig, OmegaConf

from torchrl_nav.errors import ConfigError
from torchrl_nav.kernels import check_mode, configure_torch
from torchrl_nav.paths import CONF_DIR

GROUPS = ("env", "algo", "curriculum", "collector", "logger", "experiment", "tournament")


def fail(message: str) -> NoReturn:
    """One line and exit code 2; HYDRA_FULL_ERROR=1 also prints the traceback (for debugging)."""
    if os.environ.get("HYDRA_FULL_ERROR") == "1" and sys.exc_info()[0] is not None:
        traceback.print_exc()
    print(f"error: {message}", file=sys.stderr)
    sys.exit(2)


def check_kernel_mode() -> None:
    try:
        check_mode()
    except ConfigError as err:
        fail(str(err))


NULLABLE_GROUPS = ("experiment", "tournament")  # the groups a run may go without (leaving them out)
HYDRA_KEYS_REFUSED = {"hydra.run.dir": "run_dir= names the run folder"}


def check_group_overrides(argv: list[str]) -> None:
    """Reject an unknown, removed or null group option (env=foo, ~algo, algo=null) and the Hydra keys the
    app does not honour, in one sentence, before Hydra composes anything."""
    for arg in argv:
        key, sep, value = arg.lstrip("+~").partition("=")
        if key in HYDRA_KEYS_REFUSED:
            fail(str(ConfigError(key, value, f"{HYDRA_KEYS_REFUSED[key]}; use it instead")))
        if key not in GROUPS:
            continue
        options = sorted(p.stem for p in (CONF_DIR / key).glob("*.yaml"))
        if arg.startswith("~") or (sep and value in ("null", "")):
            typed = arg.partition("=")[0]
            if key in NULLABLE_GROUPS:
                fail(
                    str(ConfigError(typed, value, f"leave {key}= out for none, or choose one of {', '.join(options)}"))
                )
            fail(str(ConfigError(typed, value, f"a run needs one; choose one of {', '.join(options)}")))
        if not sep:
            continue
        for choice in value.split(","):  # multirun: env=a,b
            if choice not in options:
                fail(str(ConfigError(key, choice, f"choose one of {', '.join(options)}")))


# what a continued run may change: how long it runs, what it logs, how it is evaluated and saved;
# anything else would change what is trained (env, algo, networks, seed, curriculum, collector layout)
RESUME_MAY_CHANGE = ("total_frames", "progress", "torch_threads")
RESUME_MAY_CHANGE_UNDER = ("logger.", "eval.", "checkpoint.", "early_stop.")


def check_resume_overrides(overrides: list[str], run_dir: str) -> list[str]:
    """The key=value overrides a resume applies; anything else is refused in one sentence."""
    kept = []
    for override in overrides:
        key, _, value = override.partition("=")
        name = key.lstrip("+~")
        if name == "resume":
            continue
        if name == "run_dir" and Path(value).absolute() == Path(run_dir).absolute():
            continue
        if not (name in RESUME_MAY_CHANGE or name.startswith(RESUME_MAY_CHANGE_UNDER)) or key.startswith("~"):
            raise ConfigError(
                key,
                value,
                "a resumed run continues as it was trained; resume= may change "
                "total_frames, progress, torch_threads and logger.*, eval.*, checkpoint.*, early_stop.* "
                "keys; start a new run (init_from=<run dir> starts from its weights)",
            )
        kept.append(override)
    return kept


def check_composes(config_name: str, argv: list[str]) -> None:
    """Compose the config as Hydra will, so a key the config lacks (or a + on one it has) is refused in
    one sentence naming it, not in Hydra's multi-line message with exit code 1."""
    import re

    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException

    overrides = [a for a in argv if not a.startswith("-") and not a.startswith(("hydra.", "hydra/"))]
    try:
        with initialize_config_dir(version_base=None, config_dir=str(CONF_DIR)):
            compose(config_name=config_name, overrides=overrides)
    except HydraException as err:
        text = str(err)
        quoted = re.search(r"'([^']+)'", text)
        key = quoted.group(1) if quoted else ""
        typed = next((o for o in overrides if o.lstrip("+~").split("=")[0] == key), None)
        if typed is None:
            fail(text.strip().splitlines()[0])
        name, _, value = typed.partition("=")
        if "already" in text:
            fail(str(ConfigError(name, value, f"{key} is already in the config; set it with {key}={value}")))
        if "not in struct" in text or "Could not override" in text:
            fail(
                str(
                    ConfigError(
                        key,
                        value,
                        f"the config has no key {key}; +{key}={value} adds one (the key "
                        "must then be one the code declares)",
                    )
                )
            )
        fail(str(ConfigError(name, value, text.strip().splitlines()[0])))


def check_sweep_jobs(argv: list[str]) -> None:
    """``-m``: compose and check every job of a grid sweep before the first one starts, so a bad
    value in job N does not wait for jobs 0..N-1 to train. Ranges an optimiser samples (Optuna's
    interval(...)) are checked by each trial as it starts."""
    import tempfile

    from hydra import compose, initialize_config_dir
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from torchrl_nav.config import plan_run

    args = [a for a in argv if not a.startswith("-") and not a.startswith(("hydra.", "hydra/"))]
    parsed = OverridesParser.create().parse_overrides(args)
    if any(o.is_sweep_override() and not o.is_discrete_sweep() for o in parsed):
        return
    jobs = BasicSweeper.split_arguments(parsed, None)[0]
    with tempfile.TemporaryDirectory() as scratch, initialize_config_dir(version_base=None, config_dir=str(CONF_DIR)):
        for number, job in enumerate(jobs):
            cfg = compose(config_name="config", overrides=[*job, f"run_dir={scratch}/job{number}"])
            try:
                cfg = cast(DictConfig, OmegaConf.create(OmegaConf.to_container(cfg, resolve=True)))
                if cfg.get("resume"):
                    continue  # a resumed job is checked against its own saved run when it starts
                plan_run(cfg)
            except ConfigError as err:
                fail(f"{err} (sweep job {number}: {' '.join(job)}; no job was started)")


def frames_done(ckpt: Path) -> int | None:
    """The frames a verified checkpoint had trained (its progress component), or None if it does not say."""
    import json

    for state in ckpt.glob("components/*-progress/state.json"):
        try:
            items = json.loads(state.read_text())["items"]
            return int(next(v["value"] for k, v in items if k.get("value") == "frames"))
        except (KeyError, StopIteration, TypeError, ValueError):
            return None
    return None


def resolve_resume(cfg: DictConfig, overrides: list[str] | None = None) -> DictConfig:
    """``resume=<run dir>``: the config saved in its newest verified checkpoint, with this command's
    allowed overrides on top."""
    from torchrl.checkpoint import resume_config

    from torchrl_nav.checkpoints import resume_checkpoint

    if overrides is None:
        from hydra.core.hydra_config import HydraConfig

        overrides = list(HydraConfig.get().overrides.task)
    from torchrl_nav.config import check_run_parts
    from torchrl_nav.provenance import check_config_unchanged

    run_dir = Path(cfg.resume)
    check_run_parts("resume", run_dir)  # before anything is read from it
    check_config_unchanged(run_dir)
    overrides = check_resume_overrides(overrides, str(run_dir))
    given = OmegaConf.from_dotlist([o.lstrip("+") for o in overrides])
    fallback = OmegaConf.select(given, "checkpoint.fallback", default=cfg.checkpoint.get("fallback", False))
    if not isinstance(fallback, bool):
        raise ConfigError("checkpoint.fallback", fallback, "it must be true or false")
    ckpt, _ = resume_checkpoint(run_dir, fallback)
    if ckpt is None:  # stopped before its first checkpoint: nothing was trained, it starts over as it was
        from torchrl_nav.config import RUN_KEYS

        try:
            saved = OmegaConf.load(run_dir / "config.yaml")
        except Exception:  # noqa: BLE001  (any damage: the same sentence)
            raise ConfigError("resume", str(run_dir), "its config.yaml cannot be read") from None
        missing = [k for k in RUN_KEYS if k not in saved]
        if missing:
            raise ConfigError(
                "resume", str(run_dir), f"its config.yaml is not a training run's (it has no {missing[0]})"
            )
        resumed = OmegaConf.merge(saved, OmegaConf.from_dotlist([o.lstrip("+") for o in overrides]))
    else:
        resumed = resume_config(cfg, ckpt, overrides=overrides)
        done = frames_done(ckpt)
        asked = OmegaConf.select(given, "total_frames", default=None)
        if done is not None and asked is not None and int(asked) < done:
            raise ConfigError(
                "total_frames",
                asked,
                f"the run has trained {done} frames already; a resume continues to more (or leave it out)",
            )
    resumed.run_dir = str(run_dir)
    resumed.resume = str(run_dir)
    return cast(DictConfig, resumed)


def unique_run_dir(cfg: DictConfig) -> None:
    """In a multirun each job's run folder is its sweep folder (multirun/<date>/<time>/<job>, where
    launch/sweep_summary.py gathers them), or, with run_dir given, that name plus the job number."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized():  # called outside a Hydra app (tests)
        return
    hc = HydraConfig.get()
    if hc.mode == RunMode.MULTIRUN and cfg.get("resume") is None:
        if any(o.startswith("run_dir=") for o in hc.overrides.task):
            cfg.run_dir = f"{cfg.run_dir}_job{hc.job.num}"
        else:
            cfg.run_dir = str(Path(hc.sweep.dir) / str(hc.sweep.subdir))


def train_main(cfg: DictConfig) -> float | None:
    from torchrl_nav.config import plan_run
    from torchrl_nav.train import run_training

    try:
        if cfg.get("resume"):
            cfg = resolve_resume(cfg)
        else:
            cfg = cast(DictConfig, OmegaConf.create(OmegaConf.to_container(cfg, resolve=True)))
            unique_run_dir(cfg)
        plan = plan_run(cfg)
    except ConfigError as err:
        fail(str(err))
    print(f"run folder: {plan.run_dir}")
    from torchrl_nav.collectors import WorkerDied
    from torchrl_nav.numerics import NumericalFault
    from torchrl_nav.train import Interrupted

    try:
        final = run_training(plan)
    except (NumericalFault, ConfigError, WorkerDied) as fault:  # a NaN, a dead worker, an unreadable checkpoint
        fail(str(fault))
    except Interrupted as stopped:  # saved, not finished: 143 (SIGTERM) or 130 (SIGINT), as a shell reports them
        print(f"stopped: {stopped}", file=sys.stderr)
        sys.exit(stopped.exit_code)
    except (OSError, RuntimeError) as err:  # torch's memory-mapped tensors report a full disk as RuntimeError
        full = getattr(err, "errno", None) in (errno.ENOSPC, errno.EDQUOT) or "No space left on device" in str(err)
        if not full:
            raise
        # a checkpoint is staged then renamed, so the newest one that was published is whole
        fail(
            f"run_dir={str(plan.run_dir)!r} is not allowed: its disk is full; the newest checkpoint is intact "
            f"(the one being written was not published): free space, then resume={plan.run_dir}"
        )
    headline = [k for k in final if not k.endswith("_ci95")]
    for k in sorted(headline):
        print(f"{k} = {final[k]:.3f} +- {final.get(k + '_ci95', float('nan')):.3f} (95% CI)")
    return final.get("eval/return")


def evaluate_main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    from torchrl_nav.evaluation.scoring import format_table, score, tournament

    overrides = list(HydraConfig.get().overrides.task) if HydraConfig.initialized() else []
    configure_torch()
    try:
        if cfg.get("tournament"):
            text, rrd = tournament(cfg)
        else:
            result, rrd, label, notes = score(cfg, overrides)
            text = format_table(result, label, notes)
    except ConfigError as err:
        fail(str(err))
    print(text)
    print(f"recording: {rrd}")


HELP_FLAGS = ("--help", "-h", "--cfg", "-c", "--info")


def _run_hydra(config_name: str, main) -> None:
    import hydra  # (Hydra reads sys.argv itself)

    hydra.main(version_base=None, config_path=str(CONF_DIR), config_name=config_name)(main)()


def train_cli() -> None:
    """``python launch/train.py ...`` and the ``torchrl-nav-train`` console script: every override checked
    (and, with -m, every sweep job planned) before Hydra starts a run."""
    argv = sys.argv[1:]
    check_kernel_mode()
    check_group_overrides(argv)
    if "-m" in argv or "--multirun" in argv:
        check_sweep_jobs(argv)
    elif not any(a in argv for a in HELP_FLAGS):
        check_composes("config", argv)
    _run_hydra("config", train_main)


def evaluate_cli() -> None:
    """``python launch/evaluate.py ...`` and the ``torchrl-nav-evaluate`` console script."""
    argv = sys.argv[1:]
    if any(a.partition("=")[0] in ("run", "checkpoint") for a in argv):
        # env.<key>= changes the run's own env (as env_overrides does), whose keys this command's default env
        # does not have: add them, nested keys included, for score() to apply to the run's env
        argv = [f"++{a}" if a.startswith("env.") else a for a in argv]
        sys.argv[1:] = argv
    check_kernel_mode()
    check_group_overrides(argv)
    if not any(a in argv for a in HELP_FLAGS):
        check_composes("evaluate", argv)
    _run_hydra("evaluate", evaluate_main)
