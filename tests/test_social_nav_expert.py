"""social_nav's privileged teacher (tasks/social_nav/expert.py): it labels states only when enabled, its
keys are checked, its map goes around walls, and it gives way to a person walking head-on where a robot
that drives straight for the goal is walked into."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from torchrl_nav.envs.builder import make_env, make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks.social_nav.expert import PredictiveExpert

from conftest import write_layout

ROOT = Path(__file__).resolve().parents[1]
ENV = OmegaConf.load(ROOT / "conf/env/social_nav.yaml")
ON = {"expert": {"enabled": True}}


def head_on(tmp_path):
    """A 7 x 2.4 m corridor: one person walks (almost) the robot's own line towards it at 1.1 m/s."""
    text = (
        "room: [7.0, 2.4]\nobstacles: []\nstart: [-3.0, 0.0, 0.0]\ngoal: [3.0, 0.0]\n"
        "people:\n  - {route: [[3.2, 0.1], [-3.2, 0.1]], speed: 1.1}\n"
    )
    return OmegaConf.merge(ENV, {"layout_file": write_layout(tmp_path, text), "episode_seconds": 40.0}, ON)


def first_outcome(task, act) -> str:
    for _ in range(task.max_steps):
        info = task.step(act()).info
        for kind in ("success", "collision_person", "collision_obstacle", "collision_wall"):
            if info[kind][0]:
                return kind
    return "timeout"


def test_the_teacher_gives_way_where_driving_straight_is_walked_into(tmp_path):
    env_cfg = head_on(tmp_path)
    straight = make_task(env_cfg, 1, 0, nthread=1)
    straight.reset()
    assert first_outcome(straight, lambda: np.array([[1.0, 0.0]], np.float32)) == "collision_person"
    task = make_task(env_cfg, 1, 0, nthread=1)
    task.reset()
    assert first_outcome(task, task.expert_action) == "success"


def test_labels_only_when_enabled_and_within_the_action_bounds(tmp_path):
    off = make_env(ENV, 2, 0)
    assert "expert_action" not in off.observation_spec.keys()
    env = make_env(head_on(tmp_path), 2, 0)
    td = env.rollout(3, break_when_any_done=False)
    labels = td["expert_action"]
    assert labels.shape == (2, 3, 2) and bool((labels.abs() <= 1.0).all())


def test_the_map_goes_around_a_wall_between_robot_and_goal(tmp_path):
    """A wall across a 6 x 4 m room, open only in its lower 1.3 m: the way to the goal goes under it."""
    text = (
        "room: [6.0, 4.0]\nobstacles:\n  - {shape: box, size: [0.1, 1.3], pos: [0.0, 0.6]}\n"
        "start: [-2.0, 1.0, 0.0]\ngoal: [2.0, 1.0]\n"
    )
    env_cfg = OmegaConf.merge(ENV, {"layout_file": write_layout(tmp_path, text), "num_people": 0})
    task = make_task(env_cfg, 1, 0, nthread=1)
    task.reset()
    expert = PredictiveExpert(task)
    action = expert.actions()
    start, _ = task.robot_pose()
    path = expert._lookup(expert.field, np.arange(1), start[:, None])[0, 0]
    assert np.isfinite(path) and path > 6.0 - task.p.goal_radius - 0.3, path  # about 2 x hypot(2, 2.5) around
    assert action[0, 1] < 0  # facing the wall, it turns right, towards the way under it


@pytest.mark.parametrize(
    "key, value, allowed",
    [("horizon_s", 0.0, "> 0"), ("discount", 1.5, "<= 1"), ("predict", "oracle", "crowd"), ("horizon", 5.0, "no key")],
)
def test_the_teachers_keys_are_checked_and_named(key, value, allowed):
    env_cfg = OmegaConf.merge(ENV, {"expert": {key: value}})
    with pytest.raises(ConfigError) as err:
        make_task(env_cfg, 1, 0, nthread=1)
    assert f"env.expert.{key}" in str(err.value) and allowed in str(err.value)


def test_the_teacher_benchmark_drives_the_suites_cases_to_their_endings(tmp_path):
    from benchmarks.social_nav_teacher import ENDINGS, main

    d = main(["--cases", "2", "--scenarios", "overtaking", "--out", str(tmp_path), "--expert", "predict=observed"])
    assert d["expert"] == {"predict": "observed"} and d["command"].endswith("--expert predict=observed")
    with pytest.raises(ConfigError, match="env.expert.predict"):
        main(["--cases", "1", "--scenarios", "overtaking", "--out", str(tmp_path), "--expert", "predict=oracle"])
    shares = d["scenarios"]["overtaking"]
    assert abs(sum(shares[k] for k in ENDINGS) - 1.0) < 1e-9 and 0.0 <= shares["robot_intrusion"] <= 1.0
    assert (tmp_path / "social_nav_teacher.json").is_file() and "| overtaking |" in (
        tmp_path / "social_nav_teacher.md"
    ).read_text()


