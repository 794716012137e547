"""The benchmark's plain Gymnasium peer is a valid env and models drone2d as ours does (fast; no timing)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from benchmarks.peers.drone2d_plain_gym import PlainDrone2DEnv, thrusts
from torchrl_nav.envs.builder import make_task


def test_plain_gym_peer_passes_check_env():
    env = PlainDrone2DEnv()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # unbounded Box and no render modes are fine here
        check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (9,) and obs.dtype == np.float32


def test_plain_gym_peer_matches_our_thrusts_and_rules():
    task = make_task({"name": "drone2d"}, num_envs=4, seed=0)
    a = np.array([[0.0, 0.0], [1.0, -1.0], [-0.5, 1.0], [0.3, 0.7]])
    left, right = thrusts(a[:, 0], a[:, 1])
    np.testing.assert_allclose(np.stack([left, right], axis=1), task.thrusts(a), rtol=1e-12)

    env = PlainDrone2DEnv()
    env.reset(seed=1)
    assert env.model.nq == task.model.nq == 3 and env.model.nu == 2
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = env.step(np.array([1.0, 1.0], np.float32))  # full thrust, spinning
        steps += 1
    assert terminated != truncated and steps <= 240
    assert terminated == (np.hypot(*env.data.qpos[:2]) > 34.0)


def test_the_suite_runner_plans_quick_and_full_modes_into_separate_folders():
    from benchmarks.__main__ import SUITE, plan

    quick, full = dict(plan(False, None)), dict(plan(True, None))
    assert set(full) == set(SUITE) and set(quick) < set(full)
    assert "maze_student" not in quick and "env_throughput" in quick  # learning studies are full-mode only
    assert all(cmd[-1].endswith("results/quick") for cmd in quick.values())
    assert full["env_throughput"][-1].endswith("results") and "--out" not in full["drone2d_vs_sb3"]
    assert list(dict(plan(False, ["maze_tabular_q"]))) == ["maze_tabular_q"]


def test_scaling_curve_writes_raw_ours_and_ratio_for_every_point(tmp_path):
    import json

    from benchmarks.scaling import main

    main(
        [
            "--tasks",
            "drone2d",
            "--curves",
            "num_envs",
            "--num-envs",
            "1",
            "4",
            "--repeats",
            "1",
            "--target-s",
            "0.02",
            "--out",
            str(tmp_path),
        ]
    )
    result = json.loads((tmp_path / "scaling.json").read_text())
    points = result["tasks"]["drone2d"]["num_envs"]["points"]
    assert [p["x"] for p in points] == [1, 4]
    assert all(p["error"] is None and p["raw"] > 0 and p["ours"] > 0 and p["ratio"] > 0 for p in points)
    assert (tmp_path / "scaling_drone2d.png").stat().st_size > 0 and (tmp_path / "scaling.md").exists()


@pytest.mark.slow
def test_task_peers_writes_raw_ours_sb3_and_mujocoenv_rows_and_their_ratios(tmp_path):
    import json
    import math

    from benchmarks.task_peers import main

    main(
        ["--tasks", "target_follow", "--num-envs", "16", "--repeats", "1", "--target-s", "0.02", "--out", str(tmp_path)]
    )
    result = json.loads((tmp_path / "task_peers.json").read_text())
    task = result["tasks"]["target_follow"]
    rows, s = task["rows"], task["summary"]
    assert {
        "raw",
        "ours/torchrl",
        "sb3/ours-gym/DummyVecEnvx8",
        "sb3/ours-gym/SubprocVecEnvx2",
        "torchrl-mujocoenv/single",
        "torchrl-mujocoenv/parallel",
    } <= set(rows)
    assert all(r["steps_per_s"] > 0 and len(r["steps_per_s_repeats"]) == 1 for r in rows.values())
    assert task["mujocoenv"]["error"] is None and "physics only" in task["mujocoenv"]["note"]
    sb3 = rows[s["sb3_best"]]["steps_per_s"]
    assert sb3 == max(r["steps_per_s"] for k, r in rows.items() if k.startswith("sb3/"))
    raw, ours, mujocoenv = (rows[k]["steps_per_s"] for k in ("raw", "ours/torchrl", "torchrl-mujocoenv/parallel"))
    assert math.isclose(s["ours_over_raw"], ours / raw) and math.isclose(s["ours_over_sb3"], ours / sb3)
    assert math.isclose(s["raw_over_sb3"], raw / sb3) and math.isclose(s["ours_over_mujocoenv"], ours / mujocoenv)
    assert s["meets"]["raw"] == (ours / raw >= 0.5)
    # the n/a rule: a target the raw limit itself misses is not applied
    assert s["meets"]["mujocoenv"] == (None if raw / mujocoenv < 20 else ours / mujocoenv >= 20)
    assert s["meets"]["sb3"] == (None if raw / sb3 < 3 else ours / sb3 >= 3)
    assert result["commit"] and result["machine"]["cpus_usable"] >= 1
    assert "| target_follow | 16 |" in (tmp_path / "task_peers.md").read_text()


def test_a_later_suite_run_joins_the_table_only_on_the_same_cases(tmp_path):
    """benchmarks/social_nav_suite_add.py: a run whose stand_still differs in one metric of one scenario adds
    nothing (exit 2, the file untouched); one whose stand_still matches adds its entrant to every scenario."""
    import json

    from benchmarks.social_nav_suite_add import main

    def suite(policies: dict) -> dict:
        return {
            "episodes": 5,
            "seed": 1000,
            "policies": list(policies),
            "commit": "abc",
            "command": "python launch/evaluate.py ...",
            "sources": {p: None for p in policies},
            "scenarios": {s: {p: {"success": [v, 0.1]} for p, v in policies.items()} for s in ("corridor", "door")},
        }

    stored = tmp_path / "suite.json"
    stored.write_text(json.dumps(suite({"stand_still": 0.0, "orca": 0.5})))
    before = stored.read_text()
    other_cases = suite({"stand_still": 0.0, "outputs/new": 0.9})
    other_cases["scenarios"]["door"]["stand_still"]["success"][0] = 0.2
    (tmp_path / "other.json").write_text(json.dumps(other_cases))
    assert main([str(tmp_path / "other.json"), "--into", str(stored)]) == 2
    assert stored.read_text() == before
    (tmp_path / "same.json").write_text(json.dumps(suite({"stand_still": 0.0, "outputs/new": 0.9})))
    assert main([str(tmp_path / "same.json"), "--into", str(stored)]) == 0
    merged = json.loads(stored.read_text())
    assert merged["policies"] == ["stand_still", "orca", "outputs/new"]
    assert all(merged["scenarios"][s]["outputs/new"]["success"][0] == 0.9 for s in ("corridor", "door"))
    assert merged["scenarios"]["corridor"]["stand_still"]["success"][0] == 0.0
    # a planner already in the table joins again only under another name
    (tmp_path / "again.json").write_text(json.dumps(suite({"stand_still": 0.0, "orca": 0.7})))
    assert main([str(tmp_path / "again.json"), "--into", str(stored)]) == 2
    assert main([str(tmp_path / "again.json"), "--into", str(stored), "--suffix", " + path"]) == 0
    assert json.loads(stored.read_text())["scenarios"]["door"]["orca + path"]["success"][0] == 0.7
    # a rename relabels rows, never their numbers; a taken or a missing name, or no reason, is refused
    before = stored.read_text()
    assert main(["--rename", "outputs/new", "orca", "--note", "x", "--into", str(stored)]) == 2
    assert main(["--rename", "ghost", "ghost2", "--note", "x", "--into", str(stored)]) == 2
    with pytest.raises(SystemExit):
        main(["--rename", "orca", "orca_old", "--into", str(stored)])
    assert stored.read_text() == before
    assert main(["--rename", "outputs/new", "new_v1", "--note", "shipped again", "--into", str(stored)]) == 0
    renamed = json.loads(stored.read_text())
    assert all(
        "new_v1" in renamed["scenarios"][s] and "outputs/new" not in renamed["scenarios"][s]
        for s in ("corridor", "door")
    )
    assert renamed["scenarios"]["door"]["new_v1"]["success"][0] == 0.9 and "new_v1" in renamed["policies"]
    assert renamed["added"][-1] == {"renamed": ["outputs/new", "new_v1"], "note": "shipped again"}
