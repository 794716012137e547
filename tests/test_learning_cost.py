"""benchmarks/learning_cost.py: the learning-cost table assembled from the committed results JSON."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from benchmarks import learning_cost as lc
from benchmarks.readme_results import BLOCKS

REPO = Path(__file__).resolve().parents[1]

RESULTS = REPO / "benchmarks" / "results"
TASKS = {"drone2d", "social_nav", "target_follow", "maze", "kuka_grasp"}


def committed(stem: str) -> dict:
    return json.loads((RESULTS / f"{stem}.json").read_text())


def run_main(tmp_path: Path, *extra: str, results: Path = RESULTS) -> dict:
    out = tmp_path / "out"
    assert lc.main(["--results", str(results), "--out", str(out), *extra]) == 0
    assert (out / "learning_cost.md").read_text().count("\n| ") >= 5
    return json.loads((out / "learning_cost.json").read_text())


@pytest.fixture(scope="module")
def doc(tmp_path_factory) -> dict:
    return run_main(tmp_path_factory.mktemp("learning_cost"))


def rows_of(doc: dict, task: str) -> list[dict]:
    return [r for r in doc["rows"] if r["task"] == task]


def test_every_task_has_rows_with_a_source_and_a_threshold(doc):
    assert {r["task"] for r in doc["rows"]} == TASKS
    assert doc["command"] == "python -m benchmarks.learning_cost"
    for row in doc["rows"]:
        assert row["source"].endswith(".json") and row["paper"]["headline"]
        assert row["threshold_text"]
        assert row["reached"] in (True, False, None)
        assert (row["seconds_to"] is not None) <= (row["reached"] is not False)


def test_kuka_rows_are_kuka_agents_json(doc):
    runs = committed("kuka_agents")["runs"]
    rows = {r["agent"].split("`")[1].split("=")[1]: r for r in rows_of(doc, "kuka_grasp")}
    for run in runs:
        row = rows[run["variant"]]
        assert row["seconds_to"] == run["time_to_50_s"]
        assert row["frames_to"] == run["frames_to_50"]
        assert row["reached"] is (run["time_to_50_s"] is not None)
        assert row["best"]["value"] == run["success"]
        assert row["spent"]["seconds"] == run["train_wall_s"]
        assert row["threshold"] == 0.5
        if run["variant"] in lc.KUKA_PAPER:
            assert row["paper"]["time"] == lc.KUKA_PAPER[run["variant"]][1]
    for variant in set(lc.KUKA_PAPER) - {r["variant"] for r in runs}:  # in the paper, not in the JSON
        assert rows[variant]["reached"] is None and rows[variant]["not_measured"]


def test_drone2d_rows_are_the_vs_sb3_summaries(doc):
    stems = [
        stem
        for stem in ("drone2d_vs_sb3", "drone2d_vs_sb3_to66", "drone2d_vs_sb3_dqn")
        if (RESULTS / f"{stem}.json").is_file()
    ]
    studies = [committed(stem) for stem in stems]
    rows = rows_of(doc, "drone2d")
    assert len(rows) == sum(len(d["agents"]) for d in studies)  # no --drone2d-run: no run row
    pairs = [(d, agent) for d in studies for agent in d["agents"].values()]
    for row, (d, agent) in zip(rows, pairs, strict=True):
        tag = f"{d['target']:g}"
        s = agent["summary"]
        assert row["source"].endswith(".json") and row["source"].split("/")[-1][:-5] in stems
        assert row["threshold"] == d["target"] == lc.DRONE2D_PAPER["value"]
        assert row["reached"] is (s[f"wall_s_to_{tag}"] is not None)
        assert row["seconds_to"] == s[f"wall_s_to_{tag}"]
        assert row["frames_to"] == s[f"frames_to_{tag}"]
        assert row["best"]["value"] == s["best"]["balloons"] and row["best"]["frames"] == s["best"]["frames"]
        assert row["last"]["value"] == s["final"]["balloons"]
        assert row["spent"] == {"frames": s["frames_total"], "seconds": s["wall_s_total"]}
        assert row["command"] == d["command"] and row["measured"]["machine"] == d["machine"]


def test_target_follow_uses_the_stricter_threshold_per_seed(doc):
    d = committed("target_follow_transfer_pretrain40k")
    rows = [r for r in rows_of(doc, "target_follow") if r["source"].endswith("pretrain40k.json")]
    transfer, scratch = rows
    seeds = d["seeds"].values()
    assert transfer["seconds_to_per_seed"] == [e["transfer_time_to_target_s"] for e in seeds]
    assert scratch["seconds_to_per_seed"] == [e["scratch_time_to_target_s"] for e in seeds]
    assert transfer["threshold"] == 0.95 and "stricter than the paper's 0.758" in transfer["threshold_text"]
    assert transfer["paper"]["value"] == 0.758


def test_maze_row_is_the_dagger_runs(doc):
    runs = [r for r in committed("maze_student")["runs"] if r["method"] == "dagger"]
    (row,) = rows_of(doc, "maze")
    assert row["seconds_to_per_seed"] == [r["train_wall_s"] for r in runs]
    assert row["frames_per_seed"] == [r["frames"] for r in runs]
    assert row["threshold"] is None and row["paper"]["value"] is None


def test_social_nav_without_its_json_says_how_to_measure_it(tmp_path):
    results = tmp_path / "results"
    shutil.copytree(RESULTS, results, ignore=shutil.ignore_patterns("*.png", "quick", "social_nav_vs_sb3.json"))
    (row,) = rows_of(run_main(tmp_path, results=results), "social_nav")
    assert row["reached"] is None
    assert row["not_measured"] == "not measured yet (python -m benchmarks.social_nav_vs_sb3 --minutes 5)"
    assert "not measured yet" in "\n".join(lc.table({"rows": [row]}))


def test_social_nav_with_its_json_reads_the_target_summary(tmp_path):
    results = tmp_path / "results"
    shutil.copytree(RESULTS, results, ignore=shutil.ignore_patterns("*.png", "quick"))
    point = {"wall_s": 120.0, "frames": 81920, "success": 0.72, "ci95": 0.09}
    summary = {
        "wall_s_to_target": 120.0,
        "frames_to_target": 81920,
        "reached_target": "yes",
        "best": point,
        "final": point,
        "wall_s_total": 300.0,
        "frames_total": 200000,
    }
    fake = {
        "minutes": 5.0,
        "target": 0.7,
        "eval": "100 test episodes",
        "machine": "2 CPU cores",
        "command": "python -m benchmarks.social_nav_vs_sb3 --minutes 5",
        "agents": {"ours": {"curve": [point], "summary": summary}},
    }
    (results / "social_nav_vs_sb3.json").write_text(json.dumps(fake))
    (row,) = rows_of(run_main(tmp_path, results=results), "social_nav")
    assert (row["reached"], row["frames_to"], row["seconds_to"]) == (True, 81920, 120.0)
    assert row["best"]["value"] == 0.72 and row["threshold"] == 0.7


def write_run(run: Path, evals: list[tuple[int, float, float]], last_frames: int) -> None:
    """A run folder as launch/train.py writes it: training rows, and eval rows (frames, elapsed s, balloons)."""
    run.mkdir(parents=True)
    columns = ["iteration", "frames", "time/elapsed_s", "train/return", lc.DRONE2D_EVAL, lc.DRONE2D_EVAL + "_ci95"]
    with open(run / "metrics.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for i, (frames, seconds, balloons) in enumerate(evals):
            w.writerow([2 * i, frames - 1000, seconds - 1.0, 5.0, "", ""])
            w.writerow([2 * i + 1, frames, seconds, 5.0, balloons, 1.5])
        w.writerow([len(evals) * 2, last_frames, 99.0, 5.0, "", ""])
    (run / "config.yaml").write_text(
        "env:\n  name: drone2d\n  num_envs: 4\n  differential: 0.003\nalgo:\n"
        "  name: sac\ntotal_frames: 500000\neval:\n  episodes: 20\n  seed: 1000\n"
    )
    (run / "run.json").write_text(
        json.dumps(
            [
                {
                    "command": "python launch/train.py experiment=drone2d_sac_d003",
                    "commit": "abc",
                    "seed": 0,
                    "resumed": False,
                    "started": "2026-12-14T01:41:14+0000",
                }
            ]
        )
    )


def test_a_drone2d_run_gives_its_first_eval_at_the_target_best_and_last(tmp_path):
    run = tmp_path / "02-00-00_drone2d_sac_s0"
    write_run(
        run,
        [(20480, 10.0, 30.0), (40960, 20.0, 65.9), (61440, 30.0, 66.0), (81920, 40.0, 70.5), (102400, 50.0, 12.0)],
        last_frames=110000,
    )
    doc = run_main(tmp_path, "--drone2d-run", str(run))
    row = rows_of(doc, "drone2d")[-1]
    assert (row["reached"], row["frames_to"], row["seconds_to"]) == (True, 61440, 30.0)
    assert (row["best"]["value"], row["best"]["frames"], row["best"]["seconds"]) == (70.5, 81920, 40.0)
    assert (row["last"]["value"], row["last"]["frames"]) == (12.0, 102400)
    assert row["spent"] == {"frames": 110000, "seconds": 99.0}
    assert row["run"]["first_at_target"] == {"frames": 61440, "seconds": 30.0, "value": 66.0, "ci95": 1.5}
    assert row["run"]["total_frames"] == 500000 and row["run"]["evals"] == 5
    assert row["algorithm"] == "SAC, d = 0.003"
    assert row["command"] == "python launch/train.py experiment=drone2d_sac_d003"
    assert "--drone2d-run" in doc["command"]
    # the README block renders from the stored JSON alone, the run folder gone
    shutil.rmtree(run)
    part = BLOCKS["learning_cost"].build(doc)
    assert part.lines == lc.table(doc) and part.command == doc["command"]
    line = next(x for x in part.lines if run.name in x)
    assert "| yes |" in line and "| 61,440 |" in line and "70.5 +- 1.5" in line


def test_stored_run_rows_survive_a_rebuild_without_their_folders(tmp_path):
    run = tmp_path / "02-00-00_drone2d_sac_s0"
    write_run(run, [(20480, 10.0, 30.0), (40960, 20.0, 66.5)], last_frames=50000)
    first = run_main(tmp_path, "--drone2d-run", str(run))
    shutil.rmtree(run)
    again = run_main(tmp_path, "--keep-stored-runs")  # the same --out: its learning_cost.json holds the read
    assert again["rows"] == first["rows"]
    assert again["command"] == "python -m benchmarks.learning_cost --keep-stored-runs"
    assert rows_of(run_main(tmp_path), "drone2d")[-1].get("run") is None  # without the flag the row is gone


def test_a_drone2d_run_below_the_target_is_not_reached(tmp_path):
    run = tmp_path / "run"
    write_run(run, [(20480, 10.0, 30.0), (40960, 20.0, 65.9)], last_frames=50000)
    row = rows_of(run_main(tmp_path, "--drone2d-run", str(run)), "drone2d")[-1]
    assert (row["reached"], row["frames_to"], row["seconds_to"]) == (False, None, None)
    assert row["best"]["value"] == 65.9


def test_a_run_folder_without_metrics_is_a_one_line_error(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert lc.main(["--drone2d-run", str(tmp_path / "empty"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "metrics.csv" in err
    assert not (tmp_path / "out").exists()
