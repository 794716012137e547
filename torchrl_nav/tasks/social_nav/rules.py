"""social_nav's per-step rules and observation as compiled kernels (numba), one pass over envs.

With 64 envs, 11 shapes and a few people, NumPy would spend most of a step dispatching
tiny array operations; these loops do the same arithmetic in one call each.  The
definitions (what counts as a collision, each reward term, each social metric) are
documented in social_nav.py; this module only evaluates them.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from torchrl_nav.sim.geometry2d import shape_distance


@numba.njit(cache=True)
def step_rules(
    pos,
    goal,
    center,
    yaw,
    half,
    radius,
    is_box,
    num_walls,
    people_pos,
    people_vel,
    active,
    robot_radius,
    person_radius,
    scan,
    personal_zone,
    intimate_zone,
    cos_front,
    w_personal,
    w_intimate,
    w_front,
    out_hits,
    out_values,
):
    """Per env: out_hits (n, 5) = wall, obstacle, person, in personal zone, in intimate zone;
    out_values (n, 4) = goal distance, nearest LiDAR return, social penalty, nearest person gap
    (nan with nobody around)."""
    n = pos.shape[0]
    for i in range(n):
        x, y = pos[i, 0], pos[i, 1]
        hit_wall = hit_obstacle = False
        for k in range(radius.shape[0]):
            d, _, _ = shape_distance(
                x, y, center[i, k, 0], center[i, k, 1], yaw[i, k], half[k, 0], half[k, 1], radius[k], is_box[k]
            )
            if d < robot_radius:
                if k < num_walls:
                    hit_wall = True
                else:
                    hit_obstacle = True
        hit_person = personal = intimate = False
        social = 0.0
        nearest_gap = np.nan
        for a in range(people_pos.shape[1]):
            if not active[i, a]:
                continue
            rx, ry = x - people_pos[i, a, 0], y - people_pos[i, a, 1]
            d = math.hypot(rx, ry)
            gap = d - person_radius - robot_radius
            if not gap >= nearest_gap:  # also true while nearest_gap is nan
                nearest_gap = gap
            hit_person |= gap < 0
            if gap < personal_zone:
                personal = True
                social += w_personal * min((personal_zone - gap) / personal_zone, 1.0)
                vx, vy = people_vel[i, a, 0], people_vel[i, a, 1]
                speed = math.hypot(vx, vy)
                # the robot stands ahead of a walking person, inside the cone around its direction
                if speed > 0.1 and (vx * rx + vy * ry) > cos_front * speed * max(d, 1e-9):
                    social += w_front
            if gap < intimate_zone:
                intimate = True
                social += w_intimate * min((intimate_zone - gap) / intimate_zone, 1.0)
        nearest = np.inf
        for b in range(scan.shape[1]):
            nearest = min(nearest, scan[i, b])
        out_hits[i, 0], out_hits[i, 1], out_hits[i, 2] = hit_wall, hit_obstacle, hit_person
        out_hits[i, 3], out_hits[i, 4] = personal, intimate
        out_values[i, 0] = math.hypot(goal[i, 0] - x, goal[i, 1] - y)
        out_values[i, 1] = nearest
        out_values[i, 2] = social
        out_values[i, 3] = nearest_gap


@numba.njit(cache=True)
def observe_rows(
    rows,
    pos,
    yaw,
    velocity,
    goal,
    scan,
    sectors,
    range_min,
    range_max,
    log_scale,
    max_linear,
    max_angular,
    diag,
    people_pos,
    people_vel,
    active,
    k,
    out,
):
    """Fill ``out[rows]``: LiDAR sectors (the nearest return, scaled as ``lidar.scale_ranges``), v and w (/ their
    limits), goal distance / room diagonal, sin and cos of the goal bearing, then the k nearest people in
    the robot's frame (x, y / range_max, vx, vy in m/s, mask), zero-padded."""
    per = scan.shape[1] // sectors
    num_people = people_pos.shape[1]
    order = np.empty(num_people, np.int64)
    dist = np.empty(num_people)
    for i in rows:
        for s in range(sectors):
            m = np.inf
            for b in range(s * per, (s + 1) * per):
                m = min(m, scan[i, b])
            m = min(max(m, range_min), range_max)
            out[i, s] = math.log(m / range_min) / math.log(range_max / range_min) if log_scale else m / range_max
        c, sn = math.cos(yaw[i]), math.sin(yaw[i])
        gx, gy = goal[i, 0] - pos[i, 0], goal[i, 1] - pos[i, 1]
        bearing = math.atan2(gy, gx) - yaw[i]
        j = sectors
        out[i, j], out[i, j + 1] = velocity[i, 0] / max_linear, velocity[i, 1] / max_angular
        out[i, j + 2] = math.hypot(gx, gy) / diag
        out[i, j + 3], out[i, j + 4] = math.sin(bearing), math.cos(bearing)
        j += 5
        for a in range(num_people):
            dist[a] = (
                math.hypot(people_pos[i, a, 0] - pos[i, 0], people_pos[i, a, 1] - pos[i, 1]) if active[i, a] else np.inf
            )
        order[:] = np.argsort(dist)
        for slot in range(k):
            a = order[slot]
            base = j + 5 * slot
            if not np.isfinite(dist[a]):  # fewer people than slots
                for f in range(5):
                    out[i, base + f] = 0.0
                continue
            rx, ry = people_pos[i, a, 0] - pos[i, 0], people_pos[i, a, 1] - pos[i, 1]
            vx, vy = people_vel[i, a, 0], people_vel[i, a, 1]
            out[i, base] = (c * rx + sn * ry) / range_max
            out[i, base + 1] = (-sn * rx + c * ry) / range_max
            out[i, base + 2] = c * vx + sn * vy
            out[i, base + 3] = -sn * vx + c * vy
            out[i, base + 4] = 1.0


