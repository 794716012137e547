"""The maze Rerun scene: a short recorded rollout of a few envs that `rerun rrd verify` accepts, read
back to check that every row drew exactly its maze's standing walls (again after a new episode),
text mazes, the evaluation path with a recorder, the agent-name check, and the geometry helpers
with exact numbers."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
import rerun.blueprint as rrb
from rerun.chunk import RrdReader
from torchrl.envs.utils import RandomPolicy

from torchrl_nav.envs.builder import make_task
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.logging.rerun import SceneRecorder, rerun_cli
from torchrl_nav.tasks.maze.generator import PARK, generate_mazes
from torchrl_nav.tasks.maze.right_hand import pursuit_action
from torchrl_nav.tasks.maze.scene import (
    GHOST_ALPHA,
    exit_box,
    lidar_fan,
    log_maze_scene,
    maze_blueprint,
    standing_walls,
    student_outline,
)

from conftest import make_cfg

ROW_ENTITIES = (
    "walls",
    "exit",
    "student",
    "student_path",
    "expert",
    "expert/heading",
    "expert_path",
    "lidar/hits",
    "lidar/returns",
)


def _rerun(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([rerun_cli(), *args], capture_output=True, text=True, timeout=60)


def _verified_entities(path) -> str:
    """`rerun rrd verify` must accept the file; returns `rerun rrd stats`' text (it lists every entity)."""
    done = _rerun("rrd", "verify", str(path))
    assert done.returncode == 0, done.stdout + done.stderr
    stats = _rerun("rrd", "stats", str(path))
    assert stats.returncode == 0, stats.stdout + stats.stderr
    return stats.stdout + stats.stderr


def _logged_walls(path, name: str) -> list[np.ndarray]:
    """Every frame of ``envs/<name>/walls`` read back from the file: wall centres (k, 2), in world y-up."""
    frames = []
    for chunk in RrdReader(path).stream().filter(content=f"/envs/{name}/walls").to_chunks():
        for centers in chunk.to_record_batch().column("Boxes2D:centers").to_pylist():
            frames.append(np.asarray(centers, np.float64).reshape(-1, 2) * [1.0, -1.0])
    return frames


def _standing_walls(task, seed: int) -> int:
    """The number of walls of the task's generated maze of ``seed``, rebuilt from the seed alone."""
    p = task.p
    maze = generate_mazes([int(seed)], list(p.cells), p.loops, p.start_distance)
    return int(maze.h_wall.sum() + maze.v_wall.sum())


def _follow_expert(task) -> np.ndarray:
    pos, yaw = task.robot_pose()
    return pursuit_action(pos, yaw, task.expert.position, task.p.max_linear, task.p.max_angular)


def test_recorded_rollout_verifies_and_draws_the_standing_walls(tmp_path):
    task = make_task({"name": "maze"}, num_envs=3, seed=0, nthread=1)
    task.reset()
    rows, agents = np.arange(3), ["a", "b", "c"]
    path = tmp_path / "rollouts" / "maze.rrd"
    seeds = [task.maze_seeds.copy()]
    with SceneRecorder(path, "torchrl_nav", blueprint=task.scene_blueprint()) as rec:
        rec.set_time(0, episode=int(task.episodes[0]))
        task.log_scene(rec, rows, agents)  # before the first step: at the start
        scratch = rec.scratch["maze_scene"]
        lengths = []
        for step in range(1, 25):
            res = task.step(_follow_expert(task))
            done = res.terminated | res.truncated
            if step == 12:
                done[0] = True  # a new episode (a new maze) for row a
            if done.any():
                task.reset(np.flatnonzero(done))
            rec.set_time(step, episode=int(task.episodes[0]))
            task.log_scene(rec, rows, agents)
            lengths.append(
                [len(scratch["paths"][i][part]) for i in range(3) for part in ("student_path", "expert_path")]
            )
        seeds.append(task.maze_seeds.copy())
        lengths = np.array(lengths)
        assert list(lengths[:11, 0]) == list(range(2, 13)) and list(lengths[11:, 0]) == list(range(1, 14))
        np.testing.assert_array_equal(lengths[:, 1], lengths[:, 0])  # the expert's path restarts with it
        assert (np.diff(lengths[:, 2]) == 1).all() and (np.diff(lengths[:, 4]) == 1).all()  # b, c never reset
        np.testing.assert_allclose(scratch["paths"][1]["expert_path"][-1], task.expert.position[1])
        assert scratch["walls_drawn"] == [_standing_walls(task, s) for s in task.maze_seeds]
        log_maze_scene(
            rec,
            {
                **task.scene_state(),
                "exit_lo": task.exit_lo,
                "exit_hi": task.exit_hi,
                "range_max": 3.5,
                "episode": task.episodes.copy(),
            },
            static=True,
        )  # env0, env1, env2
    assert seeds[0][0] != seeds[1][0] and (seeds[0][1:] == seeds[1][1:]).all()
    text = _verified_entities(path)
    for name in agents:
        for part in ROW_ENTITIES:
            assert f"/envs/{name}/{part}" in text, (name, part)
        assert f"/distance/{name}" in text and f"/speed/{name}/v" in text and f"/speed/{name}/w" in text
    assert "/envs/env2/walls" in text
    walls_a, walls_b = _logged_walls(path, "a"), _logged_walls(path, "b")
    assert len(walls_a) == 2 and len(walls_b) == 1  # a's walls again for its second maze only
    assert [len(frame) for frame in walls_a] == [_standing_walls(task, s[0]) for s in seeds]
    placed = standing_walls(task.walls.center[1], task.walls.half)[0]
    np.testing.assert_allclose(walls_b[0], placed)  # row b's maze, wall for wall
    assert np.abs(walls_b[0]).max() < PARK / 2


