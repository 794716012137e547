"""The LiDAR safety stop: it shortens only commands that would bring the footprint into what the scan
sees, keeps the robot off walls and obstacles whatever the policy asks, and is off by default."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_social_nav import AHEAD, step, task_of

from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.sim.safety_stop import SafetyStop, SafetyStopParams, axle_after

BEAMS = 360
ANGLES = np.arange(BEAMS) * 2 * np.pi / BEAMS
RADIUS, AXLE, DT, MARGIN = 0.21, 0.064, 0.2, 0.02
FIELD = RADIUS + AXLE + MARGIN  # the protective disc about the axle


def stop(margin=MARGIN):
    return SafetyStop(SafetyStopParams(enabled=True, margin=margin), ANGLES, RADIUS, AXLE, DT)


def scan_with(points: list[tuple[float, float]]) -> np.ndarray:
    """One scan (1, beams) whose only returns are the given (range, bearing in degrees) points."""
    scan = np.full((1, BEAMS), np.inf)
    for r, deg in points:
        scan[0, int(round(deg)) % BEAMS] = r
    return scan


STILL_V = np.zeros((1, 2))


def test_nothing_in_range_leaves_every_command_as_it_is():
    cmd = np.array([[0.26, 1.82]])
    assert np.array_equal(stop().cap(cmd, scan_with([]), STILL_V), cmd)


def test_a_wall_ahead_slows_the_robot_to_what_stops_it_in_time():
    s = stop()
    far = s.cap(np.array([[0.26, 0.0]]), scan_with([(1.0, 0)]), STILL_V)
    assert far[0, 0] == pytest.approx(0.26)  # 1 m ahead: a full step is safe
    wall = AXLE + FIELD + 0.06  # from the centre: 6 cm beyond the field's front
    near = s.cap(np.array([[0.26, 0.0]]), scan_with([(wall, 0)]), np.array([[0.26, 0.0]]))
    # at full speed 6 cm from the wall, braking alone travels 2.6 cm: the command is cut
    assert near[0, 0] < 0.26
    end_x, _ = axle_after(near[0, 0], 0.0, 0.26, 0.0, DT, 0.1, AXLE)
    assert wall - end_x >= FIELD - 1e-9 or near[0, 0] == 0.0


@pytest.mark.parametrize("turn", [1.82, -1.82])
@pytest.mark.parametrize("return_at", ["field_edge", "trap"])
def test_a_halted_robot_may_always_turn_in_place_either_way(turn, return_at):
    if return_at == "field_edge":  # the return where the field's edge meets the 60-degree beam, 1 mm out
        ax = math.cos(math.radians(60))
        point = (AXLE * ax + math.sqrt((AXLE * ax) ** 2 - AXLE**2 + FIELD**2) + 0.001, 60)
    else:  # measured in an evaluation: a field about the footprint's centre halted the robot 24.1 cm from
        # an obstacle at the front-left, and turning right swung the centre towards it, so it stayed to the end
        point = (0.241, 57)
    out = stop().cap(np.array([[0.26, turn]]), scan_with([point]), STILL_V)
    assert out[0, 0] == 0.0 and out[0, 1] == turn  # no closer ahead, but it turns as the policy asked


def test_a_robot_already_inside_the_margin_may_still_move_away():
    scan = scan_with([(RADIUS + 0.01, 180)])  # 1 cm behind
    out = stop().cap(np.array([[0.26, 0.0]]), scan, STILL_V)
    assert out[0, 0] == pytest.approx(0.26)  # driving ahead opens the gap


@pytest.mark.parametrize("enabled", [False, True])
def test_with_the_stop_no_policy_drives_into_walls_or_obstacles(enabled):
    task = make_task({"name": "social_nav", "num_people": 0, "safety_stop": {"enabled": enabled}}, num_envs=32, seed=0)
    task.reset()
    rng = np.random.default_rng(0)
    static_hits = stopped = 0
    for i in range(150):
        action = rng.uniform(-1, 1, (32, 2)) if i % 2 else np.tile([1.0, 0.3 * math.sin(i / 7)], (32, 1))
        r = task.step(action)
        static_hits += int((r.info["collision_wall"] | r.info["collision_obstacle"]).sum())
        stopped += int(task.stopped_steps.sum())
        if r.terminated.any() or r.truncated.any():
            task.reset(np.flatnonzero(r.terminated | r.truncated))
    if enabled:
        assert static_hits == 0 and stopped > 0
    else:
        assert static_hits > 10 and stopped == 0


def test_the_stop_lets_the_robot_drive_up_to_the_obstacle_and_no_further(corridor):
    task = task_of(layout_file=corridor, safety_stop={"enabled": True})
    task.reset()
    r = step(task, AHEAD, 60)
    assert not r.terminated[0]
    pos, _ = task.robot_pose()
    gap = 1.5 - 0.25 - pos[0, 0] - RADIUS  # the cylinder's surface ahead, less the footprint
    # the field reaches 2 axle offsets + margin beyond the footprint's front; braking stops it within 10 cm more
    assert 2 * AXLE + MARGIN <= gap < 2 * AXLE + MARGIN + 0.1


def test_each_shortened_step_costs_the_penalty_in_the_safety_term(corridor):
    free, stopped = (task_of(layout_file=corridor, safety_stop={"enabled": True, "penalty": -0.5}) for _ in range(2))
    for task in (free, stopped):
        task.reset()
    rw = free.rw
    r_free = step(free, np.array([[1.0, 0.0]]))  # 1 m from the cylinder: nothing to shorten
    assert free.stopped_steps[0] == 0
    stopped.set_robot_pose(np.array([0]), np.array([[1.5 - 0.25 - RADIUS - 0.02, 0.0]]), np.array([0.0]))
    stopped.scan[:], _ = stopped.lidar.scan(*stopped.robot_pose())  # the scan the stop reads
    r = step(stopped, AHEAD)
    assert stopped.stopped_steps[0] == 1 and not r.terminated[0]
    # 2 cm from the surface, inside the safety margin: the proximity penalty (at most rw["proximity"]) plus the stop's
    assert rw["proximity"] - 0.5 <= r.info["reward/safety"][0] < -0.5
    assert r_free.info["reward/safety"][0] == pytest.approx(0.0)


def test_a_negative_margin_is_one_sentence_naming_the_key():
    with pytest.raises(ConfigError, match=r"env\.safety_stop\.margin=-0\.1"):
        task_of(safety_stop={"enabled": True, "margin": -0.1})
    with pytest.raises(ConfigError, match=r"env\.safety_stop\.penalty=1"):
        task_of(safety_stop={"enabled": True, "penalty": 1})
    with pytest.raises(ConfigError, match=r"env\.safety_stop\.brake"):
        task_of(safety_stop={"brake": 1})
