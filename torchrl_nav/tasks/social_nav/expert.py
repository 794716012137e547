"""A privileged teacher for social_nav: receding-horizon search over plans against predicted people.

The learned policy sees a LiDAR scan and a few tracked people; this teacher sees the sim itself (the
room's true shapes, every person's position and velocity) and labels each state with the first action
of the best plan it finds, so DAgger (algos/imitation.py) can teach a student to give way. It is no
entrant of the suite: a robot does not know the map and the crowd this well.

Each step, for every env, K plans are rolled out on the unicycle model for ``horizon_s``: drive to a
via-point (a grid over the room, a ring around the robot, or the robot's own spot), wait there
``waits_s``, then drive to the goal (the bound's plans, benchmarks/social_nav_bound.py). The people are
predicted by a copy of the task's crowd per plan, pushed by that plan's robot and walking their real
waypoints (``predict=crowd``); by the same copies of the tracked people only, each walking on along its
observed velocity (``observed``: what the robot's people tracker and map give, no intentions); or at
constant velocity (``constant``). A plan's cost is what it risks and
what it leaves undone:

- the static map: a plan that reaches inflated geometry stops there; one that does so within
  ``commit_s`` is discarded (the robot would be committed to the touch before it could replan);
- people: ``hit_cost`` per predicted overlap (a margin growing with the prediction's age),
  ``intimate_cost`` per m of depth into a person's intimate zone and ``intrusion_cost`` per step inside it
  while the robot drives towards that person (the suite's robot-attributable intrusion), all discounted by
  ``discount`` per step (a far prediction is less sure);
- progress: the path distance to the goal where the plan ends (a distance field around the map's
  geometry, so a wall between robot and goal is no local minimum), ``progress_cost`` per m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from torchrl_nav.schema import Choice, Float, Int, Key, List, non_negative, positive
from torchrl_nav.sim.geometry2d import Shapes, clearance
from torchrl_nav.sim.path_distance import NEIGHBOURS_8, grid_distance
from torchrl_nav.tasks.social_nav.pedestrians import SocialForceCrowd

REACHED = 0.15  # m: a via-point counts as reached
TURN_GAIN = 2.5  # rad/s per rad of heading error
DRIVE_WITHIN = 0.6  # rad of heading error under which the robot drives
OBSERVED_GOAL_M = 20.0  # predict=observed: a person's goal lies this far along its walking direction


@dataclass
class ExpertParams:
    enabled: bool = False  # label every state (the env's ``expert_action``, for algo=imitation)
    horizon_s: float = 6.0
    waits_s: list = field(default_factory=lambda: [0.0, 3.0, 8.0])
    grid: list = field(default_factory=lambda: [7, 4])  # via-points across the room's width and depth
    ring: list = field(default_factory=lambda: [0.7])  # m: radii of via-point rings around the robot (8 bearings)
    wall_margin: float = 0.05  # m beyond the footprint kept from walls and obstacles
    cell: float = 0.05  # m, the distance field's resolution
    commit_s: float = 1.0
    hit_cost: float = 100.0
    hit_margin: float = 0.05  # m, grows by hit_margin_rate per s of prediction
    hit_margin_rate: float = 0.05
    intimate_cost: float = 1.0
    intrusion_cost: float = 0.0  # per predicted step inside someone's intimate zone while driving towards them
    discount: float = 0.93
    progress_cost: float = 6.0
    # crowd: the crowd model itself (true waypoints), reacting to each plan's robot; observed: the same model
    # for the tracked people only, each walking on along its observed velocity (what a robot can know);
    # constant: constant velocity
    predict: str = "crowd"
    substeps: int = 1  # the predicted crowd's integration steps per control period
    # which states get a label: always; near_people: only those with a person within ``near_people`` m of
    # the footprint (the encounters; others are NaN, and the teacher's cost is paid only there); never: all
    # NaN (a collector worker whose envs must have the key but whose states are not worth labelling)
    label: str = "always"
    near_people: float = 3.0
    limits: ClassVar[dict[str, Key]] = {
        **positive("horizon_s", "cell", "hit_cost", "progress_cost"),
        **non_negative("wall_margin", "commit_s", "hit_margin", "hit_margin_rate", "intimate_cost", "intrusion_cost"),
        "waits_s": List(Float(ge=0)),
        "grid": List(Int(ge=1), length=2),
        "ring": List(Float(gt=0)),
        "discount": Float(gt=0, le=1),
        "predict": Choice("crowd", "observed", "constant"),
        "substeps": Int(ge=1),
        "label": Choice("always", "near_people", "never"),
        "near_people": Float(gt=0),
    }


class PredictiveExpert:
    """Labels a SocialNavTask's states (``actions()``: (n, 2) env actions in [-1, 1])."""

    def __init__(self, task, params: ExpertParams | None = None):
        self.task, self.e = task, params or ExpertParams()
        p, e = task.p, self.e
        self.steps = int(round(e.horizon_s / p.ctrl_dt))
        half = np.asarray(task.layout.size, np.float64) / 2
        self.half = half
        inner = half - (p.collision_radius + 0.15)
        xs = np.linspace(-inner[0], inner[0], e.grid[0])
        ys = np.linspace(-inner[1], inner[1], e.grid[1])
        self.grid_points = np.array([(x, y) for x in xs for y in ys])  # (G, 2), world frame
        bearings = np.linspace(0, 2 * np.pi, 8, endpoint=False)
        self.ring = np.array([(r * math.cos(b), r * math.sin(b)) for r in e.ring for b in bearings])  # robot frame
        shape = np.ceil(2 * half / e.cell).astype(int) + 1
        self.cells = shape
        xs = -half[0] + e.cell * np.arange(shape[0])
        ys = -half[1] + e.cell * np.arange(shape[1])
        self.cell_xy = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
        n = task.num_envs
        self.field = np.zeros((n, *shape))  # path distance to the goal (m); inf: unreachable or blocked
        self.free = np.ones((n, *shape), bool)
        self._goal = np.full((n, 2), np.nan)
        self._centers = np.zeros_like(task.shapes.center)

    # ---- the map --------------------------------------------------------
    def _refresh_fields(self) -> None:
        """Recompute the distance field of every env whose goal or geometry changed since the last call."""
        task = self.task
        changed = ~(np.all(self._goal == task.goal, axis=1) & np.all(self._centers == task.shapes.center, axis=(1, 2)))
        for i in np.flatnonzero(changed):
            self._field_for(i)
            self._goal[i] = task.goal[i]
            self._centers[i] = task.shapes.center[i]

    def _field_for(self, i: int) -> None:
        task, e = self.task, self.e
        shapes = task.shapes.subset(np.array([i]))
        clear = clearance(self.cell_xy[None], shapes)[0].reshape(self.cells)
        free = clear > task.p.collision_radius + e.wall_margin
        goal = task.goal[i]
        near = np.linalg.norm(self.cell_xy - goal, axis=1).reshape(self.cells) < task.p.goal_radius
        passable = free | near  # a goal hugging geometry is still the goal
        d = grid_distance(passable, np.where(near, 0.0, np.inf), e.cell, NEIGHBOURS_8)
        self.field[i], self.free[i] = d, passable

    def _lookup(self, grid: np.ndarray, rows: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Values of per-env grids at points ``xy`` (n, ..., 2), nearest cell; outside the room: the edge."""
        ij = np.rint((xy + self.half) / self.e.cell).astype(np.int64)
        i = np.clip(ij[..., 0], 0, self.cells[0] - 1)
        j = np.clip(ij[..., 1], 0, self.cells[1] - 1)
        return grid[rows.reshape(rows.shape + (1,) * (i.ndim - 1)), i, j]

    # ---- the plans -------------------------------------------------------
    def _plans(self, centre: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Via-points (n, K, 2) and waits (n, K): the robot's own spot, the ring, the grid, each with every wait."""
        n = len(yaw)
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        rx, ry = self.ring[:, 0], self.ring[:, 1]
        ring = centre[:, None] + np.stack([c * rx - s * ry, s * rx + c * ry], -1)
        grid = np.broadcast_to(self.grid_points, (n, *self.grid_points.shape))
        via = np.concatenate([centre[:, None], ring, grid], 1)
        waits = np.asarray(self.e.waits_s, np.float64)
        return np.repeat(via, len(waits), axis=1), np.tile(waits, (n, via.shape[1]))

    def labelled_rows(self) -> np.ndarray:
        """The envs whose state gets a label this step (``label``)."""
        task, e = self.task, self.e
        if e.label == "always":
            return np.arange(task.num_envs)
        if e.label == "never":
            return np.zeros(0, np.int64)
        centre, _ = task.robot_pose()
        gap = np.linalg.norm(task.crowd.pos - centre[:, None], axis=-1) - task.p.collision_radius - task.crowd.p.radius
        return np.flatnonzero((np.where(task.crowd.active, gap, np.inf) < e.near_people).any(1))

    def actions(self) -> np.ndarray:
        """(n, 2) labels; NaN in the rows ``label`` leaves out."""
        out = np.full((self.task.num_envs, 2), np.nan, np.float32)
        rows = self.labelled_rows()
        if len(rows):
            self._refresh_fields()
            out[rows] = self._best_first_actions(rows)
        return out

    def _best_first_actions(self, rows: np.ndarray) -> np.ndarray:
        """The first action of the cheapest plan of each env in ``rows``."""
        task, p, e = self.task, self.task.p, self.e
        centre, yaw = task.robot_pose()
        centre, yaw = centre[rows], yaw[rows]
        offset = task._lidar_offset  # the footprint centre sits this far ahead of the axle
        via, wait = self._plans(centre, yaw)
        k = via.shape[1]
        goal = np.broadcast_to(task.goal[rows, None], via.shape)
        th = np.repeat(yaw[:, None], k, 1)
        axle = np.repeat(centre[:, None], k, 1) - offset * _unit(th)
        phase = np.zeros(th.shape, np.int64)  # 0: to the via-point, 1: waiting, 2: to the goal
        waited = np.zeros(th.shape)
        blocked = np.zeros(th.shape, bool)  # reached the map's inflated geometry: stays there
        cost = np.zeros(th.shape)
        people = task.crowd
        reach = p.collision_radius + people.p.radius
        intimate = float(task.rw["intimate_zone"])
        crowd = _CrowdCopies(task, rows, k, e.substeps, e.predict == "observed") if e.predict != "constant" else None
        people_pos, people_vel, people_active = people.pos[rows], people.vel[rows], people.active[rows][:, None]
        if crowd is not None:  # the people each plan's prediction follows
            people_active = crowd.crowd.active.reshape(len(rows), k, -1)
        first = np.zeros((*th.shape, 2))
        for t in range(self.steps):
            ctr = axle + offset * _unit(th)
            phase[(phase == 0) & (np.linalg.norm(via - ctr, axis=-1) < REACHED)] = 1
            waited[phase == 1] += p.ctrl_dt
            phase[(phase == 1) & (waited > wait)] = 2
            v, w = drive_to(np.where((phase == 2)[..., None], goal, via), ctr, th, p.max_linear, p.max_angular)
            go = (phase != 1) & ~blocked
            v, w = np.where(go, v, 0.0), np.where(go, w, 0.0)
            if t == 0:
                first = task.actions(v, w)
            # one control period of the unicycle (midpoint heading)
            new_axle = axle + (v * p.ctrl_dt)[..., None] * _unit(th + 0.5 * w * p.ctrl_dt)
            new_th = th + w * p.ctrl_dt
            hits = ~self._lookup(self.free, rows, new_axle + offset * _unit(new_th)) & go
            if t * p.ctrl_dt < e.commit_s:
                cost += 1e6 * hits
            blocked |= hits
            axle = np.where(blocked[..., None], axle, new_axle)
            th = np.where(blocked, th, new_th)
            ctr = axle + offset * _unit(th)
            ahead = (t + 1) * p.ctrl_dt
            if crowd is not None:  # every plan's own crowd, pushed by that plan's robot
                future = crowd.step(ctr)  # (n, K, P, 2)
            else:  # people at constant velocity
                future = (people_pos + ahead * people_vel)[:, None]  # (n, 1, P, 2)
            gap = np.linalg.norm(ctr[:, :, None] - future, axis=-1) - reach  # (n, K, P)
            gap = np.where(people_active, gap, np.inf)
            hit = (gap < e.hit_margin + e.hit_margin_rate * ahead).sum(-1)
            step_cost = e.hit_cost * hit + e.intimate_cost * np.clip(intimate - gap, 0, None).sum(-1)
            if e.intrusion_cost:  # the robot-attributable intrusion: inside the zone, its own velocity closing in
                closing = ((future - ctr[:, :, None]) * (v[..., None] * _unit(th))[:, :, None]).sum(-1) > 0
                step_cost = step_cost + e.intrusion_cost * ((gap < intimate) & closing).sum(-1)
            cost += e.discount**t * step_cost
        ctr = axle + offset * _unit(th)
        remaining = self._lookup(self.field, rows, ctr)
        cut_off = np.linalg.norm(goal - ctr, axis=-1) + 10.0  # where the map has no way to the goal
        cost += e.progress_cost * np.where(np.isfinite(remaining), remaining, cut_off)
        best = np.argmin(cost, axis=1)
        return first[np.arange(len(rows)), best].astype(np.float32)


def drive_to(target: np.ndarray, centre: np.ndarray, heading: np.ndarray, max_linear: float, max_angular: float):
    """(v, w) that turn towards ``target`` and drive at top speed once facing it."""
    delta = target - centre
    err = np.arctan2(delta[..., 1], delta[..., 0]) - heading
    err = np.arctan2(np.sin(err), np.cos(err))
    w = np.clip(TURN_GAIN * err, -max_angular, max_angular)
    v = np.where(np.abs(err) < DRIVE_WITHIN, max_linear * np.cos(err), 0.0)
    return v, w


def _unit(angle: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(angle), np.sin(angle)], -1)


