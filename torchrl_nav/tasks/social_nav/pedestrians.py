"""Walking people for social_nav: Helbing's social-force model, vectorised over envs and people.

Each person accelerates toward its current waypoint at its own preferred speed
(relaxation time ``relax_time``) and is pushed away from other people, the robot,
walls and obstacles by exponential repulsions (Helbing & Molnar 1995; Helbing,
Farkas & Vicsek 2000).  Repulsion from people and the robot is anisotropic: what is
ahead matters more than what is behind (weight ``anisotropy`` for what is straight
behind).  After each step a person that still overlaps a wall or obstacle is
projected back out, so nobody walks through geometry whatever the forces.

The step is one compiled kernel (numba) over envs, people and shapes: with a few
people per env, NumPy would spend its time dispatching tiny array operations.

The task owns waypoints and random draws; this module is pure dynamics on arrays
(n envs, P person slots, ``active`` masks the slots in use).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numba
import numpy as np

from torchrl_nav.schema import Float, Int, Key, non_negative, positive
from torchrl_nav.sim.geometry2d import Shapes, shape_distance


@dataclass
class CrowdParams:
    radius: float = 0.25  # m, a person's footprint (shoulder half-width)
    relax_time: float = 0.5  # s, to reach the preferred velocity
    person_strength: float = 4.5  # m/s^2 (A; Moussaid et al. 2009 fit 4.5 to walking pairs)
    person_range: float = 0.3  # m (Helbing's B for people)
    robot_strength: float = 3.0  # m/s^2, people give the robot a little more room
    robot_range: float = 0.4  # m
    wall_strength: float = 10.0  # m/s^2, walls and obstacles
    wall_range: float = 0.1  # m
    anisotropy: float = 0.35  # weight of a neighbour straight behind (1 = isotropic)
    max_speed_factor: float = 1.3  # a person never goes faster than this times its preferred speed
    waypoint_tolerance: float = 0.3  # m, a waypoint counts as reached within this distance
    substeps: int = 2  # integration steps per env step
    limits: ClassVar[dict[str, Key]] = {
        **positive(
            "radius",
            "relax_time",
            "person_range",
            "robot_range",
            "wall_range",
            "max_speed_factor",
            "waypoint_tolerance",
        ),
        **non_negative("person_strength", "robot_strength", "wall_strength"),
        "anisotropy": Float(ge=0, le=1),
        "substeps": Int(ge=1),
    }


@numba.njit(cache=True)
def _crowd_step(
    pos,
    vel,
    goal,
    speed,
    active,
    center,
    yaw,
    half,
    radius,
    is_box,
    robot_pos,
    robot_radius,
    dt,
    substeps,
    r,
    relax,
    a_p,
    b_p,
    a_r,
    b_r,
    a_w,
    b_w,
    behind,
    max_factor,
    tolerance,
    reached,
):
    n, num = speed.shape
    h = dt / substeps
    force = np.zeros((num, 2))
    for i in range(n):
        for _ in range(substeps):
            for a in range(num):  # forces from the positions at the start of the substep
                force[a, 0] = 0.0
                force[a, 1] = 0.0
                if not active[i, a]:
                    continue
                gx, gy = goal[i, a, 0] - pos[i, a, 0], goal[i, a, 1] - pos[i, a, 1]
                g = max(math.hypot(gx, gy), 1e-9)
                ex, ey = gx / g, gy / g
                fx = (speed[i, a] * ex - vel[i, a, 0]) / relax
                fy = (speed[i, a] * ey - vel[i, a, 1]) / relax
                for b in range(num + 1):  # the other people, then the robot
                    if b < num:
                        if b == a or not active[i, b]:
                            continue
                        ox, oy, strength, rng, reach = pos[i, b, 0], pos[i, b, 1], a_p, b_p, 2.0 * r
                    else:
                        ox, oy, strength, rng, reach = robot_pos[i, 0], robot_pos[i, 1], a_r, b_r, r + robot_radius
                    rx, ry = pos[i, a, 0] - ox, pos[i, a, 1] - oy
                    d = max(math.hypot(rx, ry), 1e-9)
                    ux, uy = rx / d, ry / d
                    # anisotropy: lambda + (1 - lambda) (1 + cos phi) / 2, phi from the walking direction
                    weight = behind + (1.0 - behind) * 0.5 * (1.0 - ex * ux - ey * uy)
                    mag = strength * math.exp((reach - d) / rng) * weight
                    fx += mag * ux
                    fy += mag * uy
                for k in range(radius.shape[0]):
                    d, nx, ny = shape_distance(
                        pos[i, a, 0],
                        pos[i, a, 1],
                        center[i, k, 0],
                        center[i, k, 1],
                        yaw[i, k],
                        half[k, 0],
                        half[k, 1],
                        radius[k],
                        is_box[k],
                    )
                    mag = a_w * math.exp((r - d) / b_w)
                    fx += mag * nx
                    fy += mag * ny
                force[a, 0] = fx
                force[a, 1] = fy
            for a in range(num):
                if not active[i, a]:
                    vel[i, a, 0] = 0.0
                    vel[i, a, 1] = 0.0
                    continue
                vx, vy = vel[i, a, 0] + force[a, 0] * h, vel[i, a, 1] + force[a, 1] * h
                v = math.hypot(vx, vy)
                cap = max_factor * speed[i, a]
                if v > cap:
                    vx, vy = vx * cap / v, vy * cap / v
                vel[i, a, 0], vel[i, a, 1] = vx, vy
                pos[i, a, 0] += vx * h
                pos[i, a, 1] += vy * h
        for a in range(num):
            if not active[i, a]:
                reached[i, a] = False
                continue
            for k in range(radius.shape[0]):  # anyone overlapping a wall or obstacle goes back to touching it
                d, nx, ny = shape_distance(
                    pos[i, a, 0],
                    pos[i, a, 1],
                    center[i, k, 0],
                    center[i, k, 1],
                    yaw[i, k],
                    half[k, 0],
                    half[k, 1],
                    radius[k],
                    is_box[k],
                )
                if d < r:
                    pos[i, a, 0] += (r - d) * nx
                    pos[i, a, 1] += (r - d) * ny
            reached[i, a] = math.hypot(goal[i, a, 0] - pos[i, a, 0], goal[i, a, 1] - pos[i, a, 1]) < tolerance


class SocialForceCrowd:
    """Positions, velocities, waypoints and preferred speeds of P people in each of n envs."""

    def __init__(self, params: CrowdParams, num_envs: int, max_people: int):
        self.p = params
        shape = (num_envs, max_people)
        self.pos = np.zeros((*shape, 2))
        self.vel = np.zeros((*shape, 2))
        self.goal = np.zeros((*shape, 2))
        self.speed = np.zeros(shape)
        self.active = np.zeros(shape, bool)

    def step(self, dt: float, shapes: Shapes, robot_pos: np.ndarray, robot_radius: float) -> np.ndarray:
        """Advance everyone by ``dt`` seconds; return (n, P) who reached their waypoint."""
        p = self.p
        reached = np.zeros(self.active.shape, bool)
        _crowd_step(
            self.pos,
            self.vel,
            self.goal,
            self.speed,
            self.active,
            shapes.center,
            shapes.yaw,
            shapes.half,
            shapes.radius,
            shapes.is_box,
            np.ascontiguousarray(robot_pos, np.float64),
            float(robot_radius),
            float(dt),
            int(p.substeps),
            p.radius,
            p.relax_time,
            p.person_strength,
            p.person_range,
            p.robot_strength,
            p.robot_range,
            p.wall_strength,
            p.wall_range,
            p.anisotropy,
            p.max_speed_factor,
            p.waypoint_tolerance,
            reached,
        )
        return reached
