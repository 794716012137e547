"""Scoring a saved run, a checkpoint or a scripted policy (behind launch/evaluate.py)."""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path
from typing import cast

from omegaconf import DictConfig, OmegaConf
from torchrl.envs.utils import RandomPolicy

from torchrl_nav.config import SEED, check_env, check_writable_dir
from torchrl_nav.envs.builder import task_of
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.evaluate import (
    EvalResult,
    evaluate,
    evaluation_notes,
    make_eval_env,
)
from torchrl_nav.evaluation.loading import load_trained_agent
from torchrl_nav.evaluation.scripted import EXPERT_POLICIES
from torchrl_nav.evaluation.suite import check_suite_env, run_suite, suite_record, write_suite
from torchrl_nav.evaluation.tournament import (
    Entrant,
    entrant_source,
    format_tournament,
    make_entrant,
    run_tournament,
    tournament_record,
)
from torchrl_nav.logging.rerun import SceneRecorder
from torchrl_nav.provenance import git_commit
from torchrl_nav.schema import Dict, Int, List, Str, check_section

# launch/evaluate.py's keys (conf/evaluate.yaml)
EVALUATE_KEYS = {
    "env": Dict(),
    "run": Str(nullable=True, doc="a scripted policy"),
    "checkpoint": Str(nullable=True, doc="the run's newest"),
    "policy": Str(),
    "episodes": Int(ge=1),
    "seed": SEED,
    "env_overrides": Dict(nullable=True, doc="the run's env as trained"),
    "record_envs": Int(ge=0),
    "out": Str(nullable=True, doc="a file named after the time"),
    "tournament": Dict(nullable=True, doc="one policy"),
    "suite": Str(nullable=True, doc="the env as configured"),
}


TOURNAMENT_KEYS = {"policies": List(Str()), "episodes": Int(ge=1), "reference": Dict(nullable=True, doc="none")}


def check_evaluate_keys(cfg: DictConfig) -> None:
    check_section("", cfg, EVALUATE_KEYS, owner="launch/evaluate.py")
    if cfg.get("tournament"):
        check_section("tournament.", cfg.tournament, TOURNAMENT_KEYS)
        if not cfg.tournament.policies:
            raise ConfigError("tournament.policies", [], "list at least one entrant (a run, a shipped name, a planner)")
    out = cfg.get("out")
    if out is not None and (Path(out).is_dir() or not out.endswith(".rrd")):
        raise ConfigError("out", out, "it must be the path of an .rrd file to write")
    if out is not None and Path(out).is_symlink():  # writing it would overwrite the link's target
        raise ConfigError("out", out, f"it is a link (to {os.readlink(out)}); give a plain file path")
    if out is not None:  # before the evaluation, not when its recording is written
        try:
            check_writable_dir("out", Path(out).absolute().parent)
        except ConfigError as err:
            raise ConfigError("out", out, err.allowed) from None


def env_keys_typed(overrides: list[str]) -> tuple[str | None, dict]:
    """The env group and the env.* keys of a command line (what a user typed, not the defaults)."""
    group, dotted = None, []
    for override in overrides:
        key, _, value = override.partition("=")
        key = key.lstrip("+")
        if key == "env":
            group = value
        elif key.startswith("env."):
            dotted.append(f"{key[4:]}={value}")
    keys = OmegaConf.to_container(OmegaConf.from_dotlist(dotted)) if dotted else {}  # nested: reward.collision
    return group, cast(dict, keys)


