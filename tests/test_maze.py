"""maze: the generator, the text format and its errors, the right-hand expert, every stop rule and
reward term at constructed states, specs in both modes, seeding and the train/test split."""

from __future__ import annotations

import math

import numpy as np
import pytest
from torchrl.envs.utils import check_env_specs

from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.sim.geometry2d import Shapes, clearance, signed_distance
from torchrl_nav.tasks.maze.generator import (
    PARK,
    PARKED_GROUP,
    block_centers,
    edge_sizes,
    generate_maze,
    generate_mazes,
    load_maze_file,
    maze_seed,
    parse_maze_text,
)
from torchrl_nav.tasks.maze.right_hand import RightHandExpert, pursuit_action, right_hand_path

STILL = np.array([[-1.0, 0.0]])  # v = 0 (the action's v spans [0, 0.26] m/s), w = 0
AHEAD = np.array([[1.0, 0.0]])
SPIN = np.array([[-1.0, 1.0]])  # v = 0, full left turn
CORRIDOR = "#########\n#S      E\n#########\n"  # 9 x 3 blocks of 1 m: S at (-3, 0), the exit gap at x >= 3.5
CENTRAL = np.deg2rad([-15.0, -7.5, 0.0, 7.5, 15.0])  # the 5 central beams of the 25-beam, 180-degree fan


def write(tmp_path, text: str, name: str = "maze.txt") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def task_of(num_envs=1, seed=0, **params):
    return make_task({"name": "maze", **params}, num_envs=num_envs, seed=seed, nthread=1)


def step(task, action, times=1):
    for _ in range(times):
        result = task.step(np.repeat(action, task.num_envs, axis=0))
    return result


def place(task, pos, heading):
    task.set_robot_pose(np.array([0]), np.array([pos], float), np.array([heading], float))


# ---- text mazes ---------------------------------------------------------------------------


def test_text_maze_is_parsed():
    maze = parse_maze_text("#####\n#S..E\n#####\n", cell_size=1.0)
    assert maze.wall.shape == (3, 5) and maze.start == (1, 1) and maze.exit == (1, 4)
    assert maze.size == (5.0, 3.0)
    assert np.allclose(maze.points(np.array([[1, 1], [1, 4]])), [[-1.0, 0.0], [2.0, 0.0]])
    shipped = load_maze_file("scenarios/mazes/small.txt", 1.0)
    assert shipped.path[-1].tolist() == list(shipped.exit)


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("#####\n#S  #\n#####\n", "no E (exit)"),
        ("#####\n#   E\n#####\n", "no S (start)"),
        ("#####\n#SS E\n#####\n", "2 S (start)"),
        ("#####\n#S  E\n####\n", "ragged rows"),
        ("#####\n#S x E\n######\n", "holds 'x'"),
        ("#####\n#S   \n#E###\n", "must be # (only the exit"),
        ("#####\nS   E\n#####\n", "is on the outer wall; the start must be inside"),
        ("####E\n#S  #\n#####\n", "not a corner"),
        ("#####\n#S#.E\n#####\n", "cannot be reached from S"),
        (
            "#########\n#       #\n#   #   #\n#       #\n# # S # #\n#       #\n#   #   #\n#       #\n####E####\n",
            "right-hand rule from S never reaches E",
        ),
        ("", "empty"),
    ],
)
def test_bad_text_mazes_fail_with_one_sentence(tmp_path, text, fragment):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        task_of(maze_file=path)
    message = str(err.value)
    assert "env.maze_file" in message and fragment in message and "\n" not in message


def test_missing_maze_file_names_the_key():
    with pytest.raises(ConfigError, match=r"env\.maze_file"):
        task_of(maze_file="/nonexistent/maze.txt")


def test_generated_maze_round_trips_through_the_text_format():
    maze = generate_maze(7, (4, 3), loops=0.3)
    again = parse_maze_text(maze.to_text(), cell_size=1.0)
    assert (again.wall == maze.wall).all() and again.start == maze.start and again.exit == maze.exit


