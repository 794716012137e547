"""social_nav's observation vector, read back into what a robot senses (for the classical planners).

The layout (rules.observe_rows writes it): ``policy_beams`` LiDAR sectors (each the nearest return,
scaled by lidar.scale), v / max_linear, w / max_angular, goal distance / room diagonal, sin and cos of
the goal's bearing (with ``env.goal_observation=path``, the path's length and the way it leaves the
robot), then for each of the ``observed_people`` nearest people (x, y) / range_max and (vx, vy) in m/s in
the robot's frame and a mask.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch


@dataclass
class Decoded:
    """One batch of observations in SI units, robot frame (x ahead, y left)."""

    points: torch.Tensor  # (n, S, 2) the LiDAR sectors' nearest returns
    points_mask: torch.Tensor  # (n, S) a return within range that is not a tracked person
    velocity: torch.Tensor  # (n, 2) the robot's own velocity (v, 0)
    turn_rate: torch.Tensor  # (n,) w
    goal_distance: torch.Tensor  # (n,)
    goal_bearing: torch.Tensor  # (n,)
    people_pos: torch.Tensor  # (n, K, 2)
    people_vel: torch.Tensor  # (n, K, 2)
    people_mask: torch.Tensor  # (n, K) bool


@dataclass(frozen=True)
class ObservationLayout:
    sector_angles: tuple[float, ...]  # rad, each sector's centre from the heading
    range_min: float
    range_max: float
    log_scale: bool
    max_linear: float
    max_angular: float
    reverse: bool
    diag: float  # m, the room's diagonal (goal distance scale)
    observed_people: int
    robot_radius: float
    person_radius: float
    goal_radius: float
    ctrl_dt: float
    axle_ahead: float  # m the wheel axle (the centre of turning) lies ahead of the LiDAR and footprint centre

    @classmethod
    def of(cls, env_cfg) -> ObservationLayout:
        """The layout of the observation ``env_cfg``'s task gives (a one-sim task is built to read it)."""
        from torchrl_nav.envs.builder import make_task

        return cls.of_task(make_task(env_cfg, 1, 0, nthread=1))

    @classmethod
    def of_task(cls, task) -> ObservationLayout:
        """The layout of ``task``'s observation."""
        lp, p = task.lidar_params, task.p
        angles = task.lidar.angles.reshape(lp.policy_beams, -1)
        centres = np.arctan2(np.sin(angles).mean(1), np.cos(angles).mean(1))
        return cls(
            sector_angles=tuple(float(a) for a in centres),
            range_min=lp.range_min,
            range_max=lp.range_max,
            log_scale=lp.scale == "log",
            max_linear=p.max_linear,
            max_angular=p.max_angular,
            reverse=p.reverse,
            diag=task._diag,
            observed_people=task.observed_people,
            robot_radius=p.collision_radius,
            person_radius=task.crowd_params.radius,
            goal_radius=p.goal_radius,
            ctrl_dt=p.ctrl_dt,
            axle_ahead=-task._lidar_offset,
        )

    def decode(self, obs: torch.Tensor) -> Decoded:
        s = len(self.sector_angles)
        scaled = obs[:, :s]
        if self.log_scale:
            ranges = self.range_min * (self.range_max / self.range_min) ** scaled
        else:
            ranges = scaled * self.range_max
        angles = torch.tensor(self.sector_angles, dtype=obs.dtype)
        points = torch.stack([ranges * angles.cos(), ranges * angles.sin()], -1)
        v, w = obs[:, s] * self.max_linear, obs[:, s + 1] * self.max_angular
        people = obs[:, s + 5 :].reshape(obs.shape[0], self.observed_people, 5)
        people_pos = people[..., :2] * self.range_max
        people_mask = people[..., 4] > 0.5
        # a return on a tracked person is that person, avoided as a person, not as a static point
        near = (points[:, :, None] - people_pos[:, None]).norm(dim=-1) < self.person_radius + 0.1
        on_person = (near & people_mask[:, None]).any(-1)
        return Decoded(
            points=points,
            points_mask=(ranges < self.range_max * 0.999) & ~on_person,
            velocity=torch.stack([v, torch.zeros_like(v)], -1),
            turn_rate=w,
            goal_distance=obs[:, s + 2] * self.diag,
            goal_bearing=torch.atan2(obs[:, s + 3], obs[:, s + 4]),
            people_pos=people_pos,
            people_vel=people[..., 2:4],
            people_mask=people_mask,
        )

    def action(self, v: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
        """(v, w) in m/s and rad/s -> the env's action in [-1, 1]^2 (the inverse of the task's commands)."""
        a0 = v / self.max_linear if self.reverse else 2.0 * v / self.max_linear - 1.0
        return torch.stack([a0, w / self.max_angular], -1).clamp(-1.0, 1.0)

    @property
    def sectors(self) -> int:
        return len(self.sector_angles)


class ApproachFeatures(torch.nn.Module):
    """The observation, then for each tracked person where it comes closest to the robot if both kept
    their velocities (``env.policy_features=approach``): the closest point (x, y) / range_max in the robot's
    frame and its time / ``horizon_s`` (clipped to [0, horizon_s]), zero for an empty slot. A person walking
    at the robot passes at x, y near 0; the point's side says which way to give way. The robot's own
    velocity is (v, 0) in its frame; its turning is ignored over the horizon."""

    def __init__(self, layout: ObservationLayout, horizon_s: float = 6.0):
        super().__init__()
        self.sectors, self.people = layout.sectors, layout.observed_people
        self.range_max, self.max_linear, self.horizon = layout.range_max, layout.max_linear, float(horizon_s)
        self.extra = 3 * self.people

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        s = self.sectors
        people = obs[..., s + 5 :].reshape(*obs.shape[:-1], self.people, 5)
        pos = people[..., :2] * self.range_max
        v = obs[..., s : s + 1] * self.max_linear  # (..., 1): the robot's speed along its heading
        rel = people[..., 2:4] - torch.stack([v, torch.zeros_like(v)], -1)  # (..., K, 2)
        t = (-(pos * rel).sum(-1) / (rel.pow(2).sum(-1) + 1e-6)).clamp(0.0, self.horizon)
        closest = pos + rel * t[..., None]
        features = torch.cat([closest / self.range_max, (t / self.horizon)[..., None]], -1) * people[..., 4:5]
        return torch.cat([obs, features.flatten(-2)], -1)
