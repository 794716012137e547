"""Classical robot policies for social_nav: ORCA, the social force model, a dynamic window planner and
standing still, the baselines the field sets beside a learned policy.

Each sees only what the learned policy sees, the observation vector (observation.py decodes it): the
LiDAR's sectors as points around the robot, its own (v, w), the goal's distance and bearing, and the
tracked people's positions and velocities in the robot's frame. Each returns the env's action in
[-1, 1]^2, so the robot's speed and turn limits hold by construction. Everything is batched over envs
(torch), so a planner runs on the same cases as a trained policy, in the same batch.

Definitions (ours, written from the methods' papers):
- ORCA (van den Berg et al. 2011): every tracked person (responsibility 1/2, time horizon
  ``horizon_s``) and every LiDAR point (static, responsibility 1, ``obstacle_horizon_s``) gives a
  half-plane of the robot's velocity; the velocity nearest the preferred one (towards the goal at top
  speed) inside all of them and inside the speed circle is chosen among ``candidates`` velocities
  (when none satisfies all, the one whose worst violation is smallest, as ORCA's fallback program does).
- Social force (Helbing and Molnar 1995), driving the robot: relaxation towards the goal velocity,
  exponential repulsion from each person (weighted by whether the person lies ahead) and from each
  LiDAR point.
- DWA (Fox et al. 1997): (v, w) pairs reachable within one control step are rolled out as arcs for
  ``rollout_s``; arcs that come within the robot's radius of a LiDAR point or of a person's
  constant-velocity prediction are dropped; the rest are scored by heading to the goal at the arc's
  end, clearance and speed.
The holonomic velocity of ORCA and the social force becomes (v, w) by turning towards it and driving at
its speed times the cosine of the heading error.
"""

from __future__ import annotations

import math

import torch
from tensordict.nn import TensorDictModule
from torch import nn

from torchrl_nav.tasks.social_nav.observation import Decoded, ObservationLayout

TURN_GAIN = 2.0  # rad/s of turn per rad of heading error