# ---- the right-hand expert ---------------------------------------------------------------


def test_expert_walks_a_straight_corridor():
    maze = parse_maze_text(CORRIDOR, 1.0)
    assert maze.path.tolist() == [[1, c] for c in range(1, 9)]


def test_expert_takes_the_right_hand_turns():
    maze = parse_maze_text("#######\n#S    #\n# ### #\n#     #\n#####E#\n", 1.0)
    # of the two ways round the block it keeps its right hand on the west wall
    assert maze.heading == 3
    assert maze.path.tolist() == [[1, 1], [2, 1], [3, 1], [3, 2], [3, 3], [3, 4], [3, 5], [4, 5]]


def test_expert_walks_into_a_dead_end_and_back():
    maze = parse_maze_text("######\n#S   E\n# ####\n#   ##\n######\n", 1.0)
    assert maze.path.tolist() == [
        [1, 1],
        [2, 1],
        [3, 1],
        [3, 2],
        [3, 3],
        [3, 2],
        [3, 1],
        [2, 1],
        [1, 1],
        [1, 2],
        [1, 3],
        [1, 4],
        [1, 5],
    ]


def test_expert_starting_in_an_open_room_walks_to_a_wall_first():
    text = "#######\n#     #\n#     #\n#  S  #\n#     #\n###E###\n"
    wall = parse_maze_text(text, 1.0).wall
    path, exited = right_hand_path(wall, (3, 3), 0, (5, 3))  # facing east, nothing at the right hand
    assert exited
    # straight to the east wall, turn left (the wall at the right hand), then follow the walls round
    assert path[:3].tolist() == [[3, 3], [3, 4], [3, 5]] and path[3].tolist() == [2, 5]
    assert path[-1].tolist() == [5, 3]


def _check_right_hand_moves(mazes):
    """Every move goes to an adjacent free block, and after the walker's first turn (a start in the open
    walks straight and turns left at the first wall) each move is the first free one of right, straight,
    left, back (the rule, checked independently of the kernel)."""
    drow, dcol = np.array([0, -1, 0, 1]), np.array([1, 0, -1, 0])
    padded = np.pad(mazes.block, ((0, 0), (1, 1), (1, 1)), constant_values=True)
    for i in range(len(mazes.seeds)):
        path = mazes.path[i, : mazes.count[i]]
        step = np.diff(path, axis=0)
        assert (np.abs(step).sum(axis=1) == 1).all()
        assert not mazes.block[i][path[:, 0], path[:, 1]].any()
        heading = np.select([step[:, 1] == 1, step[:, 0] == -1, step[:, 1] == -1], [0, 1, 2], 3)
        turned = np.flatnonzero(heading[1:] != heading[:-1])
        first = turned[0] + 1 if len(turned) else len(heading)
        for t in range(first + 1, len(heading)):
            r, c = path[t] + 1
            for turn in (3, 0, 1, 2):
                d = (heading[t - 1] + turn) % 4
                if d == heading[t]:
                    break
                assert padded[i, r + drow[d], c + dcol[d]], (mazes.seeds[i], t)


@pytest.mark.parametrize(
    "cells, loops",
    [((2, 2), 0.0), ((5, 5), 0.0), ((9, 4), 0.0), ((5, 5), 0.2), ((8, 8), 0.5), ((6, 3), 1.0), ((14, 14), 0.1)],
)
def test_expert_exits_every_generated_maze(cells, loops):
    seeds = np.arange(300)
    mazes = generate_mazes(seeds, list(cells), loops)
    assert (mazes.count > 0).all()
    ends = mazes.path[np.arange(len(seeds)), mazes.count - 1]
    assert (ends == mazes.exit).all()
    _check_right_hand_moves(mazes)
    # the continuous walker reaches the exit of each one too
    rows, cols = edge_sizes(mazes.rows, mazes.cols, 1.0, 0.1)
    xs, ys = block_centers(rows, cols)
    points = np.stack([xs[mazes.path[..., 1]], ys[mazes.path[..., 0]]], axis=-1)
    expert = RightHandExpert(len(seeds), points.shape[1], speed=0.2, stop_distance=0.8)
    expert.set_paths(seeds, points, mazes.count, mazes.count - 1)
    for _ in range(2000):
        expert.step(2.5)
        if expert.done.all():
            break
    assert expert.done.all()
    exits = np.stack([xs[mazes.exit[:, 1]], ys[mazes.exit[:, 0]]], axis=1)
    assert np.allclose(expert.position, exits)


