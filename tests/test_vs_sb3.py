"""The ours-vs-SB3 comparisons: a tiny social_nav run writes all three agents' curves and the
time-to-target fields; drone2d's script still runs and renders its committed results unchanged."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

AGENTS = {"ours", "sb3_default", "sb3_oursettings"}
FRAMES = 1024  # the cap ends every agent long before its wall-clock budget


def test_social_nav_vs_sb3_tiny_run_writes_three_curves_and_time_to_target(tmp_path, monkeypatch):
    import tempfile

    from benchmarks.social_nav_vs_sb3 import TARGET, main

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # ours' run folder lands here, not in /tmp

    main(["--minutes", "1", "--frames", str(FRAMES), "--num-envs", "4", "--eval-episodes", "4",
          "--ours-eval-interval", "1", "--eval-every", "1000", "--out", str(tmp_path)])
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
    r = subprocess.run([sys.executable, "benchmarks/drone2d_vs_sb3.py", "--help"], cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "--minutes" in r.stdout and "--out" not in r.stdout

    from benchmarks.drone2d_vs_sb3 import DRONE2D
    from benchmarks.vs_sb3_common import markdown, summarize

    results = ROOT / "benchmarks" / "results"
    out = json.loads((results / "drone2d_vs_sb3.json").read_text())
    assert markdown(DRONE2D, out) == (results / "drone2d_vs_sb3.md").read_text()
    for a in out["agents"].values():
        assert summarize(DRONE2D, a["curve"]) == a["summary"]
