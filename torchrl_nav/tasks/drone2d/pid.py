"""The paper's cascaded PID for drone2d (docs/papers/drone2d.md), as a torch module.

Four PIDs in cascade, evaluated in the paper's units (pixels, degrees, screen y
pointing down) after converting our SI observation:

1. x error (px) -> target angle (deg), clamped;
2. angle error (deg) -> a1 (the thrust-difference action), clamped to +-1;
3. y error (px) -> target vertical speed (px/s), clamped;
4. vertical speed error (px/s) -> a0 (the common thrust action), clamped to +-1.

The module is stateless.  The balloon does not move, so the rate of each
position error is minus the drone's velocity, which the observation carries:
d(ex)/dt = -vx, d(ey)/dt = -vy, d(angle error)/dt ~ -omega (the rate of the
target angle, set by loop 1, is left out, as a D term on the measurement does).

Signs.  In the paper a positive angle tilts the thrust towards -x, so moving
towards +x needs a negative angle: target angle = -PID_x(ex).  With
Tl = hover (1 + a0) + d a1 and Tr = hover (1 + a0) - d a1, a positive a1 makes
Tl > Tr, which lowers the angle: a1 = -PID_angle(angle error).  Screen y
points down while our z points up (ey = -ez px); a positive a0 pushes
towards -y: a0 = -P_vy(vy target - vy).  Written in our z-up frame the
vertical loops read vz target = PID_z(ez), a0 = P_vz(vz target - vz).

Units of the derivative.  The paper gives the gains but not the time unit of
its derivatives.  With derivatives per frame the verbatim gains are almost
undamped (linearised angle loop: damping ratio 0.014; x loop: 0.008) and the
drone crashes all the time (measured: 8 balloons per game, 161 crashes in 20
games); with derivatives per second (the PID called with dt = 1/60 s, the
frame length in seconds) the same gains are well damped (angle loop 0.8, x
loop 0.5) and fly cleanly.  We therefore take rates per second: vx, vy in px/s,
omega in deg/s.  The paper's PID acts every frame; ours acts once per env step
and its action is held for 5 frames, which slows every loop by a little.

Gains.  ``PAPER_GAINS`` are the paper's, verbatim.  With per-second
derivatives they score 38.7 +- 2.1 balloons per 100-s game (mean and 95% t
interval over the 20 games of a seed-0 game-mode batch), short of the paper's
55, mainly because the +-25 deg angle limit and the +-100 px/s climb limit cap
the speed at which the drone crosses the arena, and because of the 5-frame hold.
``DEFAULT_GAINS`` are adapted to our setup by a coordinate search and a random
search on seed 0, then rounded (seeds 1 and 2 were checked to score within a
balloon of seed 0):

* x loop kd 0.2 -> 0.35 (kp stays 0.2): more damping around the balloon, which
  makes up for the 5-frame hold and for the larger angle limit;
* target angle clamp +-25 -> +-50 deg: faster horizontal flights (the vertical
  loops hold the altitude while the drone leans);
* angle loop kp 0.02 -> 0.025, kd 0.01 -> 0.0125 (the same ratio): a 25 %
  quicker attitude loop, so that the inner loop keeps ahead of the outer one;
* y loop kp 2.5 -> 3.5, kd 1.5 -> 1.0: a stiffer, less damped climb;
* vertical speed clamp +-100 -> +-150 px/s (3.4 -> 5.1 m/s): faster climbs;
* the vertical speed loop (kp 1, +-1) is the paper's.

They score 58.2 +- 1.5 balloons per 100-s game on seed 0 (range 51-63, no
crash; 57.6 on seed 1, 59.5 on seed 2; tests/test_drone2d.py checks >= 50).

``differential`` is the env's d (paper: 0.003).  The angle loop's output is the
paper's a1 for d = 0.003; for another d it is rescaled by 0.003 / d (then
clamped to +-1) so that the same command gives the same thrust difference; with
d = 0.0006 it saturates five times sooner and scores 39.2 balloons per game.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import torch
from tensordict.nn import TensorDictModule
from torch import nn

# the observation's scales (torchrl_nav/tasks/drone2d/task.py)
OBS_POS_SCALE = 6.81  # m, balloon offset
OBS_VEL_SCALE = 5.0  # m/s, linear velocity
OBS_RATE_SCALE = 5.0  # rad/s, pitch rate
PAPER_DIFFERENTIAL = 0.003  # the d the paper's PID was tuned with

PAPER_GAINS: dict[str, dict[str, float]] = {
    "x": {"kp": 0.2, "kd": 0.2, "limit": 25.0},  # px -> target angle, deg
    "angle": {"kp": 0.02, "kd": 0.01, "limit": 1.0},  # deg -> a1
    "y": {"kp": 2.5, "kd": 1.5, "limit": 100.0},  # px -> target vertical speed, px/s
    "vy": {"kp": 1.0, "kd": 0.0, "limit": 1.0},  # px/s -> a0
}

DEFAULT_GAINS: dict[str, dict[str, float]] = {
    "x": {"kp": 0.2, "kd": 0.35, "limit": 50.0},
    "angle": {"kp": 0.025, "kd": 0.0125, "limit": 1.0},
    "y": {"kp": 3.5, "kd": 1.0, "limit": 150.0},
    "vy": {"kp": 1.0, "kd": 0.0, "limit": 1.0},
}


def _merge_gains(gains: Mapping[str, Mapping[str, float]] | None) -> dict[str, dict[str, float]]:
    merged = {loop: dict(g) for loop, g in DEFAULT_GAINS.items()}
    for loop, g in (gains or {}).items():
        if loop not in merged:
            raise ValueError(f"unknown PID loop {loop!r}: the loops are {', '.join(merged)}")
        unknown = set(g) - {"kp", "kd", "limit"}
        if unknown:
            raise ValueError(f"unknown gain(s) {sorted(unknown)} for loop {loop!r}: use kp, kd, limit")
        merged[loop].update({k: float(v) for k, v in g.items()})
    return merged


class Drone2DPID(nn.Module):
    """observation (..., 9) -> action (..., 2) in [-1, 1]; vectorised and stateless.

    ``gains`` overrides ``DEFAULT_GAINS`` loop by loop, e.g.
    ``{"x": {"limit": 25.0}}``; pass ``PAPER_GAINS`` for the paper's values.
    """

    def __init__(
        self,
        differential: float = PAPER_DIFFERENTIAL,
        px_per_m: float = 29.358,
        gains: Mapping[str, Mapping[str, float]] | None = None,
    ):
        super().__init__()
        if differential <= 0:
            raise ValueError(f"differential must be > 0, got {differential}")
        self.differential = float(differential)
        self.px_per_m = float(px_per_m)
        self.gains = _merge_gains(gains)
        self.a1_scale = PAPER_DIFFERENTIAL / self.differential

    @staticmethod
    def _pd(error: torch.Tensor, rate: torch.Tensor, g: Mapping[str, float]) -> torch.Tensor:
        return torch.clamp(g["kp"] * error + g["kd"] * rate, -g["limit"], g["limit"])

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        obs = observation
        px = self.px_per_m
        # paper units: px, px/s, deg, deg/s; screen y down
        ex = obs[..., 0] * (OBS_POS_SCALE * px)  # balloon x - drone x
        ey = -obs[..., 1] * (OBS_POS_SCALE * px)  # balloon y - drone y (y down)
        vx = obs[..., 4] * (OBS_VEL_SCALE * px)
        vy = -obs[..., 5] * (OBS_VEL_SCALE * px)
        angle = torch.rad2deg(torch.atan2(obs[..., 6], obs[..., 7]))
        omega = obs[..., 8] * (OBS_RATE_SCALE * 180.0 / math.pi)
        g = self.gains
        # 1: x error -> target angle (a positive angle moves the drone towards -x)
        target_angle = -self._pd(ex, -vx, g["x"])
        # 2: angle error -> a1 (a positive a1 lowers the angle)
        a1 = -self._pd(target_angle - angle, -omega, g["angle"]) * self.a1_scale
        # 3: y error -> target vertical speed
        target_vy = self._pd(ey, -vy, g["y"])
        # 4: vertical speed error -> a0 (a positive a0 pushes towards -y, i.e. up)
        a0 = -self._pd(target_vy - vy, torch.zeros_like(vy), g["vy"])
        return torch.stack([a0, a1.clamp(-1.0, 1.0)], dim=-1)


def pid_policy(
    differential: float = PAPER_DIFFERENTIAL,
    px_per_m: float = 29.358,
    gains: Mapping[str, Mapping[str, float]] | None = None,
) -> TensorDictModule:
    """The PID as a TensorDict policy: reads "observation", writes "action"."""
    return TensorDictModule(Drone2DPID(differential, px_per_m, gains), in_keys=["observation"], out_keys=["action"])
