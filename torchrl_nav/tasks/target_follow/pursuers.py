"""Classical pursuers for target_follow: pure pursuit and proportional navigation, the controllers that
already do a following robot's job, as policies on the learned policy's (egocentric) observation.

Both read the observation the task gives (``env.observation=egocentric``): the target's offset (x, y) in
the robot's frame, the heading error's sin and cos, the robot's speed and yaw rate, and the target's
velocity in the robot's frame; both return the env's action in [-1, 1]^2, so the robot's speed and turn
limits hold, and both run batched over envs.

- Pure pursuit: drive at top speed along the arc through the target's observed position, curvature
  2 y / d^2 (d the distance, y its lateral offset), turning on the spot towards a target behind.
- Proportional navigation: turn at N times the line-of-sight rate (the rate at which the direction to the
  target turns, from the relative velocity), plus ``heading_gain`` x the heading error so that a robot
  facing away from the target still turns towards it (pure PN assumes it roughly faces it already), at top
  speed, slowing only while the target lies behind.
"""

from __future__ import annotations

import math

import torch
from tensordict.nn import TensorDictModule
from torch import nn

from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks.target_follow.task import FAR  # the egocentric observation's distance scale


class Pursuer(nn.Module):
    def __init__(self, max_linear: float, max_angular: float, reverse: bool):
        super().__init__()
        self.max_linear, self.max_angular, self.reverse = max_linear, max_angular, reverse

    def action(self, v: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
        v = v.clamp(0.0, self.max_linear)
        a0 = v / self.max_linear if self.reverse else 2.0 * v / self.max_linear - 1.0
        return torch.stack([a0, w / self.max_angular], -1).clamp(-1.0, 1.0)

    @staticmethod
    def read(obs: torch.Tensor):
        """(target offset x, y in m, heading error, robot speed fraction, target velocity x, y in m/s)."""
        x, y = obs[:, 0] * FAR, obs[:, 1] * FAR
        gamma = torch.atan2(obs[:, 3], obs[:, 4])
        return x, y, gamma, obs[:, 5], obs[:, 7], obs[:, 8]


class PurePursuit(Pursuer):
    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x, y, gamma, _, _, _ = self.read(obs)
        d2 = (x * x + y * y).clamp(min=1e-6)
        v = torch.full_like(x, self.max_linear)
        w = v * 2.0 * y / d2
        behind = gamma.abs() > math.pi / 2  # the arc would be a U-turn: turn on the spot instead
        w = torch.where(behind, torch.sign(gamma) * self.max_angular, w)
        v = torch.where(behind, torch.zeros_like(v), v)
        return self.action(v, w.clamp(-self.max_angular, self.max_angular))


class ProportionalNavigation(Pursuer):
    def __init__(self, max_linear: float, max_angular: float, reverse: bool, gain: float = 3.0, heading_gain=0.5):
        super().__init__(max_linear, max_angular, reverse)
        self.gain, self.heading_gain = gain, heading_gain

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x, y, gamma, speed, tvx, tvy = self.read(obs)
        v_robot = speed * self.max_linear
        rel_x, rel_y = tvx - v_robot, tvy  # the target's velocity relative to the robot, robot frame
        los_rate = (x * rel_y - y * rel_x) / (x * x + y * y).clamp(min=1e-6)
        w = self.gain * los_rate + self.heading_gain * gamma
        v = self.max_linear * gamma.cos().clamp(min=0.0) ** 0.5  # slows only while the target is behind
        return self.action(v, w.clamp(-self.max_angular, self.max_angular))


PURSUERS = {"pure_pursuit": PurePursuit, "proportional_navigation": ProportionalNavigation}


def pursuer_policy(name: str, env_cfg) -> TensorDictModule:
    """The named pursuer for ``env_cfg``'s robot limits, as a TensorDict policy."""
    if not str(env_cfg.get("observation", "egocentric")).startswith("egocentric"):  # its first 9 values
        raise ConfigError(
            "env.observation",
            env_cfg.observation,
            f"the {name} pursuer reads egocentric or egocentric_lidar",
        )
    module = PURSUERS[name](float(env_cfg.max_linear), float(env_cfg.max_angular), bool(env_cfg.reverse))
    return TensorDictModule(module, in_keys=["observation"], out_keys=["action"])
