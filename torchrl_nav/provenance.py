"""Where a run came from: the exact command, the commit and the seed (run.json, manifests)."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
import time
from pathlib import Path

from torchrl_nav.paths import REPO_ROOT

ROOT = REPO_ROOT


def git_commit() -> str:
    """HEAD's commit, with '+dirty' when the work tree has uncommitted changes."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        return head + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def command_line() -> str:
    return shlex.join(["python", *sys.argv]) if sys.argv and sys.argv[0] else "python"


def config_digest(run_dir: Path) -> str | None:
    """The SHA-256 of the run's config.yaml as written when it started (None before it exists)."""
    import hashlib

    config = run_dir / "config.yaml"
    return hashlib.sha256(config.read_bytes()).hexdigest() if config.is_file() else None


def check_config_unchanged(run_dir: Path) -> None:
    """A resume refuses a run whose config.yaml was edited after it started: the run continues as its
    checkpoint says it was trained, and the file would say otherwise."""
    from torchrl_nav.errors import ConfigError

    try:
        first = json.loads((run_dir / "run.json").read_text())[0].get("config_sha256")
    except (OSError, ValueError, IndexError, KeyError, AttributeError):
        return  # no record to compare with (a run stopped before it wrote one); the checkpoint is verified
    if first is not None and config_digest(run_dir) != first:
        raise ConfigError(
            "resume",
            str(run_dir),
            "its config.yaml was changed after the run started (run.json holds its digest); a resumed run "
            "continues as it was trained: put the file back, or start a new run (init_from= takes its weights)",
        )


def write_run_info(run_dir: Path, seed: int, resumed: bool, kernels: dict | None = None) -> None:
    """run.json: one record per start of the run (a resumed run appends its own), with the CPU kernels
    the learner ran on (torchrl_nav.kernels)."""
    path = run_dir / "run.json"
    records = json.loads(path.read_text()) if path.exists() else []
    records.append(
        {
            "config_sha256": config_digest(run_dir),
            "command": command_line(),
            "commit": git_commit(),
            "seed": seed,
            "resumed": resumed,
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            **({"kernels": kernels} if kernels is not None else {}),
        }
    )
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(records, indent=2))
    tmp.replace(path)
