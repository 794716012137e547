"""The same seed and config give the same numbers, run after run."""

from __future__ import annotations

import csv

import pytest

from torchrl_nav.config import plan_run
from torchrl_nav.train import run_training

from conftest import TINY, make_cfg

# drone2d's runs evaluate 20-s games (the 100-s game is most of a short run's time)
SHORT_GAME = "+eval.env.game_seconds=20"
SHORT = {
    "ppo": ["algo=ppo", "algo.frames_per_batch=1024", "algo.minibatch_size=256", "total_frames=4096", SHORT_GAME],
    "sac": [
        "algo=sac",
        "algo.frames_per_batch=256",
        "algo.warmup_frames=256",
        "algo.utd_ratio=0.05",
        "algo.buffer_size=2048",
        "total_frames=1024",
        SHORT_GAME,
    ],
    "dqn": [
        "algo=dqn",
        "algo.frames_per_batch=256",
        "algo.warmup_frames=256",
        "algo.utd_ratio=0.05",
        "algo.buffer_size=2048",
        "total_frames=1024",
        SHORT_GAME,
    ],
    "ddpg": [
        "algo=ddpg",
        "algo.frames_per_batch=256",
        "algo.warmup_frames=256",
        "algo.utd_ratio=0.05",
        "algo.buffer_size=2048",
        "total_frames=1024",
        SHORT_GAME,
    ],
    # the compiled crowd, geometry and LiDAR kernels, and a curriculum, are deterministic too
    "ppo-social_nav-curriculum": [
        "env=social_nav",
        "algo=ppo",
        "curriculum=four_stage",
        "algo.frames_per_batch=512",
        "algo.minibatch_size=256",
        "algo.hidden=[16,16]",
        "total_frames=2048",
        "curriculum.gates=[{max_frames: 512}, {max_frames: 512}, {max_frames: 512}]",
    ],
    "imitation-maze": [
        "env=maze",
        "env.cells=[3,3]",
        "env.mode=solo",
        "algo=imitation",
        "algo.frames_per_batch=512",
        "algo.hidden=[16,16]",
        "algo.buffer_size=4096",
        "total_frames=2048",
    ],
    "ddpg-target_follow-wheeled": [
        "env=target_follow",
        "env.robot=wheeled",
        "+eval.env.episode_seconds=30",  # evaluations of 300 steps, not 1200
        "algo=ddpg",
        "algo.frames_per_batch=256",
        "algo.warmup_frames=256",
        "algo.utd_ratio=0.05",
        "algo.buffer_size=2048",
        "total_frames=1024",
    ],
}


def metrics(path):
    with open(path) as f:
        # wall-clock columns (perf/, time/) differ by nature; everything else must match
        return [{k: v for k, v in row.items() if not k.startswith(("perf/", "time/"))} for row in csv.DictReader(f)]


FAST = {"ppo", "sac"}  # the fast tier: one on-policy and one off-policy run; the slow tier every row


@pytest.mark.parametrize("algo", [a if a in FAST else pytest.param(a, marks=pytest.mark.slow) for a in sorted(SHORT)])
def test_same_seed_same_metrics(algo, tmp_path):
    runs = []
    for i in range(2):
        cfg = make_cfg(TINY + SHORT[algo] + [f"run_dir={tmp_path / str(i)}", "eval.interval=4"])
        run_training(plan_run(cfg))
        runs.append(metrics(tmp_path / str(i) / "metrics.csv"))
    assert runs[0] == runs[1] and len(runs[0]) >= 4