def unicycle(layout: ObservationLayout, vel: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(..., 2) desired velocities in the robot frame -> (v, w): turn towards it, drive at its speed
    times the cosine of the heading error (not at all when it lies behind)."""
    heading_error = torch.atan2(vel[..., 1], vel[..., 0])
    w = (TURN_GAIN * heading_error).clamp(-layout.max_angular, layout.max_angular)
    v = (vel.norm(dim=-1) * heading_error.cos()).clamp(0.0, layout.max_linear)
    return v, w


def velocity_to_command(layout: ObservationLayout, vel: torch.Tensor) -> torch.Tensor:
    """(n, 2) desired velocities in the robot frame -> the env's (n, 2) action."""
    return layout.action(*unicycle(layout, vel))


def preferred_velocity(layout: ObservationLayout, d: Decoded) -> torch.Tensor:
    """Towards the goal at top speed, slowing within a metre of it."""
    speed = layout.max_linear * (d.goal_distance / 1.0).clamp(max=1.0)
    return torch.stack([d.goal_bearing.cos(), d.goal_bearing.sin()], dim=-1) * speed[:, None]


class Planner(nn.Module):
    """observation -> action, through the decoded observation."""

    def __init__(self, layout: ObservationLayout):
        super().__init__()
        self.layout = layout

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return self.act(self.layout.decode(observation))

    def act(self, d: Decoded) -> torch.Tensor:
        raise NotImplementedError


class StandStill(Planner):
    def act(self, d: Decoded) -> torch.Tensor:
        zero = torch.zeros_like(d.goal_distance)
        return self.layout.action(zero, zero)


class SocialForce(Planner):
    def __init__(
        self,
        layout: ObservationLayout,
        relaxation_s: float = 0.5,
        person_strength: float = 2.0,
        person_range: float = 0.6,
        obstacle_strength: float = 1.5,
        obstacle_range: float = 0.2,
        lookahead_weight: float = 0.5,
    ):
        super().__init__(layout)
        self.relaxation_s, self.lookahead_weight = relaxation_s, lookahead_weight
        self.person_strength, self.person_range = person_strength, person_range
        self.obstacle_strength, self.obstacle_range = obstacle_strength, obstacle_range

    def act(self, d: Decoded) -> torch.Tensor:
        lay = self.layout
        goal_force = (preferred_velocity(lay, d) - d.velocity) / self.relaxation_s
        # people: A exp((r - d) / B) away from them, weaker for people behind the direction of travel
        away = -d.people_pos
        dist = away.norm(dim=-1).clamp(min=1e-6)
        unit = away / dist[..., None]
        gap = dist - lay.robot_radius - lay.person_radius
        heading = torch.nn.functional.normalize(preferred_velocity(lay, d), dim=-1)
        ahead = (-(unit * heading[:, None]).sum(-1)).clamp(min=0.0)  # 1 straight ahead, 0 beside or behind
        weight = self.lookahead_weight + (1 - self.lookahead_weight) * ahead
        push = self.person_strength * torch.exp(-gap / self.person_range) * weight * d.people_mask
        person_force = (push[..., None] * unit).sum(1)
        # LiDAR points: the same law with the obstacle's constants
        pts_dist = d.points.norm(dim=-1).clamp(min=1e-6)
        pts_gap = pts_dist - lay.robot_radius
        pts_push = self.obstacle_strength * torch.exp(-pts_gap / self.obstacle_range) * d.points_mask
        obstacle_force = (pts_push[..., None] * (-d.points / pts_dist[..., None])).sum(1)
        vel = d.velocity + (goal_force + person_force + obstacle_force) * lay.ctrl_dt
        vel = vel * (lay.max_linear / vel.norm(dim=-1).clamp(min=lay.max_linear))[:, None]
        return velocity_to_command(lay, vel)


def candidate_velocities(max_speed: float, rings: int, rays: int) -> torch.Tensor:
    """(rings * rays + 1, 2) velocities on a polar grid of the speed disc, the origin included."""
    speeds = torch.linspace(max_speed / rings, max_speed, rings)
    angles = torch.arange(rays) * (2 * math.pi / rays)
    grid = torch.stack([speeds[:, None] * angles.cos(), speeds[:, None] * angles.sin()], dim=-1).reshape(-1, 2)
    return torch.cat([torch.zeros(1, 2), grid])


def orca_half_planes(
    rel_pos: torch.Tensor, rel_vel: torch.Tensor, radius: float, horizon: float, dt: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """For each pair (..., 2): the outward normal n of the velocity obstacle's boundary nearest the
    relative velocity and u, the smallest change of relative velocity onto that boundary."""
    dist_sq = (rel_pos * rel_pos).sum(-1)
    r_sq = radius * radius
    colliding = dist_sq <= r_sq
    # cut-off circle (centre rel_pos / horizon, radius / horizon); when colliding, of the next step
    tau = torch.where(colliding, torch.full_like(dist_sq, dt), torch.full_like(dist_sq, horizon))
    w = rel_vel - rel_pos / tau[..., None]
    w_len = w.norm(dim=-1).clamp(min=1e-9)
    w_dot_p = (w * rel_pos).sum(-1)
    on_circle = colliding | ((w_dot_p < 0) & (w_dot_p**2 > r_sq * w_len**2))
    n_circle = w / w_len[..., None]
    u_circle = (radius / tau - w_len)[..., None] * n_circle
    # the legs: rel_pos turned by +-asin(radius / |rel_pos|)
    leg = (dist_sq - r_sq).clamp(min=0.0).sqrt()
    px, py = rel_pos[..., 0], rel_pos[..., 1]
    left = (px * w[..., 1] - py * w[..., 0]) > 0
    sign = torch.where(left, 1.0, -1.0)
    dx = (px * leg - sign * py * radius) / dist_sq.clamp(min=1e-9)
    dy = (sign * px * radius + py * leg) / dist_sq.clamp(min=1e-9)
    direction = torch.stack([dx, dy], dim=-1)
    n_leg = torch.stack([-sign * dy, sign * dx], dim=-1)  # outward: further from rel_pos's side
    u_leg = (rel_vel * direction).sum(-1, keepdim=True) * direction - rel_vel
    n = torch.where(on_circle[..., None], n_circle, n_leg)
    u = torch.where(on_circle[..., None], u_circle, u_leg)
    return n, u


class ORCA(Planner):
    def __init__(
        self,
        layout: ObservationLayout,
        horizon_s: float = 3.0,
        obstacle_horizon_s: float = 1.5,
        margin: float = 0.05,
        rings: int = 6,
        rays: int = 48,
    ):
        super().__init__(layout)
        self.horizon_s, self.obstacle_horizon_s, self.margin = horizon_s, obstacle_horizon_s, margin
        cand = candidate_velocities(layout.max_linear, rings, rays)
        self.register_buffer("candidates", cand)
        # what the diff-drive robot does when it asks for each candidate: the velocity the half-planes
        # must admit (over the step, its heading turns by w dt; a holonomic ORCA velocity is not reachable)
        v, w = unicycle(layout, cand)
        half_turn = w * layout.ctrl_dt / 2
        # the footprint centre trails the axle it turns about: turning swings it sideways
        swing = -layout.axle_ahead * w
        self.register_buffer("executed", torch.stack([v * half_turn.cos(), v * half_turn.sin() + swing], -1))

    def act(self, d: Decoded) -> torch.Tensor:
        lay = self.layout
        vel = d.velocity  # (n, 2)
        # people: relative position of the person, relative velocity robot - person, half the avoidance
        n_p, u_p = orca_half_planes(
            d.people_pos,
            vel[:, None] - d.people_vel,
            lay.robot_radius + lay.person_radius + self.margin,
            self.horizon_s,
            lay.ctrl_dt,
        )
        point_p = vel[:, None] + 0.5 * u_p
        # LiDAR points: static, the robot takes all of it
        n_o, u_o = orca_half_planes(
            d.points,
            vel[:, None].expand_as(d.points),
            lay.robot_radius + self.margin,
            self.obstacle_horizon_s,
            lay.ctrl_dt,
        )
        point_o = vel[:, None] + u_o
        normals = torch.cat([n_p, n_o], 1)  # (n, H, 2)
        points = torch.cat([point_p, point_o], 1)
        active = torch.cat([d.people_mask, d.points_mask], 1)  # (n, H)
        cand = self.candidates  # (C, 2)
        # violation of each half-plane by each candidate's executed velocity: how far on the forbidden side
        slack = ((self.executed[None, :, None, :] - points[:, None]) * normals[:, None]).sum(-1)  # (n, C, H)
        violation = ((-slack).clamp(min=0.0) * active[:, None]).amax(-1)  # (n, C)
        pref = preferred_velocity(lay, d)
        distance = (cand[None] - pref[:, None]).norm(dim=-1)
        feasible = violation <= 1e-6
        # feasible: nearest to the preferred velocity; none feasible: the least violating
        cost = torch.where(feasible.any(-1, keepdim=True), distance + 1e3 * (~feasible), violation + 1e-3 * distance)
        best = cand[cost.argmin(-1)]
        return velocity_to_command(lay, best)


class DWA(Planner):
    def __init__(
        self,
        layout: ObservationLayout,
        v_samples: int = 7,
        w_samples: int = 15,
        rollout_s: float = 2.0,
        rollout_steps: int = 8,
        heading_weight: float = 1.0,
        clearance_weight: float = 0.6,
        speed_weight: float = 0.4,
        clearance_cap: float = 1.0,
        social_margin: float = 0.3,
        obstacle_margin: float = 0.05,
    ):
        super().__init__(layout)
        v = torch.linspace(0.0, layout.max_linear, v_samples)
        w = torch.linspace(-layout.max_angular, layout.max_angular, w_samples)
        self.register_buffer("pairs", torch.cartesian_prod(v, w))  # (C, 2): every (v, w) the limits allow
        self.rollout_s, self.rollout_steps = rollout_s, rollout_steps
        # the arcs depend only on the pairs: rolled out once, not at every step
        self.register_buffer("times", torch.linspace(rollout_s / rollout_steps, rollout_s, rollout_steps))
        path, final_heading = self.arcs()
        self.register_buffer("path", path)
        self.register_buffer("final_heading", final_heading)
        self.weights = (heading_weight, clearance_weight, speed_weight)
        self.clearance_cap, self.social_margin, self.obstacle_margin = clearance_cap, social_margin, obstacle_margin

    def arcs(self) -> tuple[torch.Tensor, torch.Tensor]:
        """(C, T, 2) footprint-centre positions and (C,) final headings of each (v, w) held for
        rollout_s, robot frame: the axle follows the unicycle's arc, the centre trails it."""
        t = self.times
        v, w = self.pairs[:, :1], self.pairs[:, 1:]
        theta = w * t  # (C, T)
        straight = w.abs() < 1e-6
        safe_w = torch.where(straight, torch.ones_like(w), w)
        x = torch.where(straight, v * t, v / safe_w * theta.sin())
        y = torch.where(straight, torch.zeros_like(theta), v / safe_w * (1 - theta.cos()))
        a = self.layout.axle_ahead
        x, y = x + a - a * theta.cos(), y - a * theta.sin()
        return torch.stack([x, y], -1), theta[:, -1]

    def act(self, d: Decoded) -> torch.Tensor:
        lay = self.layout
        path, final_heading, t = self.path, self.final_heading, self.times  # (C, T, 2), (C,), (T,)
        # clearance to LiDAR points (static) and to people walking on at their velocity, over the arc
        to_points = (path[None, :, :, None] - d.points[:, None, None]).norm(dim=-1)  # (n, C, T, P)
        to_points = to_points - lay.robot_radius - self.obstacle_margin
        to_points = torch.where(d.points_mask[:, None, None], to_points, torch.full_like(to_points, math.inf))
        people_then = d.people_pos[:, None] + d.people_vel[:, None] * t[None, :, None, None]  # (n, T, K, 2)
        to_people = (path[None, :, :, None] - people_then[:, None]).norm(dim=-1)
        to_people = to_people - lay.robot_radius - lay.person_radius - self.social_margin
        to_people = torch.where(d.people_mask[:, None, None], to_people, torch.full_like(to_people, math.inf))
        clearance = torch.minimum(to_points.amin((-1, -2)), to_people.amin((-1, -2)))  # (n, C)
        goal = torch.stack([d.goal_bearing.cos(), d.goal_bearing.sin()], -1) * d.goal_distance[:, None]
        end = path[None, :, -1]  # (1, C, 2)
        bearing_then = torch.atan2(goal[:, None, 1] - end[..., 1], goal[:, None, 0] - end[..., 0]) - final_heading
        heading_score = 1 - torch.atan2(bearing_then.sin(), bearing_then.cos()).abs() / math.pi
        reached = (goal[:, None] - end).norm(dim=-1) < lay.goal_radius
        heading_score = torch.where(reached, torch.ones_like(heading_score), heading_score)
        clear_score = clearance.clamp(0.0, self.clearance_cap) / self.clearance_cap
        speed_score = self.pairs[None, :, 0].expand_as(clearance) / lay.max_linear
        a, b, c = self.weights
        score = a * heading_score + b * clear_score + c * speed_score
        # an arc that comes too close ranks below every other; when all do, the one that stays clearest wins
        score = torch.where(clearance > 0, score, clearance - 100.0)
        best = self.pairs[score.argmax(-1)]
        return lay.action(best[:, 0], best[:, 1])


PLANNERS = {"orca": ORCA, "social_force": SocialForce, "dwa": DWA, "stand_still": StandStill}


def planner_policy(name: str, env_cfg) -> TensorDictModule:
    """The named planner over ``env_cfg``'s observation, as a TensorDict policy."""
    return TensorDictModule(PLANNERS[name](ObservationLayout.of(env_cfg)), in_keys=["observation"], out_keys=["action"])