class _CrowdCopies:
    """K copies of the crowd of each env in ``rows`` (n x K rows, a SocialForceCrowd of their own), each
    pushed by its own plan's robot; route walkers move on to their next waypoint as in the task."""

    def __init__(self, task, rows: np.ndarray, k: int, substeps: int, observed: bool = False):
        crowd, n = task.crowd, len(rows)
        self.task, self.n, self.k, self.observed = task, n, k, observed
        self.crowd = SocialForceCrowd(replace(crowd.p, substeps=substeps), n * k, crowd.active.shape[1])
        state = {name: getattr(crowd, name)[rows] for name in ("pos", "vel", "goal", "speed", "active")}
        if observed:  # only the people the observation tracks, each walking on as it walks now
            centre, _ = task.robot_pose()
            dist = np.where(state["active"], np.linalg.norm(state["pos"] - centre[rows, None], axis=-1), np.inf)
            rank = np.argsort(np.argsort(dist, axis=1), axis=1)
            state["active"] = state["active"] & (rank < task.p.observed_people)
            speed = np.linalg.norm(state["vel"], axis=-1)
            heading = state["vel"] / np.maximum(speed, 1e-6)[..., None]
            state["goal"] = state["pos"] + OBSERVED_GOAL_M * heading
            state["speed"] = speed
        for name, value in state.items():
            setattr(self.crowd, name, np.repeat(value, k, axis=0))
        s = task.shapes
        self.shapes = Shapes(
            np.repeat(s.center[rows], k, axis=0), np.repeat(s.yaw[rows], k, axis=0), s.half, s.radius, s.is_box
        )
        self.route_index = np.repeat(task._route_index[rows], k, axis=0)
        self.waypoints = np.repeat(task._waypoints[rows], k, axis=0)

    def step(self, robot: np.ndarray) -> np.ndarray:
        """Advance every copy one control period beside its plan's robot ``robot`` (n, K, 2); (n, K, P, 2)."""
        task = self.task
        reached = self.crowd.step(task.p.ctrl_dt, self.shapes, robot.reshape(-1, 2), task.p.collision_radius)
        if self.observed:  # no waypoints known: everyone walks on
            return self.crowd.pos.reshape(self.n, self.k, *self.crowd.pos.shape[1:])
        rows, people = np.nonzero(reached[:, : task._route_slots])
        if len(rows):
            index = (self.route_index[rows, people] + 1) % task._route_length[people]
            self.route_index[rows, people] = index
            self.crowd.goal[rows, people] = self.waypoints[rows, people, index]
        return self.crowd.pos.reshape(self.n, self.k, *self.crowd.pos.shape[1:])
