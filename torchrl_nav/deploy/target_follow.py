"""target_follow's egocentric observation from what a robot has: the target's position and velocity in
the robot's frame (a tracker's output) and odometry.  The arithmetic is the task's own
(``TargetFollowTask._observe_egocentric``); tests/test_deploy.py checks the two agree."""

from __future__ import annotations

import math

import numpy as np

from torchrl_nav.deploy.lidar import ScanSectors
from torchrl_nav.deploy.policy import Policy, adapter_settings


class TargetFollowAdapter:
    def __init__(self, policy: Policy):
        params = adapter_settings(policy, "target_follow")
        self.policy = policy
        self.p = params
        self.sectors = ScanSectors(params["lidar"]) if "lidar" in params else None

    def observation(
        self,
        target,
        target_velocity,
        velocity,
        ranges=None,
        angle_min: float = 0.0,
        angle_increment: float = 0.0,
        range_min: float = 0.0,
        range_max: float = math.inf,
    ) -> np.ndarray:
        """``target``: (x, y) m in the robot's frame (x ahead, y left); ``target_velocity``: the target's own
        velocity over the ground (m/s) in that frame; ``velocity``: odometry (v m/s, w rad/s); a policy
        trained with a LiDAR (observation=egocentric_lidar) also takes a scan, as SocialNavAdapter does."""
        p, far = self.p, self.p["target_scale_m"]
        x, y = (float(c) for c in target)
        bearing = math.atan2(y, x)
        v, w = (float(c) for c in velocity)
        vx, vy = (float(c) for c in target_velocity)
        values = [x / far, y / far, math.hypot(x, y) / far, math.sin(bearing), math.cos(bearing)]
        values += [v / p["max_linear"], w / p["max_angular"], vx, vy]
        if self.sectors is None:
            return np.asarray(values, np.float32)
        if ranges is None:
            raise ValueError("this policy was trained with a LiDAR: pass the scan (ranges, angle_min, angle_increment)")
        scan = self.sectors.observe(ranges, angle_min, angle_increment, range_min, range_max)
        return np.concatenate([values, scan]).astype(np.float32)

    def act(self, *args, **kwargs) -> np.ndarray:
        """(v m/s, w rad/s) for the robot's velocity controller, held for one control period."""
        return self.policy.command(self.policy.act(self.observation(*args, **kwargs)))
