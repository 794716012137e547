"""The planar diff-drive base of envs_mjcf/turtlebot3_waffle.xml (joints x, y, yaw), as seen by a task.

The base's origin is the axle's midpoint; the tasks reason about the footprint's centre, where the
LiDAR sits, ``_lidar_offset`` metres along the heading from the axle (negative: behind it).
"""
from __future__ import annotations

import numpy as np


class PlanarBase:
    """Pose and velocity helpers for a MujocoTask whose first three joints are the planar base."""

    qpos: np.ndarray
    qvel: np.ndarray
    _lidar_offset: float

    def robot_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Footprint centre (n, 2) and heading (n,) in the world."""
        yaw = self.qpos[:, 2].copy()
        pos = self.qpos[:, :2] + self._lidar_offset * np.stack([np.cos(yaw), np.sin(yaw)], axis=1)
        return pos, yaw

    def set_robot_pose(self, ids: np.ndarray, pos: np.ndarray, heading: np.ndarray) -> None:
        """Put the footprint centre of sims ``ids`` at ``pos`` (m, 2) facing ``heading`` (m,)."""
        heading = np.asarray(heading, np.float64)
        self.qpos[ids, 0] = pos[:, 0] - self._lidar_offset * np.cos(heading)
        self.qpos[ids, 1] = pos[:, 1] - self._lidar_offset * np.sin(heading)
        self.qpos[ids, 2] = heading

    def robot_velocity(self) -> np.ndarray:
        """(n, 2): speed along the heading and yaw rate."""
        yaw = self.qpos[:, 2]
        v = self.qvel[:, 0] * np.cos(yaw) + self.qvel[:, 1] * np.sin(yaw)
        return np.stack([v, self.qvel[:, 2]], axis=1)
