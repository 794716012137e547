"""The path distance field (sim/path_distance.py) and social_nav's progress reward counted along it:
the field is the straight distance in the open, the way round a wall behind it, and a progress reward on
it pays a robot less for driving at the wall between it and its goal than the straight distance does."""

from __future__ import annotations

import math

import numpy as np
import pytest
from omegaconf import OmegaConf

from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.sim.geometry2d import Shapes
from torchrl_nav.sim.path_distance import PathDistance

ENV = OmegaConf.load("conf/env/social_nav.yaml")
DOORWAY = OmegaConf.merge(ENV, {"layout_file": "scenarios/social_nav/doorway.yaml", "num_people": 0})


def _wall(x: float, y0: float, y1: float) -> Shapes:
    """One thin box wall along x = const from y0 to y1, for one env."""
    return Shapes(
        center=np.array([[[x, (y0 + y1) / 2]]]),
        yaw=np.zeros((1, 1)),
        half=np.array([[0.05, (y1 - y0) / 2]]),
        radius=np.zeros(1),
        is_box=np.ones(1, bool),
    )


def test_in_the_open_the_path_distance_is_the_straight_distance():
    field = PathDistance(np.array([3.0, 3.0]), 1, 0.1, 0.2, 0.3)
    field.compute(np.array([0]), _wall(10.0, 0.0, 1.0), np.array([[2.0, 1.0]]))  # the wall is outside the room
    points = np.array([[-2.5, -2.0], [0.0, 0.0], [1.0, 2.5], [2.0, -2.0], [-1.3, 0.7]])
    path = np.array([field.at(np.array([0]), p[None])[0] for p in points])
    straight = np.linalg.norm(points - [2.0, 1.0], axis=1)
    assert np.all(path >= straight - 0.02) and np.all(path <= straight * 1.03 + 0.02)


def test_behind_a_wall_the_path_distance_goes_round_it():
    # a wall at x = 0 from y = -3 to y = 1: the way from (-1, 0) to (1, 0) passes above y = 1 + clearance
    field = PathDistance(np.array([3.0, 3.0]), 1, 0.05, 0.2, 0.3)
    field.compute(np.array([0]), _wall(0.0, -3.0, 1.0), np.array([[1.0, 0.0]]))
    corner = np.array([0.0, 1.05 + 0.2])  # the wall's end plus the clearance the centre needs
    around = np.linalg.norm(corner - [-1.0, 0.0]) + np.linalg.norm([1.0, 0.0] - corner)
    path = field.at(np.array([0]), np.array([[-1.0, 0.0]]))[0]
    assert 2.0 + 0.5 < path and abs(path - around) < 0.1
    inside = field.at(np.array([0]), np.array([[0.0, -1.0]]))[0]
    assert math.isinf(inside)  # the wall itself: no path


def test_progress_along_the_path_pays_less_for_driving_at_the_wall_between_robot_and_goal():
    """In the doorway, a robot driving straight at its goal behind the wall earns the straight distance it
    gains; along the path, part of that drive is no progress (the door is elsewhere)."""
    returns = {}
    for mode in ("straight", "path"):
        cfg = OmegaConf.merge(
            DOORWAY,
            {
                "progress_distance": mode,
                "reward_terms": {"safety": False, "social": False, "efficiency": True},
                "reward": {"time": 0.0, "goal": 0.0},
            },
        )
        task = make_task(cfg, 32, 0, nthread=1)
        task.reset()
        pos, yaw = task.robot_pose()
        to_goal = task.goal - pos
        # the cases whose straight line crosses the wall (|y| > 0.5 where it meets x = 0) and which face the goal
        y_at_wall = pos[:, 1] + to_goal[:, 1] * (0.0 - pos[:, 0]) / to_goal[:, 0]
        blocked = np.abs(y_at_wall) > 1.0
        total = np.zeros(32)
        for _ in range(40):  # 8 s: at most 2.1 m, the robot reaches the wall's side of its room or stops at it
            pos, yaw = task.robot_pose()
            bearing = np.arctan2(*(task.goal - pos)[:, ::-1].T) - yaw
            turn = np.clip(np.arctan2(np.sin(bearing), np.cos(bearing)) * 2, -1, 1)
            r = task.step(np.stack([np.ones(32), turn], 1))
            total += r.reward
        returns[mode] = total[blocked]
    assert len(returns["path"]) >= 3
    assert np.all(returns["straight"] > 0)
    assert np.all(returns["path"] < returns["straight"] - 1.5)  # >= 0.15 m of the drive is not progress


