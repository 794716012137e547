"""A LiDAR safety stop for a round diff-drive robot: each (v, w) command is shortened, if needed,
so that neither this control step nor braking after it carries the footprint into what the last
scan saw.

Real mobile bases ship this as a protective field around the robot; with it in the loop the policy
still chooses every command, and a command the stop shortens shows up as less progress, which the
policy learns from; ``penalty`` adds a cost per shortened step, as shielded RL penalises the actions its
shield replaces (Alshiekh et al. 2018), so the policy also learns not to lean on the stop.

Motion model, in the robot's frame at the footprint centre (where the LiDAR sits): the servos are
first order with time constant tau (``response_time``; envs_mjcf/turtlebot3_waffle.xml sets kv
for 0.1 s), so commanding v for one step dt from speed v0, then 0, travels d = v dt + v0 tau in
all, and likewise turns dtheta = w dt + w0 tau.  The axle is ``axle_offset`` ahead of the centre,
so turning swings the centre sideways: after (d, dtheta) it sits at
    s = d (cos dtheta/2, sin dtheta/2) + a (1 - cos dtheta, -sin dtheta).
A command is safe when the footprint plus ``margin`` at s clears every scan point, or at least
gets no closer to the nearest one than it is now (so a robot already inside the margin can still
back off by turning).  The stop tries the command, then smaller forward speeds, then smaller turns,
and keeps the first safe one.  The scan is a step old and people move: the stop covers the robot's
own motion, not a person walking into it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from torchrl_nav.errors import ConfigError

# (v fraction, w fraction), tried in order: first slow down, then turn less
_FALLBACKS = np.array([(1.0, 1.0), (0.5, 1.0), (0.25, 1.0), (0.0, 1.0), (0.0, 0.5), (0.0, 0.25), (0.0, 0.0)])


@dataclass
class SafetyStopParams:
    enabled: bool = False
    margin: float = 0.03          # m added to the footprint's radius
    response_time: float = 0.1    # s, the servos' time constant
    penalty: float = 0.0          # safety reward per step whose command the stop shortened (<= 0)


class SafetyStop:
    def __init__(self, params: SafetyStopParams, beam_angles: np.ndarray, radius: float, axle_offset: float,
                 ctrl_dt: float, key: str = "env.safety_stop"):
        for name in ("margin", "response_time"):
            if not getattr(params, name) >= 0:
                raise ConfigError(f"{key}.{name}", getattr(params, name), "it must be >= 0")
        if not params.penalty <= 0:
            raise ConfigError(f"{key}.penalty", params.penalty, "it must be <= 0 (a reward term added per stop)")
        self.penalty = float(params.penalty)
        self.radius = float(radius) + float(params.margin)
        self.axle = float(axle_offset)
        self.tau = float(params.response_time)
        self.ctrl_dt = float(ctrl_dt)
        self._cos, self._sin = np.cos(beam_angles), np.sin(beam_angles)

    def cap(self, commands: np.ndarray, scan: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """(n, 2) the first safe command of ``commands`` (n, 2) scaled by the fallbacks ((0, 0) if none is)."""
        out = np.empty_like(commands, dtype=np.float64)
        _cap(np.ascontiguousarray(commands, np.float64), np.ascontiguousarray(scan, np.float64),
             np.ascontiguousarray(velocity, np.float64), self._cos, self._sin, self.radius, self.axle, self.tau,
             self.ctrl_dt, _FALLBACKS, out)
        return out



@numba.njit(cache=True)
def displacement(v, w, v0, w0, dt, tau, axle):
    """Where the footprint centre ends up, in its current frame, after commanding (v, w) for one step
    from (v0, w0), then braking."""
    d = v * dt + v0 * tau
    turn = w * dt + w0 * tau
    return (d * math.cos(turn / 2) + axle * (1 - math.cos(turn)),
            d * math.sin(turn / 2) - axle * math.sin(turn))


@numba.njit(cache=True)
def _cap(commands, scan, velocity, cos, sin, radius, axle, tau, dt, fallbacks, out):
    n, beams = scan.shape
    for i in range(n):
        gap_now = np.inf
        for b in range(beams):
            gap_now = min(gap_now, scan[i, b] - radius)
        out[i, 0] = out[i, 1] = 0.0
        for k in range(fallbacks.shape[0]):
            v, w = commands[i, 0] * fallbacks[k, 0], commands[i, 1] * fallbacks[k, 1]
            sx, sy = displacement(v, w, velocity[i, 0], velocity[i, 1], dt, tau, axle)
            gap = np.inf
            for b in range(beams):
                r = scan[i, b]
                if r < 1e6:  # a return (inf: none)
                    gap = min(gap, math.hypot(r * cos[b] - sx, r * sin[b] - sy) - radius)
            if gap >= 0 or gap >= gap_now:
                out[i, 0], out[i, 1] = v, w
                break