@numba.njit(cache=True)
def encounter_rules(
    pos,
    robot_vel,
    people_pos,
    people_vel,
    active,
    contact,
    intimate_zone,
    horizon_steps,
    dt,
    ttc_cap,
    out,
):
    """Per env, the field's encounter measures of this step: out (n, 3) =
    robot-attributable intrusion (inside someone's intimate zone while the robot's own velocity closes
    the distance to that person), CrowdNav++'s intrusion (the robot's position overlaps a person's
    position predicted at constant velocity over the next ``horizon_steps`` steps), and the time to
    collision with the nearest-in-time person if both kept their velocities (capped at ``ttc_cap``; 0
    while touching). ``contact`` = robot radius + person radius."""
    n = pos.shape[0]
    for i in range(n):
        attributable = predicted = False
        ttc = ttc_cap
        for a in range(people_pos.shape[1]):
            if not active[i, a]:
                continue
            rx, ry = people_pos[i, a, 0] - pos[i, 0], people_pos[i, a, 1] - pos[i, 1]  # robot -> person
            d = math.hypot(rx, ry)
            if d - contact < intimate_zone and robot_vel[i, 0] * rx + robot_vel[i, 1] * ry > 0.0:
                attributable = True
            for k in range(1, horizon_steps + 1):
                px, py = rx + people_vel[i, a, 0] * k * dt, ry + people_vel[i, a, 1] * k * dt
                if math.hypot(px, py) < contact:
                    predicted = True
            # |r + u t| = contact with u the person's velocity relative to the robot's
            ux, uy = people_vel[i, a, 0] - robot_vel[i, 0], people_vel[i, a, 1] - robot_vel[i, 1]
            if d <= contact:
                ttc = 0.0
                continue
            uu = ux * ux + uy * uy
            ru = rx * ux + ry * uy
            if uu <= 0.0 or ru >= 0.0:  # not closing
                continue
            disc = ru * ru - uu * (d * d - contact * contact)
            if disc < 0.0:  # passes by
                continue
            t = (-ru - math.sqrt(disc)) / uu
            if t < ttc:
                ttc = t
        out[i, 0] = attributable
        out[i, 1] = predicted
        out[i, 2] = ttc