@pytest.mark.parametrize("reverse", [False, True])
def test_the_teachers_speeds_become_the_actions_the_env_turns_back_into_them(reverse):
    task = make_task(OmegaConf.merge(ENV, {"reverse": reverse, "num_people": 0}), 1, 0, nthread=1)
    v, w = np.array([0.0, 0.13, 0.26]), np.array([-1.82, 0.5, 1.82])
    assert np.allclose(task.commands(task.actions(v, w)), np.stack([v, w], 1))


def test_near_people_labels_only_the_encounters_and_labels_them_as_always(tmp_path):
    """Two sims of the head-on corridor, one robot started beside the walker: with label=near_people only
    states with someone within near_people m get a label, the same label as always gives; never: none."""
    base = head_on(tmp_path)
    labels = {}
    for label in ("always", "near_people", "never"):
        task = make_task(OmegaConf.merge(base, {"expert": {"label": label, "near_people": 1.5}}), 2, 0, nthread=1)
        task.reset()
        task.crowd.pos[0, 0] = [-2.0, 0.1]  # 1 m ahead of robot 0 (gap 0.54 m); robot 1's walker stays 6 m off
        labels[label] = task.expert_action()
    assert np.isfinite(labels["always"]).all() and np.isnan(labels["never"]).all()
    assert np.isfinite(labels["near_people"][0]).all() and np.isnan(labels["near_people"][1]).all()
    assert np.array_equal(labels["near_people"][0], labels["always"][0])


@pytest.mark.slow
def test_the_label_fit_study_scores_a_fit_on_cases_it_did_not_see(tmp_path, monkeypatch):
    import benchmarks.social_nav_label_fit as study

    monkeypatch.setattr(study, "FIT_STEPS", 50)
    d = study.main(["--cases", "5", "--scenarios", "overtaking", "--out", str(tmp_path)])
    again = study.main(["--cases", "5", "--scenarios", "overtaking", "--out", str(tmp_path)])
    assert again["scenarios"] == d["scenarios"]  # the policy's sampled actions are seeded: the same labels, fit
    s = d["scenarios"]["overtaking"]
    assert s["labels"] > 0 and 0.0 <= s["stop_share"] <= 1.0
    assert all(np.isfinite(s[k]) and s[k] <= 1.0 for k in ("r2_speed", "r2_turn", "r2", "train_r2"))
    assert "| overtaking |" in (tmp_path / "social_nav_label_fit.md").read_text()


def test_the_observed_teacher_gives_way_head_on(tmp_path):
    task = make_task(OmegaConf.merge(head_on(tmp_path), {"expert": {"predict": "observed"}}), 1, 0, nthread=1)
    task.reset()
    assert first_outcome(task, task.expert_action) == "success"


@pytest.mark.parametrize("predict", ["observed", "crowd"])
def test_only_the_crowd_teacher_knows_where_people_walk_next(tmp_path, predict):
    """A person 2 m ahead walks head-on: sent back where it came from, it changes the crowd teacher's label
    (it reads the waypoints) and not the observed one's (it sees a person walking towards it, nothing more);
    untracked people do not count for the observed teacher either."""
    env_cfg = OmegaConf.merge(head_on(tmp_path), {"observed_people": 1, "expert": {"predict": predict}})
    task = make_task(env_cfg, 1, 0, nthread=1)
    task.reset()
    for _ in range(200):  # standing still until the walker is 2 m off
        task.step(np.zeros((1, 2), np.float32))
        if task.crowd.pos[0, 0, 0] - task.robot_pose()[0][0, 0] < 2.5:
            break
    before = task.expert_action()
    task.crowd.goal[:] = [3.2, 0.1]  # it turns round now
    task._waypoints[:] = task._waypoints[:, :, ::-1]
    after = task.expert_action()
    assert np.array_equal(after, before) == (predict == "observed"), (before, after)
    if predict == "observed":  # a second person behind the first, untracked (observed_people=1), running at it
        task.crowd.active[0, 1] = True
        task.crowd.pos[0, 1] = task.crowd.pos[0, 0] + [0.8, -0.2]
        task.crowd.vel[0, 1] = [-1.5, 0.0]
        assert np.array_equal(task.expert_action(), before)


def test_an_intrusion_cost_makes_the_teacher_overtake_without_driving_into_the_persons_zone(tmp_path):
    """A person walks the robot's line at 0.3 m/s: the teacher at its defaults drives into the intimate zone
    from behind; with env.expert.intrusion_cost it passes wide and still arrives."""
    text = (
        "room: [7.0, 2.4]\nobstacles: []\nstart: [-3.0, 0.0, 0.0]\ngoal: [3.0, 0.0]\n"
        "people:\n  - {route: [[-1.0, 0.0], [1.0, 0.0]], speed: 0.3}\n"
    )
    intrusions = {}
    for cost in (0.0, 5.0):
        teacher = {"expert": {"enabled": True, "intrusion_cost": cost}}
        task = make_task(OmegaConf.merge(ENV, {"layout_file": write_layout(tmp_path, text)}, teacher), 1, 0, nthread=1)
        task.reset()
        for _ in range(task.max_steps):
            info = task.step(task.expert_action()).info
            if info["success"][0] or info["collision_person"][0]:
                break
        assert info["success"][0]
        intrusions[cost] = int(info["robot_intrusion_steps"][0])
    assert intrusions[0.0] >= 10 and intrusions[5.0] == 0, intrusions
