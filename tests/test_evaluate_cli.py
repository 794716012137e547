"""launch/evaluate.py says what it scores: the env it played and where that differs from the run's own, with
env.<key>= (nested keys too) changing a run's env as env_overrides= does."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def evaluate(monkeypatch, capsys, *args: str) -> str:
    monkeypatch.setattr(sys, "argv", ["launch/evaluate.py", *args])
    try:
        runpy.run_path(str(ROOT / "launch" / "evaluate.py"), run_name="__main__")
    except SystemExit as done:
        assert done.code in (0, None), capsys.readouterr().err[-2000:]
    return capsys.readouterr().out


def test_a_run_scored_on_its_own_env_and_on_a_changed_one(tiny_sac_run, tmp_path, monkeypatch, capsys):
    run = tiny_sac_run.run_dir
    common = [f"run={run}", "episodes=2", "record_envs=0", "env.game_seconds=5"]
    own = evaluate(monkeypatch, capsys, *common, f"out={tmp_path / 'own.rrd'}")
    assert "note: env drone2d, other than the run trained in: game_seconds=5" in own
    changed = evaluate(monkeypatch, capsys, *common, "env.reward.crash=-10", f"out={tmp_path / 'changed.rrd'}")
    assert "reward.crash=-10 (trained: -1000.0)" in changed
    overridden = evaluate(
        monkeypatch, capsys, *common, "env_overrides={reward: {crash: -10}}", f"out={tmp_path / 'over.rrd'}"
    )
    assert "reward.crash=-10 (trained: -1000.0)" in overridden


def test_a_scripted_policy_says_it_plays_the_groups_defaults(tmp_path, monkeypatch, capsys):
    out = evaluate(
        monkeypatch, capsys, "env=drone2d", "policy=pid", "episodes=2", "record_envs=0", f"out={tmp_path / 'p.rrd'}"
    )
    assert "note: env drone2d: the group's defaults and the keys typed here (a scripted policy)" in out
