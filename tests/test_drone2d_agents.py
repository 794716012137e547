"""benchmarks/drone2d_agents.py in collect-only mode, on fake run folders (no training)."""

from __future__ import annotations

import csv
import json

import pytest

from benchmarks.drone2d_agents import main

COLUMNS = [
    "iteration",
    "frames",
    "time/elapsed_s",
    "train/return",
    "eval/balloons_per_100s",
    "eval/balloons_per_100s_ci95",
]


def fake_run(path, evals, *, algo="sac", differential=0.003, total=None, done=True):
    """A run folder: one training row per iteration, an evaluation every 2nd; evals = [(balloons, ci)].
    done: the final evaluation is merged into the last row (and its .rrd recorded)."""
    (path / "checkpoints").mkdir(parents=True)
    (path / "rollouts").mkdir()
    rows, iteration = [], 0
    for balloons, ci in evals:
        for k in (1, 2):
            iteration += 1
            row = {
                "iteration": iteration,
                "frames": 2048 * iteration,
                "time/elapsed_s": 1.5 * iteration,
                "train/return": -100.0,
            }
            if k == 2:
                row.update({"eval/balloons_per_100s": balloons, "eval/balloons_per_100s_ci95": ci})
            rows.append(row)
    if not done:
        rows.append(
            {
                "iteration": iteration + 1,
                "frames": 2048 * (iteration + 1),
                "time/elapsed_s": 1.5 * (iteration + 1),
                "train/return": -90.0,
            }
        )
    with open(path / "metrics.csv", "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS)
        w.writeheader()
        w.writerows(rows)
    if done:
        (path / "rollouts" / f"eval_{rows[-1]['iteration']:06d}.rrd").write_bytes(b"")
    (path / "run.json").write_text(
        json.dumps(
            [
                {
                    "command": f"python launch/train.py algo={algo}",
                    "commit": "abc",
                    "seed": 0,
                    "resumed": False,
                    "started": "2026-12-14T00:00:00",
                }
            ]
        )
    )
    best = max(range(len(evals)), key=lambda i: evals[i][0])
    (path / "checkpoints" / "best.json").write_text(
        json.dumps(
            {
                "metric": "eval/balloons_per_100s",
                "score": evals[best][0],
                "iteration": 2 * (best + 1),
                "frames": 4096 * (best + 1),
            }
        )
    )
    (path / "config.yaml").write_text(
        f"seed: 0\ntotal_frames: {total or rows[-1]['frames']}\nalgo:\n  name: {algo}\n"
        f"env:\n  name: drone2d\n  differential: {differential}\n  discrete_set: paper\n"
    )
    return path


@pytest.fixture
def runs(tmp_path):
    big = fake_run(tmp_path / "big", [(10.0, 2.0), (40.0, 1.5), (67.0, 1.0), (60.0, 1.2), (70.0, 1.0)])
    small = fake_run(tmp_path / "small", [(5.0, 1.0), (9.0, 1.0), (12.0, 1.0)], differential=0.0006)
    dqn = fake_run(tmp_path / "dqn", [(1.0, 0.5), (3.0, 0.5)], algo="dqn", total=100_000, done=False)
    return tmp_path, big, small, dqn


def collect(out, **named):
    return main(["--runs", *[f"{k}={v}" for k, v in named.items()], "--out", str(out)])


def test_collect_mode_reads_best_final_time_to_66_and_writes_json_md_png(runs):
    tmp, big, small, dqn = runs
    out = tmp / "out"
    collect(out, sac_big=big, sac_small=small, dqn=dqn)
    saved = json.loads((out / "drone2d_agents.json").read_text())
    assert saved["settings"]["agents"] == []  # --runs alone trains nothing
    a, b, d = (saved["agents"][k] for k in ("sac_big", "sac_small", "dqn"))
    assert a["kind"] == "sac_d003" and b["kind"] == "sac_d0006" and d["kind"] == "dqn"
    assert a["best"] == {"frames": 20480, "elapsed_s": 15.0, "balloons": 70.0, "ci95": 1.0}
    assert a["final"]["balloons"] == 70.0 and a["finished"] and a["frames"] == 20480
    assert a["first_66"] == {"frames": 12288, "elapsed_s": 9.0}  # 67 at the 3rd evaluation, not the final 70
    assert b["first_66"] is None and b["best"]["balloons"] == 12.0
    assert a["best_json"]["score"] == 70.0 and a["commands"] == ["python launch/train.py algo=sac"]
    assert len(a["curve"]) == 5 and a["source"] == "collected" and a["wall_s"] is None
    assert not d["finished"] and d["final"]["balloons"] == 3.0 and d["frames"] == 10240
    assert "66 balloons per 100-s game" in a["paper"] and "345" in d["paper"]
    md = (out / "drone2d_agents.md").read_text()
    assert "| sac_big | 20,480 |" in md and "not reached" in md and "had not finished" in md
    assert (out / "drone2d_agents.png").stat().st_size > 0


def test_d_comparison_is_at_the_largest_frame_count_both_reached(runs):
    tmp, big, small, _ = runs
    saved = collect(tmp / "out", sac_big=big, sac_small=small)
    (c,) = saved["d_comparison"]
    # small stops at 12,288 frames; big's evaluation there is 67 +- 1 against small's 12 +- 1
    assert c["frames"] == 12288 and c["d003_point"]["balloons"] == 67.0 and c["d0006_point"]["balloons"] == 12.0
    assert c["verdict"] == "beats" and c["d003_best"] == 67.0 and "beats d = 0.0006, as in the paper" in c["sentence"]
    assert c["sentence"] in (tmp / "out" / "drone2d_agents.md").read_text()


def test_d_comparison_says_when_measured_otherwise_or_undecided(tmp_path):
    worse = fake_run(tmp_path / "worse", [(3.0, 1.0), (4.0, 1.0)])
    better = fake_run(tmp_path / "better", [(8.0, 1.0), (20.0, 1.0), (30.0, 1.0)], differential=0.0006)
    close = fake_run(tmp_path / "close", [(4.0, 1.0), (5.5, 1.0)], differential=0.0006)
    saved = collect(tmp_path / "out", d003=worse, d0006=better, d0006_close=close)
    verdicts = {c["d0006"]: c for c in saved["d_comparison"]}
    assert verdicts["d0006"]["verdict"] == "loses" and "measured otherwise" in verdicts["d0006"]["sentence"]
    assert verdicts["d0006"]["frames"] == 8192  # the shorter run's last frames
    assert verdicts["d0006_close"]["verdict"] == "overlaps" and "CIs overlap" in verdicts["d0006_close"]["sentence"]
    none = collect(tmp_path / "out2", d003=worse)
    assert none["d_comparison"] == [] and "No comparison" in (tmp_path / "out2" / "drone2d_agents.md").read_text()