def score(cfg: DictConfig, overrides: list[str] = ()) -> tuple[EvalResult, Path, str, list[str]]:
    """Evaluate what ``cfg`` names; return the result, the .rrd written, a label and the notes a reader
    needs. ``overrides`` is the command line: env.* keys typed with run= change the run's env, as
    env_overrides does."""
    check_evaluate_keys(cfg)
    explicit: set[str] = set()
    if cfg.policy == "trained":
        if not cfg.run and not cfg.checkpoint:
            raise ConfigError("run", None, "policy=trained needs run=<run dir> (or checkpoint=<path>)")
        if not cfg.run and not (Path(cfg.checkpoint).is_dir() and len(Path(cfg.checkpoint).absolute().parents) > 1):
            raise ConfigError(
                "checkpoint", cfg.checkpoint, "it must be a checkpoint folder of a run (<run>/checkpoints/checkpoint-N)"
            )
        run = Path(cfg.run) if cfg.run else Path(cfg.checkpoint).parents[1]
        run_cfg, action_mode, agent, ckpt = load_trained_agent(run, cfg.checkpoint)
        env_cfg, policy = run_cfg.env, agent.eval_policy
        trained_env = run_cfg.env
        group, typed = env_keys_typed(list(overrides))
        if group is not None and group != env_cfg.name:
            raise ConfigError(
                "env", group, f"the run trained on env {env_cfg.name}; a trained policy is scored on its own task"
            )
        changes = {**typed, **(OmegaConf.to_container(cfg.env_overrides) if cfg.get("env_overrides") else {})}
        for key in ("name", "num_envs"):
            if key in changes:
                raise ConfigError(
                    f"env.{key}",
                    changes[key],
                    "an evaluation plays one episode per env of the run's own task; set episodes= instead"
                    if key == "num_envs"
                    else f"the run trained on env {env_cfg.name}",
                )
        if changes:  # e.g. the same policy among more people, or on the user's own maze
            env_cfg = OmegaConf.merge(env_cfg, changes)
            check_env(env_cfg)
            explicit = set(changes)
        label = f"{env_cfg.name}/{run.name}/{ckpt.name}"
        out_dir = run / "rollouts"
    else:
        if cfg.run or cfg.checkpoint:  # two policies asked for: say which one would be scored, never pick
            raise ConfigError(
                "policy", cfg.policy, "run= scores that run's own policy: leave policy= out, or leave run= out"
            )
        if cfg.get("env_overrides"):
            raise ConfigError(
                "env_overrides", dict(cfg.env_overrides), "it changes a run's env (with run=); set env.<key>= here"
            )
        check_env(cfg.env)
        env_cfg, trained_env = cfg.env, None
        explicit = set(env_keys_typed(list(overrides))[1])
        experts = EXPERT_POLICIES.get(env_cfg.name, {})
        if cfg.policy != "random" and cfg.policy not in experts:
            raise ConfigError("policy", cfg.policy, f"choose trained, random or {', '.join(experts) or '(none)'}")
        action_mode = "continuous"
        label = f"{env_cfg.name}/{cfg.policy}"
        out_dir = Path("outputs") / "eval"
        policy = None if cfg.policy == "random" else experts[cfg.policy](env_cfg)
    if cfg.get("suite"):
        return score_suite(cfg, Entrant(label.split("/", 1)[1], policy), env_cfg, out_dir)
    env = make_eval_env(env_cfg, cfg.episodes, cfg.seed, action_mode, explicit=explicit)
    if policy is None:
        policy = RandomPolicy(env.action_spec)
    out = Path(cfg.out) if cfg.out else out_dir / f"eval_{cfg.policy}_{time.strftime('%Y%m%d-%H%M%S')}.rrd"
    out.parent.mkdir(parents=True, exist_ok=True)
    recorder = SceneRecorder(out, app_id=f"torchrl_nav_{env_cfg.name}", blueprint=env.task.scene_blueprint())
    try:
        result = evaluate(
            policy,
            env,
            recorder=recorder,
            record_rows=cfg.record_envs,
            agents=[f"{cfg.policy}_{i}" for i in range(min(cfg.record_envs, cfg.episodes))],
        )
    finally:
        recorder.close()
    return result, out, label, [env_note(env_cfg, trained_env), *evaluation_notes(env, explicit)]


def _flat(tree, prefix: str = "") -> dict:
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def env_note(ran, trained=None, shown: int = 8) -> str:
    """What env an evaluation plays: its name, and where it differs from the env the run trained on."""
    plain = _flat(OmegaConf.to_container(OmegaConf.create(ran), resolve=True))
    if trained is None:
        return f"env {plain.get('name')}: the group's defaults and the keys typed here (a scripted policy)"
    base = _flat(OmegaConf.to_container(OmegaConf.create(trained), resolve=True))
    diffs = [
        f"{k}={plain.get(k)!r} (trained: {base.get(k)!r})"
        for k in sorted(set(plain) | set(base))
        if plain.get(k) != base.get(k) and k != "num_envs"
    ]
    if not diffs:
        return f"env {plain.get('name')}: the run's own config"
    more = f" and {len(diffs) - shown} more" if len(diffs) > shown else ""
    return f"env {plain.get('name')}, other than the run trained in: {', '.join(diffs[:shown])}{more}"


