"""target_follow's obstacle family (env.obstacles): where the obstacles stand, the collision rule, the LiDAR
observation, the config refusals, and the deploy adapter's scan against the task's observation."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from omegaconf import OmegaConf

from torchrl_nav.deploy import TargetFollowAdapter
from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.paths import CONF_DIR
from torchrl_nav.tasks.target_follow.obstacles import PARKED, obstacle_gaps, place_obstacles


def env_cfg(**overrides):
    base = OmegaConf.load(CONF_DIR / "env" / "target_follow.yaml")
    return OmegaConf.merge(base, {"pattern": "spline", "obstacles": 4, "observation": "egocentric_lidar", **overrides})


def test_an_obstacle_stands_between_the_start_and_the_path_its_gap_from_the_path():
    points = np.array([[[4.0, 0.0], [0.0, 3.0], [0.5, 0.0]]])
    gap = np.array([[0.5, 1.0, 0.2]])
    centres = place_obstacles(points, np.zeros((1, 2)), radius=0.4, gap=gap, start_clearance=0.6)
    np.testing.assert_allclose(centres[0, 0], [4.0 - 0.9, 0.0])  # edge 0.5 m from the path, towards the start
    np.testing.assert_allclose(centres[0, 1], [0.0, 3.0 - 1.4])
    assert centres[0, 2, 0] >= PARKED  # it would stand on the start: parked instead


def test_no_episode_starts_in_an_obstacle_and_the_lidar_sees_them():
    task = make_task(env_cfg(robot="wheeled"), 32, 0, nthread=1)
    obs = task.reset()
    pos, _ = task.robot_pose()
    assert (obstacle_gaps(task.obstacle_center, pos, task.p.obstacle_radius) > task.p.robot_radius + 0.4).all()
    placed = task.obstacle_center[..., 0] < PARKED
    assert placed.mean() > 0.5  # most of them stand in the room
    assert obs.shape == (32, 9 + task.lidar_params.policy_beams)
    near = (np.linalg.norm(task.obstacle_center, axis=-1) - task.p.obstacle_radius).min(axis=1)
    seen = near < task.lidar_params.range_max - 0.1
    assert (task.scan[seen].min(axis=1) < task.lidar_params.range_max).all()  # an obstacle in range is seen
    np.testing.assert_allclose(task.scan[seen].min(axis=1), near[seen], atol=0.02)  # at its edge's distance
    second = make_task(env_cfg(robot="wheeled"), 32, 0, nthread=1)
    second.reset()
    np.testing.assert_array_equal(second.obstacle_center, task.obstacle_center)  # same seed, same rooms


@pytest.mark.parametrize("robot", ["kinematic", "wheeled"])
def test_driving_into_an_obstacle_ends_the_episode_as_a_failed_collision(robot):
    task = make_task(env_cfg(robot=robot, end_on_reach=False), 2, 0, nthread=1)
    task.reset()
    ids = np.arange(2)
    task.obstacle_center[:] = PARKED
    task.obstacle_center[0, 0] = [1.2, 0.0]  # dead ahead of env 0's robot
    task.mocap_pos[ids[:, None], task._obstacle_mocap[None, :], :2] = task.obstacle_center
    ahead = np.array([[1.0, 0.0], [1.0, 0.0]])
    steps = 0
    while steps < 40:
        out = task.step(ahead)
        steps += 1
        if out.terminated[0]:
            break
    assert out.terminated[0] and out.info["collision"][0] and not out.info["success"][0]
    assert not out.info["collision"][1] and not out.terminated[1]
    travelled = (1.2 - 0.4 - task.p.robot_radius) / task.p.max_linear
    assert abs(steps * task.dt - travelled) < 0.4  # when the footprint meets the obstacle's edge


def test_obstacles_need_a_path_known_ahead_and_a_lidar_needs_its_observation():
    with pytest.raises(ConfigError, match="env.obstacles"):
        make_task(env_cfg(pattern="evasive"), 1, 0)
    with pytest.raises(ConfigError, match="env.lidar"):
        make_task(env_cfg(observation="egocentric", lidar={"beams": 90, "policy_beams": 18}), 1, 0)
    with pytest.raises(ConfigError, match="env.lidar.bogus"):
        make_task(env_cfg(lidar={"bogus": 1}), 1, 0)


def test_the_deploy_adapter_with_a_scan_builds_the_task_observation():
    task = make_task(env_cfg(robot="wheeled"), 6, 3, nthread=1)
    obs = task.reset()
    interface = task.policy_interface()
    adapter = TargetFollowAdapter(SimpleNamespace(spec=interface, task="target_follow"))
    rng = np.random.default_rng(0)
    for _ in range(20):
        got = np.stack([adapter.observation(**s) for s in task.robot_sensors()])
        np.testing.assert_allclose(got, obs, atol=1e-6, rtol=0)
        obs = task.step(rng.uniform(-1, 1, (6, 2))).obs
    with pytest.raises(ValueError, match="LiDAR"):
        adapter.observation((1.0, 0.0), (0.0, 0.0), (0.0, 0.0))