def test_expert_slows_down_as_the_student_falls_behind():
    expert = RightHandExpert(1, 3, speed=0.2, stop_distance=0.8)
    assert np.allclose(expert.speeds(np.array([0.0, 0.4, 0.8, 2.0])), [0.2, 0.1, 0.0, 0.0])
    assert np.allclose(expert.speeds(None), [0.2])
    expert.set_paths(np.array([0]), np.array([[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]]), np.array([3]), np.array([2]))
    expert.step(7.5)
    assert np.allclose(expert.position, [[1.0, 0.5]]) and expert.heading[0] == pytest.approx(math.pi / 2)
    assert not expert.done[0] and expert.exit_length[0] == pytest.approx(2.0)


# ---- generated mazes and their walls ------------------------------------------------------


def test_perfect_mazes_have_no_loops_and_loops_remove_walls():
    perfect = generate_mazes(np.arange(20), [6, 4], 0.0)
    interior = perfect.h_wall[:, 1:-1].sum(axis=(1, 2)) + perfect.v_wall[:, :, 1:-1].sum(axis=(1, 2))
    assert (interior == (6 - 1) * (4 - 1)).all()  # a spanning tree's complement
    ring = perfect.h_wall[:, [0, -1]].sum(axis=(1, 2)) + perfect.v_wall[:, :, [0, -1]].sum(axis=(1, 2))
    assert (ring == 2 * (6 + 4) - 1).all()  # exactly one exit gap in the outer wall
    loopy = generate_mazes(np.arange(20), [6, 4], 0.5)
    loopy_interior = loopy.h_wall[:, 1:-1].sum(axis=(1, 2)) + loopy.v_wall[:, :, 1:-1].sum(axis=(1, 2))
    assert (loopy_interior == 15 - 8).all()  # round(0.5 x 15) of the 15 standing interior walls removed


def test_wall_slots_cover_exactly_the_wall_blocks():
    task = task_of(cells=[4, 3], loops=0.4)
    task.reset()
    mazes = generate_mazes(task.maze_seeds[:1], [4, 3], 0.4)
    rows, cols = edge_sizes(3, 4, 1.0, 0.1)
    xs, ys = block_centers(rows, cols)
    for dx, dy in ((0, 0), (-0.4, -0.4), (0.4, 0.4), (-0.4, 0.4), (0.4, -0.4)):
        px = xs[None, :] + dx * cols[None, :]
        py = ys[:, None] + dy * rows[:, None]
        points = np.stack(np.broadcast_arrays(px, py), axis=-1).reshape(1, -1, 2)
        inside = (signed_distance(points, task.walls.subset([0])) < 0).any(axis=-1).reshape(mazes.block.shape[1:])
        assert (inside == mazes.block[0]).all()


def test_lidar_sees_the_generated_walls():
    task = task_of(num_envs=4, cells=[5, 5])
    task.reset()
    pos, yaw = task.robot_pose()
    ahead = task.scan[:, 12]  # the fan's middle beam looks along the heading
    mazes = generate_mazes(task.maze_seeds, [5, 5], 0.0)
    rows, cols = edge_sizes(5, 5, 1.0, 0.1)
    xs, ys = block_centers(rows, cols)
    for i in range(4):
        d = int(np.round(yaw[i] / (math.pi / 2))) % 4
        r, c = mazes.start[i]
        dr, dc = [(0, 1), (-1, 0), (0, -1), (1, 0)][d]
        while not mazes.block[i, r + dr, c + dc]:
            r, c = r + dr, c + dc
        r, c = r + dr, c + dc  # the first wall block ahead: the distance to its near face
        face = {
            0: xs[c] - cols[c] / 2 - pos[i, 0],
            1: ys[r] - rows[r] / 2 - pos[i, 1],
            2: pos[i, 0] - (xs[c] + cols[c] / 2),
            3: pos[i, 1] - (ys[r] + rows[r] / 2),
        }[d]
        assert ahead[i] == pytest.approx(face, abs=1e-6) if face <= 3.5 else np.isinf(ahead[i])


