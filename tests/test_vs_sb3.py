"""The ours-vs-SB3 comparisons: a tiny social_nav run writes all three agents' curves and the
time-to-target fields; drone2d's script still runs and renders its committed results unchanged."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

AGENTS = {"ours", "sb3_default", "sb3_oursettings"}
FRAMES = 1024  # the cap ends every agent long before its wall-clock budget


@pytest.mark.slow
def test_social_nav_vs_sb3_tiny_run_writes_three_curves_and_time_to_target(tmp_path, monkeypatch):
    import tempfile

    from benchmarks.social_nav_vs_sb3 import TARGET, main

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # ours' run folder lands here, not in /tmp

    main(
        [
            "--minutes",
            "1",
            "--frames",
            str(FRAMES),
            "--num-envs",
            "4",
            "--eval-episodes",
            "4",
            "--ours-eval-interval",
            "1",
            "--eval-every",
            "1000",
            "--out",
            str(tmp_path),
        ]
    )
    out = json.loads((tmp_path / "social_nav_vs_sb3.json").read_text())
    assert (tmp_path / "social_nav_vs_sb3.md").exists() and (tmp_path / "social_nav_vs_sb3.png").exists()
    assert set(out) == {"minutes", "target", "eval", "machine", "torch", "command", "agents"}
    assert out["target"] == TARGET and set(out["agents"]) == AGENTS
    for name, a in out["agents"].items():
        assert "error" not in a, (name, a.get("error"))
        assert a["curve"], name
        for p in a["curve"]:
            assert set(p) == {"wall_s", "frames", "success", "ci95"}
            assert p["wall_s"] > 0 and 0.0 <= p["success"] <= 1.0
        s = a["summary"]
        assert s["frames_total"] == FRAMES, name
        first = next((p for p in a["curve"] if p["success"] >= TARGET), None)
        assert s["wall_s_to_target"] == (first["wall_s"] if first else None)
        assert s["frames_to_target"] == (first["frames"] if first else None)
        assert s["reached_target"] == ("yes" if first else "not reached within budget")
    assert out["agents"]["sb3_oursettings"]["settings"]["n_steps"] == 128  # the experiment's rollout length
    assert out["agents"]["sb3_default"]["settings"] == {"n_envs": 8, "defaults": True}


def test_drone2d_vs_sb3_help_and_renderer_reproduce_its_committed_results():
    r = subprocess.run(
        [sys.executable, "-m", "benchmarks.drone2d_vs_sb3", "--help"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0 and "--minutes" in r.stdout and "--out" not in r.stdout

    from benchmarks.drone2d_vs_sb3 import DRONE2D
    from benchmarks.vs_sb3_common import markdown, summarize

    results = ROOT / "benchmarks" / "results"
    out = json.loads((results / "drone2d_vs_sb3.json").read_text())
    assert markdown(DRONE2D, out) == (results / "drone2d_vs_sb3.md").read_text()
    for a in out["agents"].values():
        assert summarize(DRONE2D, a["curve"]) == a["summary"]


def _curve(*scores):
    return [
        {"wall_s": 10.0 * (i + 1), "frames": 1000 * (i + 1), "balloons": b, "ci95": 1.0} for i, b in enumerate(scores)
    ]


def _fails():
    raise RuntimeError("boom")


def test_compare_runs_agents_side_by_side_in_the_order_asked_and_keeps_failures(tmp_path):
    from benchmarks.drone2d_vs_sb3 import DRONE2D
    from benchmarks.vs_sb3_common import compare, header

    runners = {
        "slow": lambda: (__import__("time").sleep(0.5), {"curve": _curve(50.0, 67.0)})[1],
        "fast": lambda: {"curve": _curve(70.0)},
        "broken": _fails,
    }
    out = header(DRONE2D, 1.0, "20 games", "python -m benchmarks.drone2d_vs_sb3 --parallel 2")
    compare(DRONE2D, out, ["slow", "fast", "broken"], runners, tmp_path, parallel=2)
    saved = json.loads((tmp_path / "drone2d_vs_sb3.json").read_text())
    assert list(saved["agents"]) == ["slow", "fast", "broken"] and saved["parallel"] == 2
    assert saved["agents"]["slow"]["summary"]["wall_s_to_66"] == 20.0
    assert saved["agents"]["fast"]["summary"]["frames_to_66"] == 1000
    assert "boom" in saved["agents"]["broken"]["error"] and saved["agents"]["broken"]["curve"] == []


def test_sb3_policy_acts_one_hot_on_a_discrete_action_space():
    import gymnasium as gym
    import numpy as np
    import torch
    from tensordict import TensorDict

    from benchmarks.vs_sb3_common import SB3Policy

    class Model:
        action_space = gym.spaces.Discrete(5)

        def predict(self, obs, deterministic):
            return np.arange(len(obs)) % 5, None

    td = SB3Policy(Model())(TensorDict({"observation": torch.zeros(7, 3)}, batch_size=[7]))
    assert td["action"].shape == (7, 5) and (td["action"].argmax(-1) == torch.arange(7) % 5).all()
    assert (td["action"].sum(-1) == 1).all()


def test_drone2d_vs_sb3_has_both_crossq_agents_and_passes_the_seed_to_each(monkeypatch):
    import argparse

    from benchmarks import drone2d_vs_sb3

    calls = []
    monkeypatch.setattr(drone2d_vs_sb3, "run_ours", lambda cmp, *a, extra, **k: calls.append(("ours", extra)))
    monkeypatch.setattr(drone2d_vs_sb3, "run_sb3", lambda cmp, name, agent, *a, seed, **k: calls.append((name, seed)))
    args = argparse.Namespace(minutes=1.0, ours_eval_interval=10, eval_every=25.0, stop_at_target=True)
    _, agents = drone2d_vs_sb3.runners("sac", args, seed=3)
    assert {"ours", "ours_crossq", "sb3_oursettings", "sb3_crossq"} <= set(agents)
    agents["ours_crossq"](), agents["sb3_crossq"]()
    assert calls == [("ours", ["algo=crossq", "seed=3"]), ("sb3_crossq", 3)]
    crossq = drone2d_vs_sb3.sb3_crossq_oursettings()
    assert crossq.kwargs["policy_kwargs"]["net_arch"] == {"pi": [64, 64], "qf": [256, 256]}
    assert crossq.kwargs["train_freq"] * drone2d_vs_sb3.SB3_N_ENVS == 16  # one update per 16 env steps, as ours


def test_rolling_success_counts_whole_batches_until_the_window_holds():
    from benchmarks.harness import RollingSuccess, rolling_success_rows

    r = RollingSuccess(window=100)
    assert r.add(60, 30) is None  # 60 episodes: not yet a window
    assert r.add(60, 60) == 90 / 120  # both batches: the newest alone holds fewer than 100
    assert r.add(100, 10) == 10 / 100  # the newest batch holds the window: the older ones leave
    rows = [
        {"frames": "256", "train/episodes": "", "train/success": ""},  # a batch that ended no episode
        {"frames": "512", "train/episodes": "50", "train/success": "1.0"},
        {"frames": "768", "train/episodes": "50", "train/success": "0.0"},
    ]
    assert [(row["frames"], rate) for row, rate in rolling_success_rows(rows, 100)] == [("768", 0.5)]


def test_kuka_vs_sb3_gives_sb3_our_conv_net_and_our_dqn_numbers():
    """SB3's Q-network is ours layer for layer (the same ConvTrunk and [128] head), and the schedule is
    the experiment's: one gradient step per 8 frames on 8 envs, the same batch, lr, tau and epsilon."""
    import gymnasium as gym
    import torch

    import torchrl_nav  # noqa: F401  (registers the gym ids)
    from benchmarks.harness import composed_config
    from benchmarks.kuka_vs_sb3 import EXPERIMENT, comparison, sb3_agent
    from torchrl_nav.algos.dqn import q_network
    from torchrl_nav.envs.builder import make_env

    cfg = composed_config([EXPERIMENT])
    agent = sb3_agent(cfg.algo)
    assert (agent.n_envs, agent.kwargs["train_freq"], agent.kwargs["gradient_steps"]) == (8, 1, 1)
    assert agent.kwargs["batch_size"] == 128 and agent.kwargs["tau"] == cfg.algo.tau == 0.01
    cmp = comparison(0.5)
    env = gym.make(cmp.gym_id, **cmp.gym_kwargs)
    assert env.observation_space.shape == (1, 48, 48) and env.action_space.n == 7
    model = agent.algo(
        "CnnPolicy",
        env,
        seed=0,
        device="cpu",
        buffer_size=64,
        **{k: v for k, v in agent.kwargs.items() if k != "buffer_size"},
    )
    ours = q_network(cfg.algo, make_env(cfg.env, 1, 0, action_mode="discrete"), 7)
    theirs = model.policy.q_net
    assert [tuple(p.shape) for p in theirs.parameters()] == [tuple(p.shape) for p in ours.parameters()]
    image = torch.randint(0, 256, (2, 1, 48, 48), dtype=torch.uint8)
    assert theirs(image.float()).shape == ours(image).shape == (2, 7)
