"""target_follow: both robots' kinematics, every target pattern, the reward tables, success,
the waypoint CSV and its errors, specs and seeding.

The target is pinned where a test needs it with a CSV path that stands still, so rewards
compare with the paper's tables in closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from torchrl.envs.utils import check_env_specs

from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks.target_follow.paths import PATTERN_IDS, bounce, load_waypoints

V_MAX, W_MAX = 0.5, 2.0  # the default speed limits
DT = 0.1  # s per step


def task_of(num_envs=1, seed=0, **params):
    params.setdefault("observation", "paper")  # most tests read the paper's 15 world-frame values
    return make_task({"name": "target_follow", **params}, num_envs=num_envs, seed=seed, nthread=1)


def action(v, w, n=1):
    """The action that commands V = v (m/s, reverse off: [-1, 1] -> [0, 0.5]) and W = w (rad/s)."""
    return np.tile([[2 * v / V_MAX - 1, w / W_MAX]], (n, 1))


def write_csv(tmp_path, text, name="path.csv"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.fixture
def pinned(tmp_path):
    """A path file that holds the target at (x, y)."""

    def make(x, y):
        return write_csv(tmp_path, f"t,x,y\n0,{x},{y}\n1,{x},{y}\n", name=f"pin_{x}_{y}.csv")

    return make


# ---- kinematics ---------------------------------------------------------------------------

# measured (V = 0.3 m/s, W = 0.5 rad/s, 2 s): kinematic 0.9 mm and 0.3 mrad, the semi-implicit
# Euler step (the heading lags half a 5-ms substep) plus the 0.5-ms servos, W (dt/2 + tau) of the
# chord; wheeled 32 mm and 57 mrad, the start-up: the 0.05 N m motors give at most 3 m/s^2 and
# accelerating forward saturates both wheels, so turning starts late. Steady speeds: 1e-6 and 0.5%.
ARC_TOLERANCE = {"kinematic": (0.003, 0.001, 1e-4), "wheeled": (0.05, 0.08, 0.01)}


@pytest.mark.parametrize("robot", ["kinematic", "wheeled"])
def test_constant_commands_drive_the_unicycle_arc(robot):
    pos_tol, yaw_tol, speed_tol = ARC_TOLERANCE[robot]
    v, w = 0.3, 0.5
    task = task_of(robot=robot, pattern="segment")
    obs = task.reset()
    at_rest = [0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0]  # at (0, 0) on the floor, facing +x, still
    np.testing.assert_allclose(obs[0, :13], at_rest, atol=1e-3)
    for _ in range(20):
        result = task.step(action(v, w))
    t = 20 * DT
    pos, yaw = task.robot_pose()
    expected = [v / w * math.sin(w * t), v / w * (1 - math.cos(w * t))]
    assert np.hypot(*(pos[0] - expected)) < pos_tol
    assert abs(yaw[0] - w * t) < yaw_tol
    obs = result.obs[0]
    assert abs(obs[2]) < 1e-3  # on the floor
    # the quaternion turns about z by the heading; the velocities are the commands, in the world frame
    np.testing.assert_allclose(obs[3:7], [math.cos(yaw[0] / 2), 0, 0, math.sin(yaw[0] / 2)], atol=2e-3)
    np.testing.assert_allclose(obs[7:9], v * np.array([math.cos(yaw[0]), math.sin(yaw[0])]), atol=v * speed_tol + 1e-3)
    assert obs[12] == pytest.approx(w, rel=speed_tol)


def test_wheeled_robot_turns_commands_into_wheel_speeds():
    task = task_of(robot="wheeled")
    assert task.wheel_radius == pytest.approx(0.033) and task.track == pytest.approx(0.16)
    task.reset()
    task.step(action(0.4, -1.5))
    left, right = (0.4 + 1.5 * 0.08) / 0.033, (0.4 - 1.5 * 0.08) / 0.033
    np.testing.assert_allclose(task.ctrl[0], [left, right])


# ---- target patterns ------------------------------------------------------------------------


def target_track(task, steps):
    """(steps + 1, n, 2) targets from the reset on, the robot standing still."""
    out = [task.reset()[:, 13:15].astype(np.float64)]
    still = action(0.0, 0.0, task.num_envs)
    for _ in range(steps):
        out.append(task.step(still).obs[:, 13:15].astype(np.float64))
    return np.stack(out)


def test_circle_has_radius_3_a_centre_in_range_and_turns_at_angle_step():
    task = task_of(num_envs=16, pattern="circle")
    track = target_track(task, 30)
    center = task.center
    assert ((center >= 2.0) & (center <= 9.0)).all()
    np.testing.assert_allclose(np.linalg.norm(track - center, axis=2), 3.0, atol=1e-5)
    angle = np.arctan2(track[..., 1] - center[:, 1], track[..., 0] - center[:, 0])
    turn = np.mod(np.diff(angle, axis=0) + np.pi, 2 * np.pi) - np.pi
    np.testing.assert_allclose(turn, 0.1 * DT, atol=1e-5)  # 0.1 rad/s: 0.3 m/s on the 3-m circle
    assert (task.pattern == PATTERN_IDS["circle"]).all()


def test_noisy_circle_deviates_at_most_noise_per_axis_and_step():
    task = task_of(num_envs=16, pattern="noisy_circle")
    track = target_track(task, 30)
    clean = np.stack([task.clean_target(task._all, np.full(16, k * DT)) for k in range(31)])
    deviation = np.abs(track - clean)
    assert deviation.max() <= 0.1 + 1e-5  # float32 observations
    assert deviation.max() > 0.08 and deviation.mean() > 0.03  # and it does deviate, fresh each step
    np.testing.assert_allclose(np.linalg.norm(clean - task.center, axis=2), 3.0, atol=1e-9)


def test_segment_stays_in_2_to_10_along_one_axis_and_reverses():
    task = task_of(num_envs=8, pattern="segment", target_speed=0.3)
    track = target_track(task, 300)  # 30 s = 9 m of travel > the 8-m segment: at least one reversal
    assert ((track >= 2.0 - 1e-5) & (track <= 10.0 + 1e-5)).all()
    for i in range(8):
        moving, fixed = (0, 1) if task.seg_axis[i] == 0 else (1, 0)
        np.testing.assert_allclose(track[:, i, fixed], track[0, i, fixed])
        step = np.diff(track[:, i, moving])
        assert np.abs(step).max() <= 0.03 + 1e-5  # 0.3 m/s
        assert (step > 0.029).any() and (step < -0.029).any()  # it goes both ways
    # the reflection rule on [2, 10]: from 9 going up, after 3 m it is at 8 going down;
    # from 3 going down, after 4 m it is at 5 going up
    lo, hi = np.array([2.0]), np.array([10.0])
    assert bounce(np.array([9.0]), np.array([1.0]), lo, hi, np.array([3.0]))[0] == pytest.approx(8.0)
    assert bounce(np.array([3.0]), np.array([-1.0]), lo, hi, np.array([4.0]))[0] == pytest.approx(5.0)


def test_mixed_draws_each_of_the_three_patterns():
    task = task_of(num_envs=60, pattern="mixed")
    task.reset()
    counts = np.bincount(task.pattern, minlength=4)
    assert counts[:3].min() >= 10 and counts[3] == 0
    r = task.step(action(0.0, 0.0, 60))
    np.testing.assert_array_equal(r.info["pattern"], task.pattern)


def test_same_seed_same_target_paths_whatever_num_envs():
    tracks = []
    for n in (2, 5):
        task = task_of(num_envs=n, seed=7, pattern="mixed")
        first = target_track(task, 20)
        second = target_track(task, 5)  # the second episode of every env
        tracks.append((first[:, :2], second[:, :2], task.pattern[:2].copy()))
    for a, b in zip(*tracks, strict=True):
        np.testing.assert_array_equal(a, b)
    other = task_of(num_envs=2, seed=8, pattern="mixed")
    assert not np.allclose(target_track(other, 2), tracks[0][0][:3])


def test_a_curriculum_changes_the_pattern_at_the_next_reset():
    task = task_of(num_envs=2, pattern="circle")
    task.reset()
    task.set_params({"pattern": "segment", "target_speed": 0.2})
    assert (task.pattern == PATTERN_IDS["circle"]).all()
    task.reset(np.array([1]))
    assert task.pattern.tolist() == [PATTERN_IDS["circle"], PATTERN_IDS["segment"]] and task.seg_speed[1] == 0.2
    with pytest.raises(ConfigError, match="env.robot"):
        task.set_params({"robot": "wheeled"})


# ---- rewards and success --------------------------------------------------------------------


@pytest.mark.parametrize(
    "growth, expected",
    [
        (-0.5, 17.0),
        (-0.08, 17.0),  # shrinks by a clear margin: the +17 plateau, met by the ramp at 0.08 m
        (-0.04, 16.0),
        (0.0, 15.0),
        (0.4, 5.0),  # the ramp 15 - 25 (d_new - d_old)
        (1.28, -17.0),
        (2.0, -17.0),  # grows: the -17 plateau, met by the ramp at 1.28 m
    ],
)
def test_distance_term_table(growth, expected):
    assert task_of().distance_reward(np.array([growth]))[0] == pytest.approx(expected)


@pytest.mark.parametrize(
    "gamma, expected",
    [
        (0.0, 17.0),
        (0.005, 17.0),  # gamma = 0 (within 0.01 rad)
        (0.5, 16 - 20.4 * 0.5),
        (-0.5, 16 - 20.4 * 0.5),
        (1.5, 16 - 20.4 * 1.5),  # the ramp
        (math.pi / 2 - 1e-9, 16 - 20.4 * math.pi / 2),
        (math.pi / 2 + 1e-9, -17.0),
        (-2.5, -17.0),
        (math.pi, -17.0),  # beyond pi/2
    ],
)
def test_heading_term_table(gamma, expected):
    assert task_of().heading_reward(np.array([gamma]))[0] == pytest.approx(expected)


def test_step_rewards_driving_at_a_still_target(pinned):
    task = task_of(pattern="csv", path_file=pinned(3.0, 0.0))
    task.reset()
    r = task.step(action(0.5, 0.0))  # 5 cm closer, heading straight at it
    assert r.info["distance"][0] == pytest.approx(2.95, abs=1e-3)
    assert r.info["reward/distance"][0] == pytest.approx(15 + 25 * 0.05, abs=0.03)
    assert r.info["reward/heading"][0] == 17.0 and r.info["reward/reach"][0] == 0.0
    assert r.info["reward/step"][0] == -34.0  # the default per-step cost
    assert r.reward[0] == pytest.approx(r.info["reward/distance"][0] + 17.0 - 34.0)
    side = task_of(pattern="csv", path_file=pinned(0.0, 3.0))  # 90 degrees to the left
    side.reset()
    r = side.step(action(0.0, 0.0))
    assert r.info["reward/distance"][0] == pytest.approx(15.0) and r.info["reward/heading"][0] == -17.0


def test_reaching_the_target_region_pays_400_and_ends_the_episode(pinned):
    task = task_of(pattern="csv", path_file=pinned(0.82, 0.0))
    task.reset()
    for k in range(1, 8):
        r = task.step(action(0.5, 0.0))
        assert r.terminated[0] == (k == 7)  # 0.82 - 0.05 k < 0.5 first at k = 7
    assert r.info["success"][0] and r.info["reward/reach"][0] == 400.0
    assert r.reward[0] == pytest.approx(400 + 17 + 16.25 - 34.0, abs=0.03)
    metrics = task.episode_metrics(r.info)
    assert metrics["success"][0] == 1.0 and metrics["final_distance_m"][0] == pytest.approx(0.47, abs=1e-3)


# ---- the waypoint file ------------------------------------------------------------------------


def test_waypoint_csv_interpolates_and_holds_the_last_point(tmp_path):
    path = write_csv(tmp_path, "t,x,y\n0,0,0\n2,4,2\n4,4,6\n")
    waypoints = load_waypoints(path)
    np.testing.assert_allclose(waypoints.at(np.array([1.0, 3.0, 4.0, 10.0])), [[2, 1], [4, 4], [4, 6], [4, 6]])
    task = task_of(num_envs=2, pattern="csv", path_file=path)
    track = target_track(task, 45)
    expected = waypoints.at(np.arange(46) * DT)
    np.testing.assert_allclose(track[:, 0], expected, atol=1e-5)
    np.testing.assert_allclose(track[:, 1], expected, atol=1e-5)


@pytest.mark.parametrize(
    "text, message",
    [
        (None, "existing CSV"),
        ("t,x,z\n0,0,0\n1,1,1\n", "header must be exactly t,x,y"),
        ("t,x,y,z\n0,0,0,0\n1,1,1,1\n", "header must be exactly t,x,y"),
        ("t,x,y\n0,0,0\n1,one,1\n", "'one' is not a number"),
        ("t,x,y\n0,0,0\n", "at least 2 waypoints"),
        ("t,x,y\n0,0,0\n1,1,1\n1,2,2\n", "strictly increasing"),
        ("t,x,y\n0,0,0\n2,1,1\n1,2,2\n", "strictly increasing"),
    ],
)
def test_waypoint_csv_errors_name_the_key(tmp_path, text, message):
    path = str(tmp_path / "missing.csv") if text is None else write_csv(tmp_path, text)
    with pytest.raises(ConfigError, match=message) as err:
        task_of(pattern="csv", path_file=path)
    assert err.value.key == "env.path_file" and str(err.value).startswith("env.path_file=")


@pytest.mark.parametrize(
    "params, key",
    [
        ({"robot": "tracked"}, "env.robot"),
        ({"pattern": "spiral"}, "env.pattern"),
        ({"pattern": "csv"}, "env.path_file"),
        ({"center_range": [5.0, 2.0]}, "env.center_range"),
        ({"reward": {"bonus": 1.0}}, "env.reward.bonus"),
    ],
)
def test_bad_params_stop_with_one_sentence(params, key):
    with pytest.raises(ConfigError) as err:
        task_of(**params)
    assert err.value.key == key


# ---- specs -------------------------------------------------------------------------------------


@pytest.mark.parametrize("robot", ["kinematic", "wheeled"])
def test_env_specs(robot):
    env = BatchedMujocoEnv(task_of(num_envs=4, robot=robot))
    check_env_specs(env)
    td = env.rollout(3)
    assert td["next", "observation"].shape == (4, 3, 15)
    ego = BatchedMujocoEnv(task_of(num_envs=4, robot=robot, observation="egocentric"))
    check_env_specs(ego)
    assert ego.rollout(3)["next", "observation"].shape == (4, 3, 9)
    assert set(td["next", "info"].keys()) >= {"reward", "success", "distance", "pattern"}


def test_egocentric_observation_sees_the_target_in_the_robots_frame():
    task = task_of(observation="egocentric", pattern="circle")
    obs = task.reset()[0]
    off = task.target[0]  # the robot is at the origin facing +x: robot frame = world frame
    assert obs[0] == pytest.approx(off[0] / 10.0, abs=1e-5) and obs[1] == pytest.approx(off[1] / 10.0, abs=1e-5)
    assert obs[2] == pytest.approx(np.hypot(*off) / 10.0, abs=1e-5)
    gamma = math.atan2(off[1], off[0])
    assert obs[3] == pytest.approx(math.sin(gamma), abs=1e-5) and obs[4] == pytest.approx(math.cos(gamma), abs=1e-5)
    moved = task.step(np.array([[-1.0, 0.0]])).obs[0]  # stand still: the target's own motion shows in 7:9
    assert np.hypot(moved[7], moved[8]) == pytest.approx(task.p.angle_step * task.p.circle_radius, rel=0.05)
