"""The target_follow Rerun scene: a short recorded rollout of each robot that `rerun rrd verify`
accepts, the paths restarting with the episode, the wheel speeds handed to the scene, the
agent-name check, and the geometry helpers with exact numbers."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
import rerun.blueprint as rrb

import torchrl_nav.tasks.target_follow.scene as scene
from torchrl_nav.envs.builder import make_task
from torchrl_nav.logging.rerun import SceneRecorder, rerun_cli
from torchrl_nav.tasks.target_follow.scene import (
    _view,
    box_outline,
    circle_outline,
    footprint,
    log_target_follow_scene,
    target_follow_blueprint,
)

ACTION = np.array([[0.5, 0.2]] * 2)  # V = 0.375 m/s, W = 0.4 rad/s


def _rerun(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([rerun_cli(), *args], capture_output=True, text=True, timeout=60)


def _task(robot: str):
    task = make_task({"name": "target_follow", "robot": robot}, num_envs=2, seed=0, nthread=1)
    task.reset()
    return task


@pytest.mark.parametrize("robot", ["kinematic", "wheeled"])
def test_recorded_rollout_verifies(robot, tmp_path):
    task = _task(robot)
    rows, agents = np.arange(2), ["a", "b"]
    path = tmp_path / "rollouts" / f"{robot}.rrd"
    with SceneRecorder(path, "torchrl_nav", blueprint=task.scene_blueprint()) as rec:
        rec.set_time(0, episode=int(task.episodes[0]))
        task.log_scene(rec, rows, agents)  # before the first step: at rest
        paths = rec.scratch["target_follow_scene"]
        lengths = []
        for step in range(1, 21):
            res = task.step(ACTION)
            done = res.terminated | res.truncated
            if step == 10:
                done[0] = True  # a new episode for row a: its paths restart
            if done.any():
                task.reset(np.flatnonzero(done))
            rec.set_time(step, episode=int(task.episodes[0]))
            task.log_scene(rec, rows, agents)
            lengths.append([len(p) for p in (*paths["robot_paths"], *paths["target_paths"])])
        lengths = np.array(lengths)
        assert list(lengths[:9, 0]) == list(range(2, 11))  # row a grows by one point a step ...
        assert list(lengths[9:, 0]) == list(range(1, 12))  # ... and restarts with its new episode
        np.testing.assert_array_equal(lengths[:, 2], lengths[:, 0])  # the target's path with the robot's
        assert (np.diff(lengths[:, 1]) == 1).all() and (np.diff(lengths[:, 3]) == 1).all()  # row b never reset
        assert list(paths["last_episode"]) == list(task.episodes)
        np.testing.assert_allclose(paths["target_paths"][1][-1], task.target[1])
        state = task.scene_state()
        state.update(episode=task.episodes.copy(), wheel_speeds=np.zeros((2, 2)))
        log_target_follow_scene(rec, state, static=True)  # a snapshot, default names env0, env1
    assert path.exists() and path.stat().st_size > 0
    done = _rerun("rrd", "verify", str(path))
    assert done.returncode == 0, done.stdout + done.stderr
    stats = _rerun("rrd", "stats", str(path))
    assert stats.returncode == 0, stats.stdout + stats.stderr
    text = stats.stdout + stats.stderr
    for entity in (
        "/envs/a/robot",
        "/envs/b/robot_path",
        "/envs/a/target",
        "/envs/b/target_path",
        "/envs/a/success_region",
        "/wheels/a/left",
        "/wheels/b/right",
        "/distance/a",
        "/envs/env1/robot",
    ):
        assert entity in text, entity


@pytest.mark.parametrize("robot", ["kinematic", "wheeled"])
def test_log_scene_hands_the_scene_wheel_speeds(robot, tmp_path, monkeypatch):
    task = _task(robot)
    seen = []
    monkeypatch.setattr(scene, "log_target_follow_scene", lambda rec, state, agents=None: seen.append(state))
    with SceneRecorder(tmp_path / "x.rrd") as rec:
        task.log_scene(rec, np.arange(2))
        task.step(ACTION)
        task.log_scene(rec, np.array([1]), ["b"])
    at_rest, state = seen
    np.testing.assert_allclose(at_rest["wheel_speeds"], 0.0, atol=1e-9)
    assert state["robot_pos"].shape == (1, 2) and state["target_pos"].shape == (1, 2)
    assert state["wheel_speeds"].shape == (1, 2) and state["success_radius"] == task.p.success_radius
    assert state["episode"].tolist() == [1] and state["distance"][0] == task.distance[1]
    v, w = 0.375, 0.4  # the kinematic robot's velocities follow its stiff servos to well under 1%
    left, right = (v - w * 0.08) / 0.033, (v + w * 0.08) / 0.033
    np.testing.assert_allclose(state["wheel_speeds"][0], [left, right], rtol=1e-2 if robot == "kinematic" else 1e-9)


def test_wrong_number_of_agent_names(tmp_path):
    task = _task("kinematic")
    with SceneRecorder(tmp_path / "x.rrd") as rec:
        rec.set_time(0)
        with pytest.raises(ValueError, match="got 1 agent names for 2 env rows"):
            task.log_scene(rec, np.arange(2), ["only_one"])
        with pytest.raises(ValueError, match="got 3 agent names for 1 env rows"):
            task.log_scene(rec, np.arange(1), ["a", "b", "c"])


def test_footprint_and_outlines_exact():
    outline, heading = footprint(np.array([1.0, 2.0]), np.pi / 2)  # facing +y: the box sits 32 mm below the axle
    expected = [[0.911, 2.037], [0.911, 1.899], [1.089, 1.899], [1.089, 2.037], [0.911, 2.037]]
    np.testing.assert_allclose(outline, expected, atol=1e-12)
    np.testing.assert_allclose(heading, [[1.0, 2.0], [1.0, 2.3]], atol=1e-12)
    np.testing.assert_allclose(
        box_outline([0.0, 0.0], 0.0, [0.5, 0.25])[:4], [[0.5, 0.25], [-0.5, 0.25], [-0.5, -0.25], [0.5, -0.25]]
    )
    ring = circle_outline([1.0, -1.0], 0.5, n=4)
    np.testing.assert_allclose(ring, [[1.5, -1.0], [1.0, -0.5], [0.5, -1.0], [1.0, -1.5], [1.5, -1.0]], atol=1e-12)
    np.testing.assert_allclose(_view([[1.0, 2.0]]), [[1.0, -2.0]])  # y flipped for the y-down view


def test_blueprint():
    assert isinstance(target_follow_blueprint(), rrb.Blueprint)
    assert isinstance(target_follow_blueprint((0.0, 5.0), (-2.0, 2.0)), rrb.Blueprint)
