"""A planar LiDAR fan cast in the MuJoCo scene with ``mujoco.batch.Batch.ray`` (all sims, one C call).

``Lidar.scan`` returns the raw hit distances (``inf`` for no hit within range) and
the geom hit by each beam; ``Lidar.observe`` turns a scan into what the policy
sees: ``policy_beams`` sectors, each the nearest return in it (min-pooling keeps
a thin obstacle that falls between the kept beams), clipped to the sensor's range
and divided by the maximum range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numba
import numpy as np

from torchrl_nav.errors import ConfigError
from torchrl_nav.schema import Choice, Int, Key, positive


@dataclass
class LidarParams:
    beams: int = 360  # beams cast per scan (Turtlebot3 LDS-01: 360, one per degree)
    range_min: float = 0.12  # m, returns nearer than this read as range_min
    range_max: float = 3.5  # m, beyond this nothing is seen
    fov: float = 2 * np.pi  # rad, centred on the heading (the maze's forward fan uses less)
    policy_beams: int = 40  # sectors the policy sees (min over each sector's beams)
    scale: str = "log"  # what the policy sees of a range d: log (log(d / range_min) / log(max / min),
    # fine near obstacles where it matters) or linear (d / range_max)
    limits: ClassVar[dict[str, Key]] = {
        "beams": Int(ge=1),
        "policy_beams": Int(ge=1),
        "scale": Choice("log", "linear"),
        **positive("range_min", "range_max", "fov"),
    }


@numba.njit(cache=True)
def _beams(origin, heading, cos, sin, pnt, vec):
    """Ray origins and world directions: the fan's unit vectors rotated by each heading."""
    for i in range(origin.shape[0]):
        c, s = math.cos(heading[i]), math.sin(heading[i])
        for b in range(cos.shape[0]):
            pnt[i, b, 0] = origin[i, 0]
            pnt[i, b, 1] = origin[i, 1]
            vec[i, b, 0] = c * cos[b] - s * sin[b]
            vec[i, b, 1] = s * cos[b] + c * sin[b]


@numba.njit(cache=True)
def _out_of_range(dist, geom, range_max):
    """Misses (-1) and returns beyond range_max become inf / geom -1, in place."""
    for i in range(dist.shape[0]):
        for b in range(dist.shape[1]):
            if dist[i, b] < 0 or dist[i, b] > range_max:
                dist[i, b] = np.inf
                geom[i, b] = -1


def scale_ranges(d, range_min: float, range_max: float, log: bool):
    """Ranges in [range_min, range_max] -> [0, 1] (log: equal steps per factor of distance)."""
    if log:
        return np.log(d / range_min) / math.log(range_max / range_min)
    return d / range_max


class Lidar:
    def __init__(
        self,
        params: LidarParams,
        batch,
        site_height: float,
        geomgroup: np.ndarray,
        exclude_body: int,
        key: str = "env.lidar",
    ):
        if params.beams < 1 or params.policy_beams < 1 or params.beams % params.policy_beams:
            raise ConfigError(
                f"{key}.policy_beams", params.policy_beams, f"it must be >= 1 and divide {key}.beams = {params.beams}"
            )
        if not 0 < params.range_min < params.range_max:
            raise ConfigError(f"{key}.range_max", params.range_max, "it must exceed range_min > 0")
        if params.scale not in ("log", "linear"):
            raise ConfigError(f"{key}.scale", params.scale, "choose log or linear")
        self.p = params
        self.batch = batch
        self.height = site_height
        self.geomgroup = geomgroup
        self.exclude = exclude_body
        full = params.fov >= 2 * np.pi - 1e-9
        # a full circle has no end beam (and its first sector is centred on the heading);
        # a fan includes both edges
        per_sector = params.beams // params.policy_beams
        self.angles = (
            (np.arange(params.beams) - (per_sector - 1) / 2) * (2 * np.pi / params.beams)
            if full
            else np.linspace(-params.fov / 2, params.fov / 2, params.beams)
        )
        self._cos, self._sin = np.cos(self.angles), np.sin(self.angles)
        self._pnt = np.zeros((batch.nsim, params.beams, 3))
        self._pnt[:, :, 2] = site_height
        self._vec = np.zeros((batch.nsim, params.beams, 3))

    def scan(self, origin: np.ndarray, heading: np.ndarray, ids: np.ndarray | None = None):
        """origin (m, 2) and heading (m,) in the world for sims ``ids`` (all if None); returns
        distances (m, beams) with inf for no return within range_max, and the geom ids hit (-1 for none)."""
        m = len(origin)
        pnt, vec = self._pnt[:m], self._vec[:m]
        _beams(
            np.ascontiguousarray(origin, np.float64),
            np.ascontiguousarray(heading, np.float64),
            self._cos,
            self._sin,
            pnt,
            vec,
        )
        dist, geom = self.batch.ray(pnt, vec, geomgroup=self.geomgroup, bodyexclude=self.exclude, ids=ids)
        _out_of_range(dist, geom, self.p.range_max)
        return dist, geom

    def scan_geometry(self) -> dict:
        """The beams' bearings as a LaserScan states them: angle_min and angle_increment (rad; a lone beam's
        increment is the whole fov)."""
        step = float(self.angles[1] - self.angles[0]) if self.p.beams > 1 else float(self.p.fov)
        return {"angle_min": float(self.angles[0]), "angle_increment": step}

    def interface(self) -> dict:
        """How a robot's scan becomes the policy's sectors (policy.json; torchrl_nav.deploy.lidar applies it):
        each sector covers [low, high) of bearing from the heading (rad, counter-clockwise), the beams cast
        here lie inside, and a sector reads the nearest return among the beams that fall in it."""
        per = self.p.beams // self.p.policy_beams
        step = self.scan_geometry()["angle_increment"]
        first, last = self.angles[::per], self.angles[per - 1 :: per]
        return {
            "sectors": self.p.policy_beams,
            "sector_low_rad": (first - step / 2).tolist(),
            "sector_high_rad": (last + step / 2).tolist(),
            "range_min": self.p.range_min,
            "range_max": self.p.range_max,
            "scale": self.p.scale,
            "trained_beams": self.p.beams,
            "fov_rad": float(self.p.fov),
        }

    def field(self) -> dict:
        """The sectors as one field of policy.json's observation."""
        if self.p.scale == "log":
            scaling = "log(clip(d, range_min, range_max) / range_min) / log(range_max / range_min)"
        else:
            scaling = "clip(d, range_min, range_max) / range_max"
        return {
            "name": "lidar_sectors",
            "size": self.p.policy_beams,
            "unit": "m before scaling",
            "scaling": f"{scaling}; d is the nearest return in the sector (none: range_max)",
        }

    def observe(self, dist: np.ndarray) -> np.ndarray:
        """(n, policy_beams) in [0, 1]: each sector's nearest return, scaled by ``scale``."""
        sectors = dist.reshape(dist.shape[0], self.p.policy_beams, -1).min(axis=2)
        return scale_ranges(
            np.clip(sectors, self.p.range_min, self.p.range_max),
            self.p.range_min,
            self.p.range_max,
            self.p.scale == "log",
        )