def test_text_maze_walls_are_its_boxes_and_a_solo_expert_is_a_ghost(tmp_path):
    task = make_task(
        {"name": "maze", "maze_file": "scenarios/mazes/small.txt", "mode": "solo"}, num_envs=2, seed=0, nthread=1
    )
    task.reset()
    path = tmp_path / "text.rrd"
    with SceneRecorder(path, blueprint=maze_blueprint(["a", "b"])) as rec:
        for step in range(3):
            task.step(_follow_expert(task))
            rec.set_time(step, episode=0)
            task.log_scene(rec, np.arange(2), ["a", "b"])
        drawn = rec.scratch["maze_scene"]["walls_drawn"]
    boxes = task.text_maze.wall_boxes()[0]
    assert drawn == [len(boxes)] * 2
    _verified_entities(path)
    np.testing.assert_allclose(_logged_walls(path, "b")[0], boxes)
    colors = [
        c
        for chunk in RrdReader(path).stream().filter(content="/envs/a/expert").to_chunks()
        for c in chunk.to_record_batch().column("Points2D:colors").to_pylist()
    ]
    assert len(colors) == 3 and all(c[0] & 0xFF == GHOST_ALPHA for c in colors)  # RGBA packed, alpha last


def test_evaluate_records_a_maze_scene(tmp_path):
    cfg = make_cfg(["env=maze", "env.episode_seconds=3.0", "env.nthread=1"])
    env = make_eval_env(cfg.env, episodes=3, seed=7, action_mode="continuous")
    path = tmp_path / "rollouts" / "eval.rrd"
    with SceneRecorder(path, app_id="torchrl_nav_maze", blueprint=env.task.scene_blueprint()) as rec:
        result = evaluate(RandomPolicy(env.action_spec), env, recorder=rec, record_rows=2)
        drawn = rec.scratch["maze_scene"]["walls_drawn"]
    assert result.headline == "success" and len(result.per_episode["success"]) == 3
    assert env.task.p.maze_set == "test"  # evaluation draws unseen mazes ...
    assert drawn == [_standing_walls(env.task, s) for s in env.task.maze_seeds[:2]]  # ... and draws their walls
    text = _verified_entities(path)
    assert "/envs/env0/walls" in text and "/envs/env1/lidar/hits" in text and "/distance/env1" in text
    assert "/envs/env2/walls" not in text  # only the rows asked for


def test_wrong_number_of_agent_names(tmp_path):
    task = make_task({"name": "maze"}, num_envs=2, seed=0, nthread=1)
    task.reset()
    with SceneRecorder(tmp_path / "x.rrd") as rec:
        rec.set_time(0)
        with pytest.raises(ValueError, match="got 1 agent names for 2 env rows"):
            task.log_scene(rec, np.arange(2), ["only_one"])


def test_geometry_helpers_exact():
    center = np.array([[1.0, 2.0], [PARK, PARK], [-0.5, 0.0]])
    half = np.array([[0.6, 0.05], [0.6, 0.05], [0.05, 0.6]])
    kept, kept_half = standing_walls(center, half)
    np.testing.assert_array_equal(kept, [[1.0, 2.0], [-0.5, 0.0]])
    np.testing.assert_array_equal(kept_half, [[0.6, 0.05], [0.05, 0.6]])
    # an exit gap on the east side at (3, 0): the task's box runs 50 m east; the drawing stops 1 m out
    mid, gap_half = exit_box([2.95, -0.5], [53.05, 0.5], [3.0, 0.0])
    np.testing.assert_allclose(mid, [3.475, 0.0])
    np.testing.assert_allclose(gap_half, [0.525, 0.5])
    hits, misses, returns = lidar_fan([1.0, 1.0], np.pi / 2, [2.0, np.inf, 0.5], [-np.pi / 2, 0.0, np.pi / 2], 3.5)
    np.testing.assert_allclose(returns, [[3.0, 1.0], [0.5, 1.0]], atol=1e-12)  # right, then left of +y
    np.testing.assert_allclose(hits[:, 0], [[1.0, 1.0]] * 2)
    np.testing.assert_allclose(misses, [[[1.0, 1.0], [1.0, 4.5]]], atol=1e-12)  # straight ahead, to range_max
    ring, heading = student_outline([0.0, 0.0], np.pi, 0.21)
    np.testing.assert_allclose(heading, [[0.0, 0.0], [-0.21, 0.0]], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(ring, axis=1), 0.21)


def test_blueprint():
    assert isinstance(maze_blueprint(), rrb.Blueprint)
    assert isinstance(maze_blueprint(["a", "b"], view_range=8.0), rrb.Blueprint)
