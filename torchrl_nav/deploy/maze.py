"""maze's observation from what a robot has: its forward laser fan and odometry.  The observation holds
the change of (v, w) over one control period, so the adapter remembers the last odometry: call
``reset()`` when an episode starts (the task starts each episode at rest).  The arithmetic is the task's
own (``MazeTask._observe``); tests/test_deploy.py checks the two agree."""

from __future__ import annotations

import math

import numpy as np

from torchrl_nav.deploy.lidar import ScanSectors
from torchrl_nav.deploy.policy import Policy, adapter_settings


class MazeAdapter:
    def __init__(self, policy: Policy):
        params = adapter_settings(policy, "maze")
        self.policy = policy
        self.p = params
        self.sectors = ScanSectors(params["lidar"])
        self.reset()

    def reset(self, velocity=(0.0, 0.0)) -> None:
        self.previous = tuple(float(c) for c in velocity)

    def observation(self, ranges, angle_min, angle_increment, velocity, range_min=0.0, range_max=math.inf):
        """``velocity``: odometry (v m/s, w rad/s), read once per control period."""
        v = float(velocity[0]) / self.p["max_linear"]
        w = float(velocity[1]) / self.p["max_angular"]
        dv = (float(velocity[0]) - self.previous[0]) / self.p["max_linear"]
        dw = (float(velocity[1]) - self.previous[1]) / self.p["max_angular"]
        self.previous = (float(velocity[0]), float(velocity[1]))
        scan = self.sectors.observe(ranges, angle_min, angle_increment, range_min, range_max)
        feats = [v, w, math.sin(v), math.cos(v), math.sin(w), math.cos(w), dv, dw]
        return np.concatenate([scan, feats]).astype(np.float32)

    def act(self, *args, **kwargs) -> np.ndarray:
        """(v m/s, w rad/s) for the robot's velocity controller, held for one control period."""
        return self.policy.command(self.policy.act(self.observation(*args, **kwargs)))
