"""Ship a trained policy: pretrained/<name>/ with its config, its network weights (no
optimiser, no replay buffer) and a manifest of the exact command, commit, seed and score."""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

from omegaconf import OmegaConf
from torchrl.checkpoint import Checkpoint

from torchrl_nav.checkpoints import VerifiedCheckpoint
from torchrl_nav.config import SEED
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.best_policy import BEST, best_info
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.evaluation.loading import load_trained_agent, run_and_checkpoint
from torchrl_nav.paths import PRETRAINED_DIR
from torchrl_nav.schema import Int

PRETRAINED = PRETRAINED_DIR


def ship_run(
    run: str | Path,
    name: str,
    episodes: int = 20,
    seed: int = 1000,
    checkpoint: str | None = None,
    replace: bool = False,
) -> dict:
    """Copy ``run``'s newest checkpoint (or ``checkpoint``: a path, or "best" for the run's best periodic
    evaluation, checkpoints/best) to pretrained/``name``, scored over ``episodes`` from ``seed``.  The
    best checkpoint was picked on the training run's own evaluation episodes: score it from another
    seed for an unbiased number.  A name already shipped is refused unless ``replace``, and then only by
    a policy of the same task and algorithm; the old one stays until the new one has loaded verified."""
    if not name or Path(name).name != name or name in (".", ".."):
        raise ConfigError("name", name, "it must be a plain folder name under pretrained/")
    Int(ge=1).check("--episodes", episodes)
    SEED.check("--seed", seed)
    run = Path(run)
    if not (run / "run.json").is_file():
        raise ConfigError("run", str(run), "it must be a training run folder (config.yaml, run.json, checkpoints/)")
    check_replacement(run, PRETRAINED / name, replace)
    if checkpoint == BEST:
        checkpoint = run / "checkpoints" / BEST
        if not checkpoint.is_dir():
            raise ConfigError("checkpoint", "best", f"{run} has no checkpoints/best (runs with checkpoint.keep_best)")
    cfg, action_mode, agent, ckpt = load_trained_agent(run, checkpoint)
    result = evaluate(agent.eval_policy, make_eval_env(cfg.env, episodes, seed, action_mode))

    # written into a staging folder and swapped in at the end: a failed export leaves the shipped policy as it was
    final, out = PRETRAINED / name, PRETRAINED / f".{name}.partial"
    if out.exists():
        shutil.rmtree(out)
    (out / "checkpoints").mkdir(parents=True)
    shutil.copy(run / "config.yaml", out / "config.yaml")
    progress = Checkpoint.manifest(ckpt).get("metadata", {})
    saved_as = ckpt.name
    best = best_info(ckpt)
    if best is not None:  # which evaluation it was: iteration, frames, score
        progress = {**progress, "best": best}
        # named like a rotated checkpoint of that iteration, so the folder resolves as any run's does
        saved_as = f"checkpoint-{progress['best']['iteration']:012d}"
    VerifiedCheckpoint(loss=agent.loss).save(out / "checkpoints" / saved_as)
    summary = {k: {"mean": m, "ci95": h} for k, (m, h) in result.summary().items()}
    manifest = {
        "name": name,
        "env": cfg.env.name,
        "algo": cfg.algo.name,
        "produced_by": json.loads((run / "run.json").read_text()),
        "initialised_from": init_chain(cfg),
        "checkpoint": saved_as,
        "checkpoint_metadata": progress,
        "evaluation": {
            "episodes": episodes,
            "seed": seed,
            "metrics": summary,
            "command": f"python launch/evaluate.py run=pretrained/{name} episodes={episodes} seed={seed}",
        },
        "exported": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2))
    try:  # the new folder must load, verified, before it takes the old one's place
        load_trained_agent(out)
    except BaseException:
        shutil.rmtree(out)
        raise
    swap_in(out, final)
    return manifest


def check_replacement(run: Path, final: Path, replace: bool) -> None:
    """Refuse to ship over an existing policy unless asked to, and never under another task's or algorithm's
    name: a manifest must say what its folder holds."""
    if not final.exists():
        return
    shipped = json.loads((final / "manifest.json").read_text()) if (final / "manifest.json").is_file() else {}
    holds = f"a {shipped.get('algo', '?')} policy for {shipped.get('env', '?')}"
    if not replace:
        raise ConfigError("name", final.name, f"pretrained/{final.name} already holds {holds}; --replace replaces it")
    cfg = OmegaConf.load(run / "config.yaml")
    if (cfg.env.name, cfg.algo.name) != (shipped.get("env"), shipped.get("algo")):
        raise ConfigError(
            "name",
            final.name,
            f"pretrained/{final.name} holds {holds}, and {run} trained {cfg.algo.name} on {cfg.env.name}: "
            "ship it under another name",
        )


def init_chain(cfg) -> list[dict]:
    """The runs whose weights this one started from (``init_from``), newest first, each with its own records
    (command, commit, seed): what reproduces a policy trained in stages. A stage whose records are gone
    is refused: the policy could not be reproduced from the manifest."""
    chain: list[dict] = []
    source = cfg.get("init_from")
    while source:
        run, _ = run_and_checkpoint(Path(str(source)))  # a run, or one checkpoint inside a run
        if (run / "run.json").is_file():
            records = json.loads((run / "run.json").read_text())
        elif (run / "manifest.json").is_file():  # a shipped policy: its own chain is in its manifest
            manifest = json.loads((run / "manifest.json").read_text())
            return [
                *chain,
                {"run": str(source), "produced_by": manifest.get("produced_by", [])},
                *manifest.get("initialised_from", []),
            ]
        else:
            raise ConfigError("init_from", str(source), "a run this policy started from has no run.json to record")
        chain.append({"run": str(source), "produced_by": records})
        source = OmegaConf.load(run / "config.yaml").get("init_from")
    return chain


def swap_in(staging: Path, final: Path) -> None:
    """Put the finished ``staging`` folder at ``final``, moving an existing one aside first and removing
    it last: a crash at any point leaves the old folder or the new one, never a mix."""
    if not final.exists():
        staging.rename(final)
        return
    replaced = final.with_name(f".{final.name}.replaced")
    if replaced.exists():
        shutil.rmtree(replaced)
    final.rename(replaced)
    staging.rename(final)
    shutil.rmtree(replaced)
