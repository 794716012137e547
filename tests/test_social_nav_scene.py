"""The social_nav Rerun scene: a short recorded rollout that `rerun rrd verify` accepts, the
agent-name check, and the geometry helpers with exact numbers."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
import rerun.blueprint as rrb

from torchrl_nav.envs.builder import make_task
from torchrl_nav.logging.rerun import SceneRecorder, rerun_cli
from torchrl_nav.tasks.social_nav.scene import (
    MAX_RAYS,
    _view,
    box_outline,
    footprint,
    lidar_segments,
    log_social_nav_scene,
    social_nav_blueprint,
)


def _rerun(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([rerun_cli(), *args], capture_output=True, text=True, timeout=60)


@pytest.fixture
def task():
    task = make_task({"name": "social_nav", "num_people": 2}, num_envs=2, seed=0, nthread=1)
    task.reset()
    return task


def test_recorded_rollout_verifies(task, tmp_path):
    rows, agents = np.arange(2), ["a", "b"]
    rng = np.random.default_rng(0)
    path = tmp_path / "rollouts" / "nav.rrd"
    with SceneRecorder(path, "torchrl_nav", blueprint=social_nav_blueprint()) as rec:
        rec.set_time(0, episode=0)
        task.log_scene(rec, rows, agents)  # before the first step: no reward terms yet
        for step in range(1, 21):
            res = task.step(rng.uniform(-1, 1, (2, 2)))
            done = res.terminated | res.truncated
            if step == 10:
                done[0] = True  # a new episode (and layout) for row a at least once
            if done.any():
                task.reset(np.flatnonzero(done))
            rec.set_time(step, episode=int(task.episodes[0]))
            task.log_scene(rec, rows, agents)
        scratch = rec.scratch["social_nav_scene"]
        paths = scratch["paths"]
        assert len(paths["a"]) == 11 and len(paths["b"]) in range(1, 22)  # row a's path restarted at step 10
        assert [scratch["episode"][n] for n in agents] == list(task.episodes)
        state = task.scene_state()
        state["episode"] = task.episodes.copy()
        log_social_nav_scene(rec, state, static=True)  # a snapshot, default names env0, env1
    assert path.exists() and path.stat().st_size > 0
    done = _rerun("rrd", "verify", str(path))
    assert done.returncode == 0, done.stdout + done.stderr
    stats = _rerun("rrd", "stats", str(path))
    assert stats.returncode == 0, stats.stdout + stats.stderr
    text = stats.stdout + stats.stderr
    for entity in (
        "/envs/a/walls",
        "/envs/a/obstacles",
        "/envs/b/robot",
        "/envs/a/path",
        "/envs/b/lidar/rays",
        "/envs/a/lidar/hits",
        "/envs/a/people",
        "/envs/b/people/velocity",
        "/envs/a/people/personal",
        "/envs/b/people/intimate",
        "/envs/a/goal",
        "/rewards/safety/a",
        "/rewards/social/b",
        "/encounters/person_gap/a",
        "/encounters/robot_intrusion/b",
        "/envs/env1/robot",
    ):
        assert entity in text, entity


def test_wrong_number_of_agent_names(task, tmp_path):
    with SceneRecorder(tmp_path / "x.rrd") as rec:
        rec.set_time(0)
        with pytest.raises(ValueError, match="got 1 agent names for 2 env rows"):
            task.log_scene(rec, np.arange(2), ["only_one"])
        with pytest.raises(ValueError, match="got 3 agent names for 1 env rows"):
            task.log_scene(rec, np.arange(1), ["a", "b", "c"])


def test_box_outline_and_footprint_exact():
    out = box_outline([1.0, 2.0], np.pi / 2, [0.5, 0.25])  # a quarter turn swaps the extents
    expected = [[0.75, 2.5], [0.75, 1.5], [1.25, 1.5], [1.25, 2.5], [0.75, 2.5]]
    np.testing.assert_allclose(out, expected, atol=1e-12)
    outline, heading = footprint(np.array([0.0, 0.0]), 0.0)
    np.testing.assert_allclose(outline[:4], [[0.1405, 0.153], [-0.1405, 0.153], [-0.1405, -0.153], [0.1405, -0.153]])
    np.testing.assert_allclose(heading, [[0.0, 0.0], [0.1405, 0.0]])
    np.testing.assert_allclose(_view([[1.0, 2.0]]), [[1.0, -2.0]])  # y flipped for the y-down view


def test_lidar_segments_drop_misses_and_subsample():
    hits, rays = lidar_segments(np.array([1.0, 0.0]), np.pi / 2, [2.0, np.inf, 1.0], [0.0, 0.5, np.pi / 2])
    np.testing.assert_allclose(hits, [[1.0, 2.0], [0.0, 0.0]], atol=1e-12)  # straight ahead, then to the left
    np.testing.assert_allclose(rays[:, 0], [[1.0, 0.0], [1.0, 0.0]])
    angles = np.linspace(-np.pi, np.pi, 360, endpoint=False)
    hits, rays = lidar_segments(np.zeros(2), 0.0, np.ones(360), angles)
    assert hits.shape == (360, 2) and rays.shape == (MAX_RAYS, 2, 2)
    hits, rays = lidar_segments(np.zeros(2), 0.0, np.full(360, np.inf), angles)
    assert hits.shape == (0, 2) and rays.shape == (0, 2, 2)


def test_blueprint_kinds():
    assert isinstance(social_nav_blueprint(), rrb.Blueprint)
    assert isinstance(social_nav_blueprint(["a", "b"]), rrb.Blueprint)
    assert isinstance(social_nav_blueprint(["corridor/orca", "corridor/dwa", "door/orca"]), rrb.Blueprint)


def test_a_finished_episode_is_cleared_the_step_after_it_ends(tmp_path):
    """An evaluation keeps stepping a finished sim until every episode is over; its room must not linger."""
    from torchrl_nav.envs.builder import make_task as build

    task = build({"name": "social_nav", "num_people": 0}, num_envs=1, seed=0, nthread=1)
    task.reset()
    with SceneRecorder(tmp_path / "x.rrd") as rec:
        logged = []
        original = rec.rec.log

        def spy(entity, *args, **kwargs):
            logged.append((rec.step, entity if isinstance(entity, str) else "/".join(entity), type(args[0]).__name__))
            return original(entity, *args, **kwargs)

        rec.rec.log = spy
        task._ended[:] = False
        for step in range(3):
            rec.set_time(step)
            task._ended[:] = step >= 1  # the episode ends at step 1
            task.log_scene(rec, np.arange(1), ["a"])
    clears = [(t, e) for t, e, kind in logged if kind == "Clear" and e == "envs/a"]
    assert clears == [(2, "envs/a")]  # drawn at its last step (1), cleared once at the next
    assert not [e for t, e, kind in logged if t == 2 and e.startswith("envs/a/")]