def test_each_sim_has_its_own_walls_and_parked_slots_are_hidden_from_the_lidar():
    task = task_of(num_envs=3, cells=[5, 5], loops=0.3)
    task.reset()
    walls = task._wall_geoms
    # the per-sim wall positions are what the collision checks use, and parked slots are out of the scan
    assert np.allclose(task._geom_pos[:, walls, :2], task.walls.center)
    parked = task.walls.center[..., 0] == PARK
    assert parked.any() and (~parked).any()
    assert (task._geom_group[:, walls] == np.where(parked, PARKED_GROUP, 0)).all()
    assert not np.allclose(task.walls.center[0], task.walls.center[1])
    pos, yaw = task.robot_pose()
    hidden = task.lidar.scan(pos, yaw)[0]
    task._geom_group[:, walls] = 0  # every slot visible: parked ones are 100 m away, beyond range
    assert np.array_equal(task.lidar.scan(pos, yaw)[0], hidden)


def test_clearance_is_the_nearest_signed_distance():
    rng = np.random.default_rng(0)
    n, num_shapes = 4, 7
    shapes = Shapes(
        center=rng.uniform(-2, 2, (n, num_shapes, 2)),
        yaw=rng.uniform(-np.pi, np.pi, (n, num_shapes)),
        half=rng.uniform(0.1, 0.8, (num_shapes, 2)),
        radius=rng.uniform(0.1, 0.8, num_shapes),
        is_box=np.arange(num_shapes) % 2 == 0,
    )
    points = rng.uniform(-3, 3, (n, 50, 2))
    expected = signed_distance(points, shapes).min(axis=-1)
    assert (expected < 0).any()  # some points inside a shape
    assert np.array_equal(clearance(points, shapes), expected)


# ---- stop rules -----------------------------------------------------------------------------


def test_stalling_stops_after_the_window(tmp_path):
    task = task_of(maze_file=write(tmp_path, CORRIDOR))
    task.reset()
    for _ in range(19):
        assert not step(task, STILL).terminated[0]
    r = step(task, STILL)
    assert r.terminated[0] and r.info["stall"][0] and not r.info["collision"][0] and not r.info["lost"][0]
    assert r.info["reward/failure"][0] == pytest.approx(-1.5)
    # meanwhile the expert walked ahead, slowing down: d = 0.8 (1 - exp(-0.2 t / 0.8)) after t = 2 s
    assert r.info["expert_distance"][0] == pytest.approx(0.8 * (1 - math.exp(-0.5)), abs=0.01)


def test_expert_waits_for_a_student_that_stands_still(tmp_path):
    task = task_of(maze_file=write(tmp_path, CORRIDOR), stall_steps=1000)
    task.reset()
    r = step(task, STILL, 300)
    assert not r.terminated[0] and not r.info["lost"][0]
    assert 0.79 < r.info["expert_distance"][0] <= 0.8 < task.p.max_expert_distance


def test_stall_counts_only_every_fourth_speed(tmp_path):
    task = task_of(maze_file=write(tmp_path, CORRIDOR), stall_steps=8, stall_stride=4, mode="solo")
    task.reset()
    pos, yaw = task.robot_pose()
    for moving, stalls in ((-2, True), (-4, False)):  # after this step's shift: positions -3 and -5
        task.v_hist[:] = 0.0
        task.v_hist[0, moving] = 0.2
        task.steps[:] = 10
        _, terminated, info = task._rules(pos, yaw, np.zeros(1), np.zeros(1))
        assert info["stall"][0] == stalls == terminated[0]  # only positions -1 and -5 of the last 8 count


