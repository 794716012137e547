"""Shared fixtures: Hydra-composed configs for in-process runs, small and fast."""

from __future__ import annotations

import torchrl_nav  # noqa: F401  # isort: skip  (first: it pins torch's CPU kernels, chosen when torch loads)
import os

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from torchrl_nav.app import CONF_DIR

os.environ.setdefault("MUJOCO_GL", "egl")
torch.set_num_threads(1)


def make_cfg(overrides: list[str]):
    """The config `python launch/train.py <overrides>` would compose, resolved."""
    with initialize_config_dir(version_base=None, config_dir=str(CONF_DIR)):
        cfg = compose(config_name="config", overrides=overrides)
    return OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))


# a tiny run: 32 drones, short batches, no progress bar, no extra loggers, no Rerun recording (recording a
# 100-s game costs more than a tiny run trains; test_algos records one run, the scene tests the rest)
TINY = [
    "env.num_envs=32",
    "progress=false",
    "logger=none",
    "eval.episodes=8",
    "eval.record_envs=0",
    "checkpoint.interval=2",
]


@pytest.fixture
def tiny_cfg(tmp_path):
    def build(*extra: str):
        return make_cfg(TINY + [f"run_dir={tmp_path / 'run'}", *extra])

    return build


def write_layout(tmp_path, text: str) -> str:
    """A social_nav room file (torchrl_nav/tasks/social_nav/rooms.py) with ``text``; its path."""
    path = tmp_path / "room.yaml"
    path.write_text(text)
    return str(path)


@pytest.fixture
def corridor(tmp_path):
    """A social_nav room: 4 x 4 m, one cylinder 1.5 m ahead of the start, the goal behind the start."""
    return write_layout(
        tmp_path,
        """
room: [4.0, 4.0]
obstacles:
  - {shape: cylinder, radius: 0.25, pos: [1.5, 0.0]}
start: [0.0, 0.0, 0.0]
goal: [-1.5, 0.0]
""",
    )
