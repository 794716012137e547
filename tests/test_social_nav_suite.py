"""social_nav's scenario suite: every scenario is a seeded family (each episode another case, the same case
for the same seed and episode), its ranges are honoured, and ``launch/evaluate.py suite=social_nav`` scores
a policy, or several side by side, on every scenario and writes the table, the JSON and one recording."""

from __future__ import annotations

import json
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from omegaconf import OmegaConf

from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.suite import scenario_env, suite_scenarios
from torchrl_nav.tasks.social_nav.rooms import load_layout

from conftest import write_layout

ROOT = Path(__file__).resolve().parents[1]
ENV = OmegaConf.load(ROOT / "conf/env/social_nav.yaml")
SCENARIOS = suite_scenarios("social_nav")
NAMES = {
    "doorway",
    "dense_room",
    "fast_people",
    "frontal_corridor",
    "groups",
    "junction_crossing",
    "overtaking",
}


def case(task, env_id: int) -> np.ndarray:
    """What an episode draws: the robot's start and the goal, every person's position and speed."""
    pos, yaw = task.robot_pose()
    c = task.crowd
    return np.concatenate([pos[env_id], [yaw[env_id]], task.goal[env_id], c.pos[env_id].ravel(), c.speed[env_id]])


def test_the_suite_has_the_issues_seven_scenarios():
    assert {p.stem for p in SCENARIOS} == NAMES


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_each_scenario_is_a_seeded_family_not_one_case(path):
    layout = load_layout(path)
    assert not layout.fixed_case
    cfg = scenario_env(ENV, path)
    task = make_task(cfg, 4, 1000, nthread=1)
    task.reset()
    first = [case(task, i) for i in range(4)]
    assert not np.allclose(first[0], first[1])  # env 0 and env 1: two cases
    again = make_task(cfg, 4, 1000, nthread=1)
    again.reset()
    assert all(np.array_equal(a, case(again, i)) for i, a in enumerate(first))  # same seed, same cases
    active = task.crowd.active.sum(1)
    assert (active >= 1).all() and (active <= cfg.max_people).all()


def test_frontal_corridor_draws_its_ranges():
    path = ROOT / "scenarios/social_nav/frontal_corridor.yaml"
    task = make_task(scenario_env(ENV, path), 64, 7, nthread=1)
    task.reset()
    pos, yaw = task.robot_pose()
    assert ((pos[:, 0] >= -4.6) & (pos[:, 0] <= -4.0) & (np.abs(pos[:, 1]) <= 0.8)).all()
    assert (np.abs(yaw) <= 0.4 + 1e-9).all()
    assert ((task.goal[:, 0] >= 4.0) & (task.goal[:, 0] <= 4.6)).all()
    c = task.crowd
    speeds = c.speed[c.active]
    assert speeds.min() >= 1.0 and speeds.max() <= 1.4 and speeds.std() > 0.05
    # the first route's group: one or two people, and both sizes occur
    group = c.active[:, :2].sum(1)
    assert set(group.tolist()) == {1, 2}
    # everyone walks towards the robot's side (-x) at the start
    task.step(np.tile([[-1.0, 0.0]], (64, 1)))
    assert (c.vel[c.active][:, 0] < 0).mean() > 0.9


def test_a_group_walks_side_by_side():
    path = ROOT / "scenarios/social_nav/groups.yaml"
    task = make_task(scenario_env(ENV, path), 32, 3, nthread=1)
    task.reset()
    c = task.crowd
    three = np.nonzero(c.active[:, :3].all(1))[0]
    assert len(three)
    gaps = np.linalg.norm(np.diff(c.pos[three, :3], axis=1), axis=-1)
    assert np.allclose(gaps, 0.6, atol=0.05)


def test_layout_ranges_are_checked_with_the_file_and_entry_named(tmp_path):
    bad = [
        ({"room": [6, 6], "people": [{"route": [[0, 0], [1, 1]], "speed": [1.2, 0.8]}]}, "people[0].speed"),
        ({"room": [6, 6], "people": [{"route": [[0, 0], [1, 1]], "group": [0, 2]}]}, "people[0].group"),
        ({"room": [6, 6], "people": [{"route": [[0, 0], [1, 1]], "start_along": [0, 2]}]}, "start_along"),
        ({"room": [6, 6], "start": {"x": [-1, 1]}}, "start"),
        ({"room": [6, 6], "goal": {"x": [-1, 9], "y": [0, 1]}}, "goal"),
        ({"room": [6, 6], "random_people": {"count": [3, 2], "speed": [0.3, 0.8]}}, "random_people.count"),
    ]
    for data, where in bad:
        with pytest.raises(ConfigError) as err:
            load_layout(write_layout(tmp_path, yaml.safe_dump(data)))
        assert where in str(err.value), (data, str(err.value))
    region = {"room": [6, 6], "obstacles": [{"shape": "cylinder", "radius": 0.3, "pos": [0, 0]}]}
    region["start"] = {"x": [-0.5, 0.5], "y": [-0.5, 0.5], "heading": [0, 0]}
    with pytest.raises(ConfigError, match="obstacles\\[0\\]"):
        make_task({"name": "social_nav", "layout_file": write_layout(tmp_path, yaml.safe_dump(region))}, 1, 0)


