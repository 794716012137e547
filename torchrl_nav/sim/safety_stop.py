"""A LiDAR safety stop for a round diff-drive robot: each (v, w) command is shortened, if needed,
so that neither this control step nor braking after it carries the protective field into what the
last scan saw.

Real mobile bases ship this as a protective field around the robot; with it in the loop the policy
still chooses every command, and a command the stop shortens shows up as less progress, which the
policy learns from; ``penalty`` adds a cost per shortened step, as shielded RL penalises the actions its
shield replaces (Alshiekh et al. 2018), so the policy also learns not to lean on the stop.

The field is the disc the footprint sweeps when the robot turns in place: centred on the axle,
``axle_offset`` ahead of the footprint's centre (where the LiDAR sits), with radius footprint radius +
axle offset + ``margin``.  Turning in place leaves it where it is, so a robot the stop has halted can
always turn away.  (A field around the footprint itself traps the robot: the axle is ahead of the
centre, so turning away from an obstacle at the front-left swings the centre towards it, and a robot
halted at the field's edge could neither drive nor turn away.)

Motion model, in the robot's frame at the footprint centre: the servos are first order with time
constant tau (``response_time``; envs_mjcf/turtlebot3_waffle.xml sets kv for 0.1 s), so commanding v
for one step dt from speed v0, then 0, travels d = v dt + v0 tau in all, and likewise turns
dtheta = w dt + w0 tau; the axle follows the unicycle model, so it ends at
    (a, 0) + d (cos dtheta/2, sin dtheta/2).
A command is safe when the field there clears every scan point, or at least gets no closer to the
nearest one than it is now (so a robot already inside the margin can still drive or turn away).  The
stop tries the command, then smaller forward speeds, then smaller turns, and keeps the first safe
one.  The scan is a step old and people move: the stop covers the robot's own motion, not a person
walking into it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numba
import numpy as np

from torchrl_nav.errors import ConfigError
from torchrl_nav.schema import Float, Key

# (v fraction, w fraction), tried in order: first slow down, then turn less
_FALLBACKS = np.array([(1.0, 1.0), (0.5, 1.0), (0.25, 1.0), (0.0, 1.0), (0.0, 0.5), (0.0, 0.25), (0.0, 0.0)])


@dataclass
class SafetyStopParams:
    enabled: bool = False
    margin: float = 0.02  # m added to the field's radius
    response_time: float = 0.1  # s, the servos' time constant
    penalty: float = 0.0  # safety reward per step whose command the stop shortened (<= 0)
    limits: ClassVar[dict[str, Key]] = {"margin": Float(ge=0), "response_time": Float(ge=0), "penalty": Float(le=0)}


class SafetyStop:
    def __init__(
        self,
        params: SafetyStopParams,
        beam_angles: np.ndarray,
        radius: float,
        axle_offset: float,
        ctrl_dt: float,
        key: str = "env.safety_stop",
    ):
        for name in ("margin", "response_time"):
            if not getattr(params, name) >= 0:
                raise ConfigError(f"{key}.{name}", getattr(params, name), "it must be >= 0")
        if not params.penalty <= 0:
            raise ConfigError(f"{key}.penalty", params.penalty, "it must be <= 0 (a reward term added per stop)")
        self.penalty = float(params.penalty)
        self.axle = float(axle_offset)
        self.field = float(radius) + abs(self.axle) + float(params.margin)  # about the axle
        self.tau = float(params.response_time)
        self.ctrl_dt = float(ctrl_dt)
        self._cos, self._sin = np.cos(beam_angles), np.sin(beam_angles)

    def cap(self, commands: np.ndarray, scan: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """(n, 2) the first safe command of ``commands`` (n, 2) scaled by the fallbacks ((0, 0) if none is)."""
        out = np.empty_like(commands, dtype=np.float64)
        _cap(
            np.ascontiguousarray(commands, np.float64),
            np.ascontiguousarray(scan, np.float64),
            np.ascontiguousarray(velocity, np.float64),
            self._cos,
            self._sin,
            self.field,
            self.axle,
            self.tau,
            self.ctrl_dt,
            _FALLBACKS,
            out,
        )
        return out


@numba.njit(cache=True)
def axle_after(v, w, v0, w0, dt, tau, axle):
    """Where the axle ends up, in the footprint centre's current frame, after commanding (v, w) for
    one step from (v0, w0), then braking."""
    d = v * dt + v0 * tau
    turn = w * dt + w0 * tau
    return axle + d * math.cos(turn / 2), d * math.sin(turn / 2)


@numba.njit(cache=True)
def _gap(scan, cos, sin, x, y, field):
    """From the field centred at (x, y) to the nearest return of one scan (inf: no return)."""
    gap = np.inf
    for b in range(scan.shape[0]):
        r = scan[b]
        if r < 1e6:  # a return (inf: none)
            gap = min(gap, math.hypot(r * cos[b] - x, r * sin[b] - y) - field)
    return gap


@numba.njit(cache=True)
def _cap(commands, scan, velocity, cos, sin, field, axle, tau, dt, fallbacks, out):
    for i in range(scan.shape[0]):
        gap_now = _gap(scan[i], cos, sin, axle, 0.0, field)
        out[i, 0] = out[i, 1] = 0.0
        for k in range(fallbacks.shape[0]):
            v, w = commands[i, 0] * fallbacks[k, 0], commands[i, 1] * fallbacks[k, 1]
            px, py = axle_after(v, w, velocity[i, 0], velocity[i, 1], dt, tau, axle)
            gap = _gap(scan[i], cos, sin, px, py, field)
            if gap >= 0 or gap >= gap_now:
                out[i, 0], out[i, 1] = v, w
                break
