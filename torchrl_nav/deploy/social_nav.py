"""social_nav's observation from what a robot has: a laser scan, odometry, the goal and tracked people.

Every position is in the LiDAR's frame (x ahead, y left; the footprint centre the policy was trained
around), every velocity over the ground expressed in that frame.  The arithmetic is the task's own
(torchrl_nav/tasks/social_nav/rules.py ``observe_rows``); tests/test_deploy.py checks the two agree.
"""

from __future__ import annotations

import math

import numpy as np

from torchrl_nav.deploy.lidar import ScanSectors
from torchrl_nav.deploy.policy import Policy, adapter_settings


class SocialNavAdapter:
    def __init__(self, policy: Policy):
        params = adapter_settings(policy, "social_nav")
        self.policy = policy
        self.p = params
        self.sectors = ScanSectors(params["lidar"])

    def observation(
        self,
        ranges,
        angle_min: float,
        angle_increment: float,
        velocity,
        goal,
        people=None,
        people_velocity=None,
        range_min: float = 0.0,
        range_max: float = math.inf,
    ) -> np.ndarray:
        """The policy's observation.  ``velocity``: odometry (v m/s, w rad/s); ``goal``: (x, y) m;
        ``people``: (n, 2) m and ``people_velocity``: (n, 2) m/s of the tracked people (any n, none: empty)."""
        p = self.p
        v, w = (float(x) for x in velocity)
        gx, gy = (float(x) for x in goal)
        bearing = math.atan2(gy, gx)
        head = [v / p["max_linear"], w / p["max_angular"], math.hypot(gx, gy) / p["goal_scale_m"]]
        head += [math.sin(bearing), math.cos(bearing)]
        k = p["people_slots"]
        slots = np.zeros((k, 5))
        if people is not None and len(people):
            pos = np.asarray(people, np.float64).reshape(-1, 2)
            vel = np.asarray(people_velocity, np.float64).reshape(-1, 2)
            nearest = np.argsort(np.hypot(pos[:, 0], pos[:, 1]), kind="stable")[:k]
            slots[: len(nearest), :2] = pos[nearest] / p["people_scale_m"]
            slots[: len(nearest), 2:4] = vel[nearest]
            slots[: len(nearest), 4] = 1.0
        scan = self.sectors.observe(ranges, angle_min, angle_increment, range_min, range_max)
        return np.concatenate([scan, head, slots.ravel()]).astype(np.float32)

    def act(self, *args, **kwargs) -> np.ndarray:
        """(v m/s, w rad/s) for the robot's velocity controller, held for one control period."""
        return self.policy.command(self.policy.act(self.observation(*args, **kwargs)))
