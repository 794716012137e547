"""A robot's laser scan (ROS LaserScan-like: ranges, angle_min, angle_increment, range limits; any beam count)
pooled into the sectors a policy was trained on, exactly as torchrl_nav/sim/lidar.py's ``Lidar.observe`` pools
the simulated fan: each sector reads the nearest return among the beams whose bearing falls in its
[low, high) (policy.json's ``adapter.lidar``), clipped to [range_min, range_max] and scaled.

A beam reads "no return" when its range is not finite, not positive (many drivers write 0 for no echo) or
beyond the scanner's own range_max; a sector no beam falls in (a scanner sparser than the sectors) reads
the beam nearest its centre.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


class ScanSectors:
    """The sector pooling of one policy (``lidar``: policy.json's ``adapter.lidar``)."""

    def __init__(self, lidar: dict):
        self.low = np.asarray(lidar["sector_low_rad"], np.float64)
        self.high = np.asarray(lidar["sector_high_rad"], np.float64)
        self.range_min = float(lidar["range_min"])
        self.range_max = float(lidar["range_max"])
        self.log = lidar["scale"] == "log"
        self._members: dict[tuple, np.ndarray] = {}

    @property
    def count(self) -> int:
        return len(self.low)

    def members(self, beams: int, angle_min: float, angle_increment: float) -> np.ndarray:
        """(sectors, beams) bool: which beams each sector pools (cached per scan geometry)."""
        key = (beams, float(angle_min), float(angle_increment))
        if key not in self._members:
            angles = angle_min + angle_increment * np.arange(beams)
            offset = np.mod(angles[None, :] - self.low[:, None], TWO_PI)
            inside = offset < (self.high - self.low)[:, None]
            centre = (self.low + self.high) / 2.0
            gap = np.abs(np.mod(angles[None, :] - centre[:, None] + math.pi, TWO_PI) - math.pi)
            empty = ~inside.any(axis=1)
            inside[empty, gap[empty].argmin(axis=1)] = True
            self._members[key] = inside
        return self._members[key]

    def ranges(
        self,
        ranges,
        angle_min: float,
        angle_increment: float,
        range_min: float = 0.0,
        range_max: float = math.inf,
    ) -> np.ndarray:
        """(sectors,) metres: each sector's nearest return, clipped to the policy's [range_min, range_max].
        ``range_min`` is the scanner's and is taken for a LaserScan's sake only: a return nearer than it is
        still an obstacle there (it reads as the policy's range_min)."""
        r = np.asarray(ranges, np.float64).ravel()
        bad = ~np.isfinite(r) | (r <= 0.0) | (r > range_max)
        r = np.where(bad, math.inf, r)
        inside = self.members(len(r), angle_min, angle_increment)
        nearest = np.where(inside, r[None, :], math.inf).min(axis=1)
        return np.clip(nearest, self.range_min, self.range_max)

    def observe(self, ranges, angle_min: float, angle_increment: float, range_min=0.0, range_max=math.inf):
        """(sectors,) in [0, 1]: the sectors as the policy sees them (log or linear scale)."""
        d = self.ranges(ranges, angle_min, angle_increment, range_min, range_max)
        if self.log:
            return np.log(d / self.range_min) / math.log(self.range_max / self.range_min)
        return d / self.range_max
