"""The planar diff-drive base of envs_mjcf/turtlebot3_waffle.xml (joints x, y, yaw), as seen by a task.

The base's origin is the axle's midpoint; the tasks reason about the footprint's centre, where the
LiDAR sits, ``_lidar_offset`` metres along the heading from the axle (negative: behind it).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np


class UnicycleCommands:
    """Actions in [-1, 1] as diff-drive (v, w) commands, for tasks whose params have max_linear,
    max_angular and reverse (v covers [0, max_linear] unless reverse)."""

    p: Any  # the task's parameter dataclass

    def commands(self, action: np.ndarray) -> np.ndarray:
        """(n, 2) actions in [-1, 1] -> (v, w) in m/s and rad/s."""
        v = action[:, 0] if self.p.reverse else (action[:, 0] + 1.0) / 2.0
        return np.stack([v * self.p.max_linear, action[:, 1] * self.p.max_angular], axis=1)

    def actions(self, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        """(v, w) in m/s and rad/s, any leading shape -> actions in [-1, 1] (..., 2): the inverse of ``commands``."""
        a0 = v / self.p.max_linear if self.p.reverse else 2.0 * v / self.p.max_linear - 1.0
        return np.clip(np.stack([a0, w / self.p.max_angular], -1), -1.0, 1.0)

    def command_layout(self) -> dict:
        """What ``commands`` does, as data (policy.json; torchrl_nav.deploy.Policy.command applies it)."""
        return {
            "command": "unicycle",
            "command_names": ["v_m_per_s", "w_rad_per_s"],
            "max_linear": float(self.p.max_linear),
            "max_angular": float(self.p.max_angular),
            "reverse": bool(self.p.reverse),
            "mapping": ("v = a0 * max_linear" if self.p.reverse else "v = (a0 + 1) / 2 * max_linear")
            + ", w = a1 * max_angular (w > 0 turns left), held for one control period",
        }


class PlanarBase(UnicycleCommands):
    """Pose, velocity and drive helpers for a MujocoTask whose first three joints are the planar base
    and whose actuators are its forward, lateral (no-slip) and turn servos."""

    # what the MujocoTask beside this mixin provides (annotations only: nothing here shadows the task)
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    frame_skip: int
    physics_step: Callable[[int], None]
    _lidar_offset: float

    def drive(self, action: np.ndarray) -> None:
        """Command (v, w) from ``action`` and advance the physics by one control step."""
        cmd = self.commands(action)
        self.ctrl[:, 0] = cmd[:, 0]
        self.ctrl[:, 1] = 0.0
        self.ctrl[:, 2] = cmd[:, 1]
        self.physics_step(self.frame_skip)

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
