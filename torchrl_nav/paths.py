"""Where the repository's shipped files live: the MJCF models, the Hydra configs, the pretrained policies,
and the root that relative scenario paths (scenarios/...) are read from."""

from __future__ import annotations

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
MJCF_DIR = REPO_ROOT / "envs_mjcf"
CONF_DIR = REPO_ROOT / "conf"
PRETRAINED_DIR = REPO_ROOT / "pretrained"