def test_an_unknown_progress_distance_is_named():
    with pytest.raises(ConfigError) as err:
        make_task(OmegaConf.merge(ENV, {"progress_distance": "geodesic"}), 1, 0, nthread=1)
    assert err.value.key == "env.progress_distance"


def test_the_observed_path_leads_through_the_door_and_in_the_open_to_the_goal():
    """env.goal_observation=path: the observed goal bearing is the way the path leaves the robot (towards the
    door when the wall blocks the line to the goal) and the observed distance the path's length."""
    sectors = int(ENV.lidar.policy_beams)
    for layout, blocked_only in (("scenarios/social_nav/doorway.yaml", True), (None, False)):
        cfg = OmegaConf.merge(ENV, {"goal_observation": "path", "num_people": 0})
        if layout:
            cfg = OmegaConf.merge(cfg, {"layout_file": layout})
        cfg = OmegaConf.merge(cfg, {"obstacles": []}) if not layout else cfg
        task = make_task(cfg, 32, 0, nthread=1)
        obs = task.reset()
        pos, yaw = task.robot_pose()
        bearing = np.arctan2(obs[:, sectors + 3], obs[:, sectors + 4]) + yaw
        straight = np.arctan2((task.goal - pos)[:, 1], (task.goal - pos)[:, 0])
        distance = obs[:, sectors + 2] * task._diag
        line = np.linalg.norm(task.goal - pos, axis=1)
        off = np.abs(np.angle(np.exp(1j * (bearing - straight))))
        if blocked_only:  # where the line to the goal meets the wall (x = 0) and where the observed bearing does
            y_line = pos[:, 1] - (task.goal - pos)[:, 1] * pos[:, 0] / (task.goal - pos)[:, 0]
            y_path = pos[:, 1] - np.tan(bearing) * pos[:, 0]
            blocked = np.abs(y_line) > 0.7  # the door spans |y| < 0.5
            assert blocked.sum() >= 5
            # the observed way is turned from the line towards the door, and leads to it within the grid's
            # resolution of directions (a 16-direction field: about 0.3 m here, 3 m from the wall)
            assert np.all(np.abs(y_path[blocked]) < np.abs(y_line[blocked]) - 0.1)
            assert np.all(np.abs(y_path[blocked]) < 0.8)
            assert np.all(distance[blocked] > line[blocked] + 0.05)
        else:  # an empty room: the path is the line
            assert np.all(off < 0.15) and np.allclose(distance, line, rtol=0.04, atol=0.05)


def test_a_tournament_refuses_a_policy_that_observes_the_path_in_an_env_that_does_not():
    from torchrl_nav.evaluation.tournament import check_same_observation

    path_run = OmegaConf.merge(ENV, {"goal_observation": "path"})
    with pytest.raises(ConfigError) as err:
        check_same_observation("outputs/a_run", path_run, ENV)
    assert err.value.key == "tournament.policies" and "env.goal_observation=path" in str(err.value)
    check_same_observation("outputs/a_run", path_run, path_run)  # the same meaning: accepted
    old_run = OmegaConf.create({k: v for k, v in ENV.items() if k != "goal_observation"})
    check_same_observation("outputs/old_run", old_run, ENV)  # a run from before the key: the default
