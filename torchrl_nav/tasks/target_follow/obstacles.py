"""Static round obstacles for target_follow (``env.obstacles`` > 0): the target walks behind them.

They are built into the robot's MJCF as mocap cylinders in their own geom group, which the LiDAR sees
and nothing touches physically (touching one ends the episode as a collision: the same rule for the
kinematic and the wheeled robot).  Each episode places them where the target will pass behind them:
at a random moment of the target's path, an obstacle stands between that point and the robot's start,
``obstacle_gap`` beyond the obstacle's edge; one that would stand within ``start_clearance`` of the
start is parked far away instead (fewer obstacles that episode, never one on the robot).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

OBSTACLE_GROUP = 4  # the LiDAR's geom group: obstacles only (the floor, the robot and the target are not in it)
PARKED = 100.0  # m: where an unused obstacle waits, far beyond the LiDAR's range
LIDAR_HEIGHT = 0.2  # m above the floor: above the chassis of either robot, below the obstacles' top
OBSTACLE_HEIGHT = 0.5  # m


def with_obstacles(path: Path, count: int, radius: float) -> mujoco.MjModel:
    """The robot's MJCF with ``count`` obstacle cylinders of ``radius`` (parked) and a ``lidar`` site on the robot."""
    spec = mujoco.MjSpec.from_file(str(path))
    for k in range(count):
        body = spec.worldbody.add_body(name=f"obstacle_{k}", mocap=True, pos=[PARKED + 2 * k, PARKED, 0.0])
        body.add_geom(
            name=f"obstacle_{k}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[radius, OBSTACLE_HEIGHT / 2, 0.0],
            pos=[0.0, 0.0, OBSTACLE_HEIGHT / 2],
            contype=0,
            conaffinity=0,
            group=OBSTACLE_GROUP,
            rgba=[0.45, 0.45, 0.5, 1.0],
        )
    spec.body("robot").add_site(name="lidar", pos=[0.0, 0.0, LIDAR_HEIGHT])
    return spec.compile()


def place_obstacles(
    path_points: np.ndarray, start: np.ndarray, radius: float, gap: np.ndarray, start_clearance: float
) -> np.ndarray:
    """(m, k, 2) obstacle centres: ``path_points`` (m, k, 2) are where the target will be, ``gap`` (m, k) m
    between each point and its obstacle's edge, on the side of ``start`` (m, 2)."""
    towards = start[:, None, :] - path_points
    length = np.maximum(np.linalg.norm(towards, axis=-1, keepdims=True), 1e-9)
    centres = path_points + towards / length * (radius + gap)[..., None]
    near_start = np.linalg.norm(centres - start[:, None, :], axis=-1) < radius + start_clearance
    behind_start = length[..., 0] < radius + gap + start_clearance  # the point itself is at the start
    parked = near_start | behind_start
    slots = np.arange(path_points.shape[1])
    park = np.stack([PARKED + 2.0 * slots, np.full(len(slots), PARKED)], -1)
    return np.where(parked[..., None], park[None], centres)


def obstacle_gaps(centres: np.ndarray, points: np.ndarray, radius: float) -> np.ndarray:
    """(m,) the smallest distance from each ``points`` (m, 2) to an obstacle's edge (negative: inside one)."""
    return (np.linalg.norm(centres - points[:, None, :], axis=-1) - radius).min(axis=1)
