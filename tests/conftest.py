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


# one finished tiny SAC run for the tests that only read a run folder (they change a copy, never this one):
# a checkpoint and an evaluation every batch, the best evaluation kept, the last two checkpoints kept
TINY_SAC_RUN = [
    "algo=sac",
    "algo.frames_per_batch=256",
    "algo.warmup_frames=256",
    "algo.utd_ratio=0.02",
    "algo.batch_size=64",
    "total_frames=1024",
    "eval.interval=1",
    "checkpoint.interval=1",
    "checkpoint.keep_last=2",
    "+eval.env.game_seconds=20",
]


@pytest.fixture(scope="session")
def tiny_sac_run(tmp_path_factory):
    """The plan of a finished tiny SAC run on drone2d, shared by every test of a worker process."""
    from torchrl_nav.config import plan_run
    from torchrl_nav.train import run_training

    plan = plan_run(make_cfg(TINY + [f"run_dir={tmp_path_factory.mktemp('tiny_sac') / 'run'}", *TINY_SAC_RUN]))
    run_training(plan)
    return plan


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