def test_lidar_return_below_the_radius_is_a_collision(tmp_path):
    task = task_of(maze_file=write(tmp_path, CORRIDOR), mode="solo")
    task.reset()
    place(task, (0.0, 0.3), math.pi / 2)  # the north wall's face 0.2 m ahead
    r = step(task, STILL)
    assert task.scan[0].min() < task.p.robot_radius
    assert r.terminated[0] and r.info["collision"][0] and not r.info["success"][0]
    assert r.info["reward/failure"][0] == pytest.approx(-1.5)


def test_wall_behind_the_fan_is_a_collision_too(tmp_path):
    task = task_of(maze_file=write(tmp_path, CORRIDOR), mode="solo")
    task.reset()
    place(task, (0.0, -0.3), math.pi / 2)  # the south wall 0.2 m behind: the forward fan cannot see it
    r = step(task, STILL)
    assert task.scan[0].min() > task.p.robot_radius
    assert r.terminated[0] and r.info["collision"][0]


def test_reaching_the_exit_is_success(tmp_path):
    task = task_of(maze_file=write(tmp_path, CORRIDOR), mode="solo")
    task.reset()
    place(task, (3.45, 0.0), 0.0)
    r = step(task, STILL)
    assert not r.terminated[0]
    place(task, (3.55, 0.0), 0.0)  # past the outer wall's inner face (x = 3.5), inside the gap
    r = step(task, STILL)
    assert r.terminated[0] and r.info["success"][0] and r.info["reward/finish"][0] == pytest.approx(10.0)
    assert r.info["reward/failure"][0] == 0.0


def test_too_far_from_the_expert_is_lost_only_when_following(tmp_path):
    path = write(tmp_path, CORRIDOR)
    for mode, lost in (("follow_expert", True), ("solo", False)):
        task = task_of(maze_file=path, mode=mode)
        task.reset()
        place(task, (-1.5, 0.0), 0.0)  # 1.5 m ahead of the expert, C_max = 1.0
        r = step(task, STILL)
        assert r.info["lost"][0] == lost and r.terminated[0] == lost
    task = task_of(maze_file=path, max_expert_distance=2.0)
    task.reset()
    place(task, (-1.5, 0.0), 0.0)
    assert not step(task, STILL).info["lost"][0]  # C_max is configurable


def test_a_text_mazes_default_limit_grows_to_fit_its_walk_and_an_explicit_one_is_kept(tmp_path):
    rows = ["#" * 21, "#S" + " " * 18 + "#"]  # a serpentine: 7 corridors of 19 m joined at alternate ends
    for k in range(6):
        rows += ["#" * 19 + " #" if k % 2 == 0 else "# " + "#" * 19, "#" + " " * 19 + "#"]
    rows[-1] = "#" + " " * 19 + "E"
    rows.append("#" * 21)
    path = tmp_path / "big.txt"
    path.write_text("\n".join(rows) + "\n")
    grown = task_of(maze_file=str(path))  # the default 400 s
    assert grown.max_steps * grown.p.ctrl_dt > 400
    kept = task_of(maze_file=str(path), episode_seconds=120.0)
    assert kept.max_steps == round(120.0 / kept.p.ctrl_dt)


def test_time_limit_truncates(tmp_path):
    task = task_of(maze_file=write(tmp_path, CORRIDOR), episode_seconds=1.0)
    task.reset()
    for _ in range(9):
        assert not step(task, AHEAD).truncated[0]
    r = step(task, AHEAD)
    assert r.truncated[0] and not r.terminated[0] and r.info["timeout"][0]


# ---- reward terms -----------------------------------------------------------------------------


