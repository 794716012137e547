"""Scoring a saved run, a checkpoint or a scripted policy (behind launch/evaluate.py)."""
from __future__ import annotations

import json
import time
from pathlib import Path

from omegaconf import DictConfig, OmegaConf
from torchrl.envs.utils import RandomPolicy

from torchrl_nav.algos import make_agent
from torchrl_nav.checkpoints import VerifiedCheckpoint, resolve_verified
from torchrl_nav.config import check_env, resolve_action_mode
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluate import EvalResult, evaluate, make_eval_env
from torchrl_nav.experts.registry import EXPERT_POLICIES
from torchrl_nav.logging.rerun import SceneRecorder
from torchrl_nav.provenance import git_commit


def load_trained_agent(run: str | Path, checkpoint: str | Path | None = None):
    """(run config, action mode, agent with the checkpoint's weights, checkpoint path) of a run."""
    run = Path(run)
    if not (run / "config.yaml").is_file():
        raise ConfigError("run", str(run), "it must be a training run folder holding config.yaml")
    cfg = OmegaConf.load(run / "config.yaml")
    path = resolve_verified(checkpoint or run / "checkpoints", "checkpoint" if checkpoint else "run")
    action_mode = resolve_action_mode(cfg.env, cfg.algo.name)
    probe = make_eval_env(cfg.env, 1, 0, action_mode)
    agent = make_agent(cfg.algo, probe)
    VerifiedCheckpoint(loss=agent.loss).load(path, components={"loss"})
    return cfg, action_mode, agent, path


def score(cfg: DictConfig) -> tuple[EvalResult, Path, str]:
    """Evaluate what ``cfg`` names; return the result, the .rrd written and a label."""
    if cfg.policy == "trained":
        if not cfg.run and not cfg.checkpoint:
            raise ConfigError("run", None, "policy=trained needs run=<run dir> (or checkpoint=<path>)")
        run = Path(cfg.run) if cfg.run else Path(cfg.checkpoint).parents[1]
        run_cfg, action_mode, agent, ckpt = load_trained_agent(run, cfg.checkpoint)
        env_cfg, policy = run_cfg.env, agent.eval_policy
        if cfg.get("env_overrides"):  # e.g. the same policy among more people
            env_cfg = OmegaConf.merge(env_cfg, cfg.env_overrides)
            check_env(env_cfg)
        label = f"{env_cfg.name}/{run.name}/{ckpt.name}"
        out_dir = run / "rollouts"
    else:
        check_env(cfg.env)
        env_cfg = cfg.env
        experts = EXPERT_POLICIES.get(env_cfg.name, {})
        if cfg.policy != "random" and cfg.policy not in experts:
            raise ConfigError("policy", cfg.policy, f"choose trained, random or {', '.join(experts) or '(none)'}")
        action_mode = "continuous"
        label = f"{env_cfg.name}/{cfg.policy}"
        out_dir = Path("outputs") / "eval"
        policy = None if cfg.policy == "random" else experts[cfg.policy](env_cfg)
    if not isinstance(cfg.episodes, int) or cfg.episodes < 1:
        raise ConfigError("episodes", cfg.episodes, "it must be an integer >= 1")
    env = make_eval_env(env_cfg, cfg.episodes, cfg.seed, action_mode)
    if policy is None:
        policy = RandomPolicy(env.action_spec)
    out = Path(cfg.out) if cfg.out else out_dir / f"eval_{cfg.policy}_{time.strftime('%Y%m%d-%H%M%S')}.rrd"
    out.parent.mkdir(parents=True, exist_ok=True)
    recorder = SceneRecorder(out, app_id=f"torchrl_nav_{env_cfg.name}", blueprint=env.task.scene_blueprint())
    try:
        result = evaluate(policy, env, recorder=recorder, record_rows=cfg.record_envs,
                          agents=[f"{cfg.policy}_{i}" for i in range(min(cfg.record_envs, cfg.episodes))])
    finally:
        recorder.close()
    return result, out, label


def format_table(result: EvalResult, label: str) -> str:
    n = len(next(iter(result.per_episode.values())))
    lines = [f"{label}: {n} episodes (mean +- 95% CI)", f"{'metric':<24}{'mean':>12}{'ci95':>10}"]
    for name, (mean, half) in result.summary().items():
        mark = " *" if name == result.headline else ""
        lines.append(f"{name:<24}{mean:>12.3f}{half:>10.3f}{mark}")
    return "\n".join(lines)


def tournament(cfg: DictConfig) -> tuple[str, Path]:
    """Play ``cfg.tournament.policies`` on the same games; return the table and the .rrd."""
    from torchrl_nav.tournament import entrant_source, format_tournament, run_tournament, tournament_record

    check_env(cfg.env)
    t = cfg.tournament
    out = Path(cfg.out) if cfg.out else Path("outputs") / "eval" / f"tournament_{time.strftime('%Y%m%d-%H%M%S')}.rrd"
    out.parent.mkdir(parents=True, exist_ok=True)
    from torchrl_nav.envs.registry import TASKS

    blueprint = TASKS[cfg.env.name][0].scene_blueprint()
    recorder = SceneRecorder(out, app_id=f"torchrl_nav_{cfg.env.name}", blueprint=blueprint)
    try:
        results = run_tournament(list(t.policies), cfg.env, t.episodes, cfg.seed, recorder)
    finally:
        recorder.close()
    reference = dict(t.reference) if t.get("reference") else None
    record = tournament_record(results, t.episodes, cfg.seed, reference)
    record.update(policies=list(t.policies), env=OmegaConf.to_container(cfg.env), commit=git_commit(), rrd=str(out),
                  sources={spec: entrant_source(spec) for spec in t.policies})
    out.with_suffix(".json").write_text(json.dumps(record, indent=1))
    return format_tournament(results, reference), out
