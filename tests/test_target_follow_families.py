"""target_follow's harder target families (spline, varying_speed, evasive, a noisy CSV with a time offset),
the chase-on mode and its tracking metrics, and the classical pursuers that are their baselines."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from torchrl_nav.envs.builder import make_task
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.evaluation.scripted import EXPERT_POLICIES
from torchrl_nav.paths import PRETRAINED_DIR
from torchrl_nav.tasks.target_follow.paths import PATTERN_IDS, along_polyline, spline_polyline, varying_distance

DT = 0.1
ENV = OmegaConf.load("conf/env/target_follow.yaml")
STILL = np.array([[-1.0, 0.0]])


def track(task, steps):
    task.reset()
    out = [task.target.copy()]
    for _ in range(steps):
        task.step(np.repeat(STILL, task.num_envs, 0))
        out.append(task.target.copy())
    return np.stack(out)


def task_of(n=8, seed=0, **params):
    return make_task({"name": "target_follow", **params}, num_envs=n, seed=seed, nthread=1)


def test_a_spline_passes_through_its_waypoints_and_is_walked_at_its_speed():
    waypoints = np.array([[[2.0, 2.0], [6.0, 3.0], [8.0, 8.0], [3.0, 9.0]]])
    points, arc = spline_polyline(waypoints)
    for w in waypoints[0]:
        assert np.linalg.norm(points[0] - w, axis=1).min() < 1e-9
    assert np.all(np.diff(arc[0]) >= 0)
    # walking it: back and forth, never off it
    p = along_polyline(points, arc, np.array([arc[0, -1] + 1.0]))
    np.testing.assert_allclose(p[0], along_polyline(points, arc, np.array([arc[0, -1] - 1.0]))[0])
    task = task_of(pattern="spline", spline_speed=0.3)
    steps = np.linalg.norm(np.diff(track(task, 100), axis=0), axis=-1)
    assert steps.max() <= 0.3 * DT + 1e-9 and np.median(steps) > 0.3 * DT * 0.95


def test_varying_speed_swings_between_its_fractions_of_the_robots_top_speed():
    t = np.linspace(0, 40, 4001)
    walked = varying_distance(t, np.full_like(t, 0.45), np.full_like(t, 0.2), 20.0, np.zeros_like(t))
    speed = np.diff(walked) / np.diff(t)
    assert speed.min() == pytest.approx(0.25, abs=1e-3) and speed.max() == pytest.approx(0.65, abs=1e-3)
    task = task_of(pattern="varying_speed", speed_range=[0.5, 1.3])  # 0.25-0.65 m/s with max_linear 0.5
    steps = np.linalg.norm(np.diff(track(task, 300), axis=0), axis=-1) / DT
    assert steps.max() <= 0.65 + 1e-6 and steps.max() > 0.6 and np.percentile(steps, 5) < 0.35


def test_the_evasive_target_flees_a_robot_that_comes_near():
    task = task_of(n=16, pattern="evasive", evade_radius=2.0)
    task.reset()
    # put each target 1 m ahead of the robot: it must walk away at evade_speed x max_linear
    task.target[:] = [1.0, 0.0]
    task.evade_heading[:] = np.pi  # walking at the robot
    fleeing_speeds = []
    for _ in range(40):
        near = np.linalg.norm(task.target, axis=1) < 1.9  # the robot is at the origin
        task.step(np.repeat(STILL, 16, 0))
        speed = np.linalg.norm(task.target - task.target_before, axis=1) / DT
        fleeing_speeds += list(speed[near])
    assert (np.linalg.norm(task.target, axis=1) > 1.5).all()  # it turned away (1 rad/s) and left
    assert len(fleeing_speeds) > 100 and np.allclose(fleeing_speeds, 0.9 * 0.5)
    assert ((task.target >= 0) & (task.target <= 12)).all()  # and stays in the arena


def test_hard_draws_each_family_and_the_paper_patterns_draw_as_before():
    task = task_of(n=60, pattern="hard")
    task.reset()
    counts = np.bincount(task.pattern, minlength=len(PATTERN_IDS))
    for name in ("spline", "varying_speed", "evasive"):
        assert counts[PATTERN_IDS[name]] >= 10
    assert counts[: PATTERN_IDS["spline"]].sum() == 0


def test_a_noisy_csv_with_a_time_offset_is_a_family_not_one_case(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("t,x,y\n0,2,2\n100,12,2\n")
    fixed = task_of(n=4, pattern="csv", path_file=str(path))
    assert fixed.fixed_case
    family = task_of(n=4, pattern="csv", path_file=str(path), path_noise=0.05, path_time_offset=50.0)
    assert not family.fixed_case
    family.reset()
    starts = family.target[:, 0]
    assert np.ptp(starts) > 0.5  # each episode starts elsewhere on the path
    clean = family.clean_target(family._all, np.zeros(4))
    assert np.abs(family.target - clean).max() <= 0.05 + 1e-12


def test_chase_on_measures_tracking_after_the_first_reach(tmp_path):
    """With end_on_reach=false the episode runs to the time limit; success is reaching once and the
    tracking share is the time within the region after that."""
    path = tmp_path / "pin.csv"
    path.write_text("t,x,y\n0,1.0,0\n1,1.0,0\n")
    cfg = OmegaConf.merge(
        ENV, {"pattern": "csv", "path_file": str(path), "end_on_reach": False, "episode_seconds": 6.0}
    )
    task = make_task(cfg, 1, 0, nthread=1)
    task.reset()
    full_ahead = np.array([[1.0, 0.0]])
    r = None
    for _ in range(60):
        r = task.step(full_ahead if task.distance[0] > 0.3 else STILL)
        assert not r.terminated[0]
    info = {k: np.asarray(v) for k, v in r.info.items()}
    info["episode_length"], info["episode_return"] = np.array([60]), np.zeros(1)
    m = task.episode_metrics(info)
    assert m["success"][0] == 1.0 and m["tracking_share"][0] == 1.0
    assert m["time_to_target_s"][0] == pytest.approx(1.1, abs=0.25)  # 0.5 m at 0.5 m/s, from rest
    assert m["path_length_m"][0] == pytest.approx(0.7, abs=0.1)


@pytest.mark.parametrize("pattern", ["mixed", "spline", "varying_speed", "evasive"])
def test_both_pursuers_catch_every_catchable_family(pattern):
    cfg = OmegaConf.merge(ENV, {"pattern": pattern})
    for name in ("pure_pursuit", "proportional_navigation"):
        policy = EXPERT_POLICIES["target_follow"][name](cfg)
        s = evaluate(policy, make_eval_env(cfg, 16, 1000, "continuous")).summary()
        assert s["success"][0] >= 0.9, (name, pattern, s["success"])


def test_the_families_benchmark_writes_every_family_and_policy_and_a_valid_lower_bound(tmp_path):
    from benchmarks.target_follow_families import main

    d = main(
        ["--episodes", "6", "--families", "spline", "evasive", "--policies", "pure_pursuit", "--out", str(tmp_path)]
    )
    assert set(d["families"]) == {"spline", "evasive"}
    spline = d["families"]["spline"]
    assert set(spline["policies"]) == {"pure_pursuit"}
    # no robot reaches the target before the bound that ignores turning and acceleration
    assert spline["interception_bound_s"][0] <= spline["policies"]["pure_pursuit"]["time_to_target_s"][0]
    assert d["families"]["evasive"]["interception_bound_s"] is None
    assert (tmp_path / "target_follow_families.md").read_text().count("| spline |") == 1


def test_all_draws_the_paper_patterns_and_the_hard_families():
    task = task_of(n=120, pattern="all")
    task.reset()
    counts = np.bincount(task.pattern, minlength=len(PATTERN_IDS))
    for name in ("noisy_circle", "circle", "segment", "spline", "varying_speed", "evasive"):
        assert counts[PATTERN_IDS[name]] >= 8, (name, counts)
    assert counts[PATTERN_IDS["csv"]] == 0


def test_the_obstacle_family_scores_blind_and_lidar_entrants_on_the_same_cases(tmp_path):
    from benchmarks.target_follow_families import main

    shipped = str(PRETRAINED_DIR / "target_follow_obstacles")
    d = main(
        ["--episodes", "4", "--families", "obstacles", "--policies", "pure_pursuit", shipped]
        + ["--out", str(tmp_path), "--stem", "obstacles"]
    )
    scores = d["families"]["obstacles"]["policies"]
    assert set(scores) == {"pure_pursuit", "target_follow_obstacles"}  # two tournaments, one table
    assert all("collision" in s for s in scores.values())
    assert (tmp_path / "obstacles.md").is_file() and "--stem obstacles" in d["command"]


def test_a_csv_path_with_obstacles_is_not_one_case(tmp_path):
    """The obstacles are placed per episode where the target passes: the evaluation's "1 distinct case" note
    must not appear for them."""
    path = tmp_path / "p.csv"
    path.write_text("t,x,y\n0,2,2\n100,12,2\n")
    assert not task_of(n=4, pattern="csv", path_file=str(path), obstacles=2).fixed_case