def test_each_reward_term_at_a_constructed_state(tmp_path):
    path = write(tmp_path, CORRIDOR)
    for mode in ("follow_expert", "solo"):
        task = task_of(maze_file=path, mode=mode)
        task.reset()
        place(task, (-2.5, 0.1), math.pi / 2)  # 0.5 m east of the start, facing the north wall 0.4 m away
        r = step(task, STILL)
        pos, _ = task.robot_pose()
        info = {k: v[0] for k, v in r.info.items()}
        assert info["reward/dist"] == pytest.approx(math.hypot(0.5, 0.1), abs=1e-6)
        assert info["reward/lid_rot"] == pytest.approx(np.mean(0.4 / np.cos(CENTRAL)) - 1.0, abs=1e-6)
        assert info["reward/speed"] == pytest.approx(0.0, abs=1e-9)
        assert info["reward/turn"] == pytest.approx(0.0, abs=1e-9)
        assert info["reward/impasse"] == pytest.approx(-0.3 * 0.5)  # stopped, not turning
        assert info["reward/finish"] == 0.0 and info["reward/failure"] == 0.0
        gap = np.linalg.norm(pos[0] - task.expert.position[0])
        follow = mode == "follow_expert"
        assert info["reward/heading"] == pytest.approx(-0.8 * math.pi / 2 if follow else 0.0, abs=1e-6)
        assert info["reward/distance"] == pytest.approx(-gap if follow else 0.0)
        assert info["expert_distance"] == pytest.approx(gap)
        terms = [v for k, v in info.items() if k.startswith("reward/")]
        assert r.reward[0] == pytest.approx(sum(terms))


def test_speed_turn_and_impasse_terms_follow_the_measured_speeds(tmp_path):
    task = task_of(maze_file=write(tmp_path, CORRIDOR), mode="solo")
    task.reset()
    r = step(task, SPIN)  # turning in place: stopped but turning
    v, w = task.vel[0]
    assert abs(v) < 1e-6 and w > 1.0
    assert r.info["reward/impasse"][0] == pytest.approx(0.3 * 0.5)
    assert r.info["reward/turn"][0] == pytest.approx(0.0015 * w**2)
    task.reset()
    r = step(task, np.array([[0.6, 0.2]]), 5)
    v, w = task.vel[0]
    assert v > 0.15 and r.info["reward/speed"][0] == pytest.approx(v)
    assert r.info["reward/turn"][0] == pytest.approx(0.0015 * w**2)
    assert r.info["reward/impasse"][0] == 0.0  # moving


def test_reward_weights_come_from_the_config(tmp_path):
    task = task_of(maze_file=write(tmp_path, CORRIDOR), mode="solo", reward={"finish": 5.0, "impasse": 0.0})
    task.reset()
    place(task, (3.55, 0.0), 0.0)
    r = step(task, STILL)
    assert r.info["reward/finish"][0] == pytest.approx(5.0) and r.info["reward/impasse"][0] == 0.0
    with pytest.raises(ConfigError, match=r"env\.reward\.bonus"):
        task_of(reward={"bonus": 1.0})


# ---- observation, specs, episodes ------------------------------------------------------------


def test_observation_is_the_papers_33_values_in_both_modes(tmp_path):
    path = write(tmp_path, CORRIDOR)
    for mode in ("follow_expert", "solo"):
        task = task_of(maze_file=path, mode=mode)
        obs = task.reset()
        assert obs.shape == (1, 33) and task.obs_dim == 33
        assert np.allclose(obs[0, :25], task.lidar.observe(task.scan)[0])
        assert np.allclose(obs[0, 25:], [0, 0, 0, 1, 0, 1, 0, 0])  # at rest
        obs = step(task, np.array([[1.0, 0.5]])).obs[0]
        v, w = task.vel[0] / [0.26, 1.82]
        assert np.allclose(obs[25:31], [v, w, math.sin(v), math.cos(v), math.sin(w), math.cos(w)], atol=1e-6)
        assert np.allclose(obs[31:], [v, w], atol=1e-6)  # the change since rest


@pytest.mark.parametrize("mode", ["follow_expert", "solo"])
def test_check_env_specs(mode):
    check_env_specs(BatchedMujocoEnv(task_of(num_envs=3, cells=[3, 3], mode=mode)))


