"""Loading what training wrote: a run folder (or one of its checkpoints) as its config, action mode and an
agent holding the checkpoint's verified weights."""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

from torchrl_nav.algos import make_agent
from torchrl_nav.checkpoints import VerifiedCheckpoint, resolve_verified
from torchrl_nav.config import resolve_action_mode
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.evaluate import make_eval_env


def load_trained_agent(run: str | Path, checkpoint: str | Path | None = None, checkpoint_key: str = "checkpoint"):
    """(run config, action mode, agent with the checkpoint's weights, checkpoint path) of a run; a damaged
    ``checkpoint`` is reported under ``checkpoint_key`` (the name the entry point's user typed)."""
    run = Path(run)
    if not (run / "config.yaml").is_file():
        raise ConfigError("run", str(run), "it must be a training run folder holding config.yaml")
    cfg = OmegaConf.load(run / "config.yaml")
    path = resolve_verified(checkpoint or run / "checkpoints", checkpoint_key if checkpoint else "run")
    action_mode = resolve_action_mode(cfg.env, cfg.algo.name)
    probe = make_eval_env(cfg.env, 1, 0, action_mode)
    agent = make_agent(cfg.algo, probe)
    VerifiedCheckpoint(loss=agent.loss).load(path, components={"loss"})
    return cfg, action_mode, agent, path


def run_and_checkpoint(path: Path) -> tuple[Path, Path | None]:
    """(run folder, None) for a run or pretrained folder; (its run, the checkpoint) for one checkpoint of
    a run (``<run>/checkpoints/<name>``)."""
    if not (path / "config.yaml").is_file() and (path.parents[1] / "config.yaml").is_file():
        return path.parents[1], path
    return path, None