def score_suite(cfg: DictConfig, entrant: Entrant, env_cfg, out_dir: Path):
    """One policy on every scenario of ``cfg.suite`` (what score() returns, with the suite's table)."""
    check_suite_env(cfg.suite, env_cfg)
    out = Path(cfg.out) if cfg.out else out_dir / f"suite_{cfg.suite}_{time.strftime('%Y%m%d-%H%M%S')}.rrd"
    results = suite_results(cfg, [entrant], env_cfg, out, cfg.episodes)
    record = suite_record(results, cfg.episodes, cfg.seed)
    table = write_suite(record, out)
    notes = [f"{len(results)} scenarios of scenarios/{cfg.suite}/, each a seeded family: {cfg.episodes} cases each"]
    return SuiteResult(table), out, f"{env_cfg.name}/{entrant.name} on suite {cfg.suite}", notes


class SuiteResult:
    """A suite's table where score()'s callers expect an EvalResult (format_table prints it as it is)."""

    def __init__(self, table: str):
        self.table = table


def suite_results(cfg: DictConfig, entrants: list, env_cfg, out: Path, episodes: int):
    out.parent.mkdir(parents=True, exist_ok=True)
    recorder = SceneRecorder(out, app_id=f"torchrl_nav_{env_cfg.name}_suite", blueprint=None)
    try:
        return run_suite(entrants, env_cfg, cfg.suite, episodes, cfg.seed, recorder)
    finally:
        recorder.close()


def format_table(result: EvalResult, label: str, notes: list[str] = ()) -> str:
    if isinstance(result, SuiteResult):
        return "\n".join([f"{label}:", *[f"note: {note}" for note in notes], result.table])
    n = len(next(iter(result.per_episode.values())))
    lines = [
        f"{label}: {n} episodes (mean +- 95% CI)",
        *[f"note: {note}" for note in notes],
        f"{'metric':<24}{'mean':>12}{'ci95':>10}",
    ]
    for name, (mean, half) in result.summary().items():
        mark = " *" if name == result.headline else ""
        lines.append(f"{name:<24}{mean:>12.3f}{half:>10.3f}{mark}")
    return "\n".join(lines)


def tournament(cfg: DictConfig) -> tuple[str, Path]:
    """Play ``cfg.tournament.policies`` on the same games; return the table and the .rrd."""

    check_evaluate_keys(cfg)
    check_env(cfg.env)
    t = cfg.tournament
    if cfg.get("suite"):
        check_suite_env(cfg.suite, cfg.env)
    entrants = [make_entrant(spec, cfg.env) for spec in t.policies]  # every entrant checked before any file
    commit = git_commit()  # the code that plays, read before the (long) run
    if cfg.get("suite"):
        stamp = time.strftime("%Y%m%d-%H%M%S")
        out = Path(cfg.out) if cfg.out else Path("outputs") / "eval" / f"suite_{cfg.suite}_{stamp}.rrd"
        results = suite_results(cfg, entrants, cfg.env, out, t.episodes)
        record = suite_record(results, t.episodes, cfg.seed)
        command = "python launch/evaluate.py " + " ".join(sys.argv[1:])
        record.update(policies=list(t.policies), commit=commit, rrd=str(out), command=command)
        record["sources"] = {spec: entrant_source(spec) for spec in t.policies}
        return write_suite(record, out), out
    out = Path(cfg.out) if cfg.out else Path("outputs") / "eval" / f"tournament_{time.strftime('%Y%m%d-%H%M%S')}.rrd"
    out.parent.mkdir(parents=True, exist_ok=True)
    blueprint = task_of(cfg.env).scene_blueprint()
    recorder = SceneRecorder(out, app_id=f"torchrl_nav_{cfg.env.name}", blueprint=blueprint)
    try:
        results = run_tournament(entrants, cfg.env, t.episodes, cfg.seed, recorder)
    finally:
        recorder.close()
    reference = dict(t.reference) if t.get("reference") else None
    record = tournament_record(results, t.episodes, cfg.seed, reference)
    record.update(
        policies=list(t.policies),
        env=OmegaConf.to_container(cfg.env),
        commit=commit,
        rrd=str(out),
        sources={spec: entrant_source(spec) for spec in t.policies},
    )
    out.with_suffix(".json").write_text(json.dumps(record, indent=1))
    return format_tournament(results, reference), out