def test_evaluate_suite_writes_a_table_json_and_one_recording(tmp_path, monkeypatch, capsys):
    out = tmp_path / "suite.rrd"
    argv = ["launch/evaluate.py", "env=social_nav", "suite=social_nav", "tournament=social_nav"]
    argv += ["tournament.policies=[stand_still,orca]", "tournament.episodes=2", f"out={out}", "env.episode_seconds=4"]
    monkeypatch.setattr(sys, "argv", argv)
    monkeypatch.chdir(ROOT)
    runpy.run_path(str(ROOT / "launch/evaluate.py"), run_name="__main__")
    printed = capsys.readouterr().out
    record = json.loads(out.with_suffix(".json").read_text())
    assert set(record["scenarios"]) == NAMES and record["episodes"] == 2
    for by_policy in record["scenarios"].values():
        assert set(by_policy) == {"stand_still", "orca"}
        assert by_policy["stand_still"]["success"][0] == 0.0
    assert out.is_file() and out.with_suffix(".md").is_file()
    assert "| frontal_corridor | orca |" in printed


# ---- the privileged bound (benchmarks/social_nav_bound.py) ------------------------------------------------
def test_the_bounds_plan_copies_are_the_suites_case_and_an_open_room_is_passable(tmp_path):
    from benchmarks.social_nav_bound import plans, search_case

    room = write_layout(tmp_path, "room: [4.0, 4.0]\nobstacles: []\nstart: [-1.2, 0.0, 0.0]\ngoal: [1.2, 0.0]\n")
    env_cfg = OmegaConf.merge(ENV, {"layout_file": room, "num_people": 0, "episode_seconds": 12.0})
    probe = make_task(env_cfg, 1, 0, nthread=1)
    probe.reset()
    via, wait = plans(probe)
    assert len(via) == len(wait) == 3 * (1 + 9 * 5) and np.allclose(via[0], probe.robot_pose()[0][0])
    found = search_case(env_cfg, 0, 0)
    # the direct plans reach the goal 2.4 m ahead in ~10 s; plans via the far corners run out of time
    assert found["passable"] and found["safe"] and 0 < found["plans_succeeding"] < found["plans"]
    assert found["least_intrusion"] == 0.0  # nobody to intrude on


def test_the_bounds_least_intrusion_is_the_quietest_passing_plan(tmp_path):
    """A person standing on the line between start and goal: every plan driving straight at it intrudes
    and touches; plans round it pass, the quietest with no step spent driving into its intimate zone."""
    from benchmarks.social_nav_bound import search_case

    text = (
        "room: [5.0, 3.0]\nobstacles: []\nstart: [-1.8, 0.0, 0.0]\ngoal: [1.8, 0.0]\n"
        "people:\n  - {route: [[0.0, 0.0], [0.0, 0.01]], speed: 0.01}\n"
    )
    env_cfg = OmegaConf.merge(ENV, {"layout_file": write_layout(tmp_path, text), "episode_seconds": 40.0})
    found = search_case(env_cfg, 0, 0)
    assert found["passable"] and found["plans_hitting_a_person"] > 0 and found["least_intrusion"] == 0.0, found


def test_the_bound_finds_no_way_past_a_wall_of_people(tmp_path):
    """A corridor as wide as three people walking abreast towards the robot: no plan reaches the goal
    untouched, and none escapes a person."""
    from benchmarks.social_nav_bound import search_case

    text = (
        "room: [6.0, 1.6]\nobstacles: []\nstart: [-2.6, 0.0, 0.0]\ngoal: [2.6, 0.0]\n"
        "people:\n  - {route: [[2.7, 0.0], [-2.7, 0.0]], speed: 1.2, group: [3, 3]}\n"
    )
    env_cfg = OmegaConf.merge(ENV, {"layout_file": write_layout(tmp_path, text), "episode_seconds": 20.0})
    found = search_case(env_cfg, 0, 0)
    assert not found["passable"] and not found["safe"], found