def test_same_seed_same_mazes_whatever_num_envs():
    small, big = task_of(num_envs=2, loops=0.2), task_of(num_envs=5, loops=0.2)
    for ids in (None, np.array([0])):  # the first episodes, then env 0's second
        small.reset(ids), big.reset(ids)
        assert (small.maze_seeds == big.maze_seeds[:2]).all()
        assert np.allclose(small.walls.center, big.walls.center[:2])
        assert np.allclose(small.expert.path, big.expert.path[:2])
        assert np.allclose(small.robot_pose()[0], big.robot_pose()[0][:2])
    assert len(set(big.maze_seeds.tolist())) == 5


def test_train_and_test_mazes_are_disjoint():
    seeds = {}
    for maze_set in ("train", "test"):
        task = task_of(num_envs=32, maze_set=maze_set, cells=[6, 6])
        drawn = []
        for _ in range(3):
            task.reset()
            drawn.append(task.maze_seeds.copy())
        seeds[maze_set] = np.concatenate(drawn)
    assert (seeds["train"] % 2 == 0).all() and (seeds["test"] % 2 == 1).all()
    assert (maze_seed([3, 4], "train") == [6, 8]).all() and (maze_seed([3, 4], "test") == [7, 9]).all()
    grids = {s: {generate_mazes(v, [6, 6]).block[i].tobytes() for i in range(len(v))} for s, v in seeds.items()}
    assert not grids["train"] & grids["test"]
    assert task.eval_params["maze_set"] == "test"  # evaluation draws unseen mazes


def test_a_scripted_follower_exits_with_the_expert(tmp_path):
    for params in ({"maze_file": "scenarios/mazes/small.txt"}, {"cells": [3, 3], "loops": 0.3}):
        task = task_of(num_envs=2, **params)
        task.reset()
        done = np.zeros(2, bool)
        last = {}
        for _ in range(task.max_steps):
            pos, yaw = task.robot_pose()
            r = task.step(pursuit_action(pos, yaw, task.expert.position, 0.26, 1.82))
            for k, v in r.info.items():
                last.setdefault(k, v.copy())[r.terminated & ~done] = v[r.terminated & ~done]
            done |= r.terminated
            if done.all():
                break
        metrics = task.episode_metrics(last)
        assert done.all() and (metrics["success"] == 1).all() and (metrics["collision"] == 0).all()
        # it trails the expert, which walks at 0.2 m/s at best
        assert (metrics["time_to_exit_s"] > 0.8 * metrics["expert_time_s"]).all()


def test_grid_size_may_grow_up_to_the_slot_budget():
    task = task_of(num_envs=2, cells=[3, 3], max_cells=[5, 4])
    task.reset()
    task.set_params({"cells": [5, 4]})
    task.reset(np.array([1]))
    assert (task.walls.center[1] < 50).sum() > (task.walls.center[0] < 50).sum()
    with pytest.raises(ConfigError, match=r"env\.cells"):
        task.set_params({"cells": [6, 4]})


@pytest.mark.parametrize(
    "params, key",
    [
        ({"mode": "chase"}, "env.mode"),
        ({"maze_set": "val"}, "env.maze_set"),
        ({"cells": [1, 4]}, "env.cells"),
        ({"loops": 1.5}, "env.loops"),
        ({"corridor": 0.3}, "env.corridor"),
        ({"max_linear": 0.5}, "env.max_linear"),
        ({"lidar": {"fov": 7.0}}, "env.lidar.fov"),
        ({"lidar": {"rays": 3}}, "env.lidar.rays"),
    ],
)
def test_bad_params_fail_with_the_key(params, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        task_of(**params)


def test_the_config_file_matches_the_params():
    from omegaconf import OmegaConf

    from torchrl_nav.app import CONF_DIR
    from torchrl_nav.config import check_env

    cfg = OmegaConf.load(CONF_DIR / "env" / "maze.yaml")
    check_env(cfg)
