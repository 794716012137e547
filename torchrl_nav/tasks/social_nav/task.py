"""social_nav: a Turtlebot3-Waffle-sized robot reaches goals among obstacles and walking people
(docs/papers/social_nav.md).

The robot (envs_mjcf/turtlebot3_waffle.xml) follows (v, w) commands through MuJoCo's
dynamics; a 360-beam LiDAR is cast in the scene each step (one ``Batch.ray`` call for all
sims); people are mocap bodies moved by a social-force crowd (pedestrians.py) that the
LiDAR sees.  The room, its 7 obstacles, the start and the goal are drawn per episode
(rooms.py), or read from a layout file.

Solvable by construction: obstacles keep ``min_gap`` (more than the robot's diameter)
from each other and from the walls, measured between their bounding circles, so the
free space the robot's centre can reach is the room minus disjoint convex islands,
which is connected; start and goal are drawn inside it.

Collisions are geometric and exact (the robot's footprint circle against every wall,
obstacle and person), so the kind of collision is known.  The robot's position is the
centre of its footprint (where the LiDAR sits), 64 mm behind the axle.

Rewards (the paper names the terms, we define them; constants in conf/env/social_nav.yaml):
  safety     = collision penalty + proximity penalty, linear in how far the nearest LiDAR
               return is inside the safety margin
  efficiency = progress weight x (previous - current goal distance) + goal bonus + time penalty
  social     = per person: penalties growing linearly with the depth of intrusion into the
               personal (< 1.2 m) and intimate (< 0.45 m) zones (gaps measured between the
               robot's and the person's footprints), and a penalty for standing in front of
               a walking person (inside a cone of front_angle around its walking direction)
Each term can be switched off (``reward_terms``); a switch, like ``num_people``, takes
effect at each sim's next reset, so a curriculum can change them between episodes.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import ClassVar

import numpy as np

from torchrl_nav.envs.task import MJCF_DIR, MujocoTask, load_mjcf
from torchrl_nav.errors import ConfigError
from torchrl_nav.schema import (
    Choice,
    Float,
    Int,
    Key,
    List,
    check_section,
    dataclass_keys,
    non_negative,
    positive,
)
from torchrl_nav.sim.geometry2d import Shapes, place_points, to_frame
from torchrl_nav.sim.lidar import Lidar, LidarParams
from torchrl_nav.sim.path_distance import PathDistance
from torchrl_nav.sim.planar_base import PlanarBase
from torchrl_nav.sim.safety_stop import SafetyStop, SafetyStopParams
from torchrl_nav.tasks.social_nav.expert import ExpertParams, PredictiveExpert
from torchrl_nav.tasks.social_nav.pedestrians import CrowdParams, SocialForceCrowd
from torchrl_nav.tasks.social_nav.rooms import (
    GROUP_SPACING,
    LIDAR_GROUPS,
    PARK,
    RoomLayout,
    build_room_model,
    inside_obstacle,
    load_layout,
    parse_obstacle,
    region_grid,
    room_shapes,
)
from torchrl_nav.tasks.social_nav.rules import encounter_rules, observe_rows, step_rules

TERMS = ("safety", "efficiency", "social")
REWARD_KEYS = (
    "collision",
    "proximity",
    "safety_margin",
    "progress",
    "goal",
    "time",
    "personal",
    "intimate",
    "front_cut",
    "personal_zone",
    "intimate_zone",
    "front_angle",
)
# constants added after runs were shipped: a saved config without them reads these values (their effect: none)
OPTIONAL_REWARDS = {"robot_intrusion": 0.0, "time_to_collision": 0.0, "ttc_horizon": 4.0}


def _default_obstacles() -> list:
    return [
        {"shape": "box", "size": [0.25, 0.25]},
        {"shape": "box", "size": [0.4, 0.15]},
        {"shape": "box", "size": [0.2, 0.3]},
        {"shape": "cylinder", "radius": 0.2},
        {"shape": "cylinder", "radius": 0.25},
        {"shape": "cylinder", "radius": 0.15},
        {"shape": "box", "size": [0.3, 0.2]},
    ]


@dataclass
class SocialNavParams:
    room: list = field(default_factory=lambda: [6.0, 6.0])  # inner width, depth (m)
    wall_thickness: float = 0.1
    obstacles: list = field(default_factory=_default_obstacles)  # the 7 slots: shape and size
    obstacle_height: float = 0.5
    min_gap: float = 0.6  # m between obstacles' bounding circles and from walls (> robot diameter)
    layout_file: str | None = None  # a YAML room (rooms.py); replaces room, obstacles and people routes
    num_people: int = 3
    max_people: int = 5  # person slots in the scene and the observation
    observed_people: int = 3  # nearest people in the observation (padded, with a mask)
    people_speed: list = field(default_factory=lambda: [0.3, 0.8])  # preferred speed range, m/s
    crowd: dict = field(default_factory=dict)  # CrowdParams overrides
    lidar: dict = field(default_factory=dict)  # LidarParams overrides
    safety_stop: dict = field(default_factory=dict)  # SafetyStopParams overrides (off unless enabled)
    expert: dict = field(default_factory=dict)  # ExpertParams overrides: the privileged teacher (off unless enabled)
    ctrl_dt: float = 0.2  # s per action (physics 0.02 s)
    episode_seconds: float = 60.0
    max_linear: float = 0.26  # m/s (Turtlebot3 Waffle)
    max_angular: float = 1.82  # rad/s
    reverse: bool = False  # allow driving backwards (the LiDAR-only robot cannot see well behind)
    collision_radius: float = 0.21  # m, the footprint's half-diagonal (281 x 306 mm)
    goal_radius: float = 0.3  # m
    goal_min_distance: float = 2.0  # m between start and goal
    progress_distance: str = "straight"  # the distance the progress reward counts: straight, or path (around shapes)
    goal_observation: str = "straight"  # the goal distance and bearing observed: the straight line's or the path's
    # approach: the policy's networks also see each tracked person's closest approach at constant velocities
    # (observation.ApproachFeatures); the observation is unchanged
    policy_features: str = "none"
    spawn_clearance: float = 0.3  # m of free space around the start, the goal and people
    reward_terms: dict = field(default_factory=lambda: {t: True for t in TERMS})
    reward: dict = field(
        default_factory=lambda: {
            "collision": -20.0,
            "proximity": -0.2,
            "safety_margin": 0.25,
            "progress": 10.0,
            "goal": 20.0,
            "time": -0.01,
            "personal": -0.1,
            "intimate": -1.0,
            "front_cut": -0.05,
            "personal_zone": 1.2,
            "intimate_zone": 0.45,
            "front_angle": 0.5236,
            "robot_intrusion": 0.0,
            "time_to_collision": 0.0,
            "ttc_horizon": 4.0,
        }
    )
    limits: ClassVar[dict[str, Key]] = {
        "room": List(Float(gt=0), length=2),
        "people_speed": List(Float(gt=0), length=2),
        **positive(
            "wall_thickness",
            "obstacle_height",
            "ctrl_dt",
            "episode_seconds",
            "max_linear",
            "max_angular",
            "collision_radius",
            "goal_radius",
        ),
        **non_negative("min_gap", "goal_min_distance", "spawn_clearance"),
        "num_people": Int(ge=0),
        "max_people": Int(ge=0),
        "observed_people": Int(ge=0),
        "progress_distance": Choice("straight", "path"),
        "goal_observation": Choice("straight", "path"),
        "policy_features": Choice("none", "approach"),
    }


class SocialNavTask(PlanarBase, MujocoTask):
    name = "social_nav"
    params_cls = SocialNavParams
    action_dim = 2
    forward_on_reset = False  # Batch.ray computes kinematics itself; observations read qpos, qvel and caches
    stage_params = ("num_people", "reward_terms", "people_speed")  # all read when an episode starts
    observation_params = ("goal_observation",)
    info_keys = {
        "reward/safety": float,
        "reward/efficiency": float,
        "reward/social": float,
        "success": bool,
        "collision": bool,
        "collision_wall": bool,
        "collision_obstacle": bool,
        "collision_person": bool,
        "timeout": bool,
        "goal_distance": float,
        "path_length": float,
        "min_person_gap": float,
        "personal_steps": int,
        "intimate_steps": int,
        "stopped_steps": int,
        "robot_intrusion_steps": int,
        "crowdnav_intrusion_steps": int,
        "min_ttc": float,
        "turn_total": float,
        "turn_needed": float,
        "jerk_sum": float,
        "shortest_path": float,
    }
    # CrowdNav++'s intrusion: people's positions predicted at constant velocity this many steps ahead
    # (5 x 0.2 s = 1 s); a time to collision beyond TTC_CAP_S counts as TTC_CAP_S
    PREDICTION_STEPS = 5
    TTC_CAP_S = 10.0

    def __init__(
        self,
        params: SocialNavParams,
        num_envs: int,
        seed: int = 0,
        nthread: int = 0,
        env_offset: int = 0,
        action_mode: str = "continuous",
        mjcf: str = "turtlebot3_waffle.xml",
        env_ids: np.ndarray | None = None,
    ):
        p = self.p = params
        self.check_params(p)
        self.layout = self._layout(p)
        lay = self.layout
        if p.layout_file and lay.fixed_case and (lay.routes or p.num_people == 0):  # nothing left to draw
            self.fixed_case = f"the layout {p.layout_file}, its start, goal and people fixed"
        load_mjcf(mjcf)  # a clear error for a missing or malformed robot file
        robot_path = mjcf if str(mjcf).startswith("/") else MJCF_DIR / mjcf
        model = build_room_model(
            robot_path,
            self.layout,
            p.max_people,
            p.wall_thickness,
            p.obstacle_height,
            self.crowd_params.radius,
            p.goal_radius,
        )
        self.frame_skip = max(1, round(p.ctrl_dt / model.opt.timestep))
        self.max_steps = int(round(p.episode_seconds / p.ctrl_dt))
        self.observed_people = min(p.observed_people, p.max_people)  # at most the slots there are
        self.obs_dim = self.lidar_params.policy_beams + 2 + 3 + 5 * self.observed_people
        super().__init__(model, num_envs, seed, nthread, env_offset, action_mode, env_ids)
        n = self.num_envs
        self.mocap_pos = self.batch.bind("mocap_pos")
        self.mocap_quat = self.batch.bind("mocap_quat")
        mocap = lambda name: int(model.body_mocapid[model.body(name).id])  # noqa: E731
        self._obstacle_mocap = np.array([mocap(f"obstacle{i}") for i in range(len(self.layout.obstacles))], int)
        self._person_mocap = np.array([mocap(f"person{i}") for i in range(p.max_people)], int)
        self._goal_mocap = mocap("goal")
        robot = model.body("robot").id
        self._lidar_offset = float(model.site("lidar").pos[0])  # along the heading, from the axle
        self.lidar = Lidar(self.lidar_params, self.batch, float(model.site("lidar").pos[2]), LIDAR_GROUPS, robot)
        self.safety_stop = (
            SafetyStop(self.safety_stop_params, self.lidar.angles, p.collision_radius, -self._lidar_offset, p.ctrl_dt)
            if self.safety_stop_params.enabled
            else None
        )
        self.shapes = room_shapes(self.layout, p.wall_thickness, n)
        self.num_walls = len(self.shapes.radius) - len(self.layout.obstacles)
        self._room_half = np.asarray(self.layout.size, np.float64) / 2
        self.crowd = SocialForceCrowd(self.crowd_params, n, p.max_people)
        self._route_index = np.zeros((n, p.max_people), np.int64)
        # the layout's route walkers fill the first slots: route i owns group-max slots, each slot its
        # own copy of the route's waypoints (jittered and offset per episode)
        sizes = [r.group[1] for r in self.layout.routes]
        edges = np.cumsum([0, *sizes])
        self._route_slot_ranges = [range(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
        self._route_slots = int(edges[-1])
        longest = max([len(r.points) for r in self.layout.routes], default=1)
        self._waypoints = np.zeros((n, p.max_people, longest, 2))
        self._route_length = np.ones(p.max_people, np.int64)
        for route, slots in zip(self.layout.routes, self._route_slot_ranges, strict=True):
            self._route_length[list(slots)] = len(route.points)
        self.goal = np.zeros((n, 2))
        self.scan = np.full((n, self.lidar_params.beams), np.inf)
        self.term_on = np.ones((n, len(TERMS)), bool)  # the reward switches each sim's episode started with
        self.goal_distance = np.zeros(n)
        self.path_length = np.zeros(n)
        self.min_person_gap = np.full(n, np.nan)
        self.personal_steps = np.zeros(n, np.int64)
        self.intimate_steps = np.zeros(n, np.int64)
        self.stopped_steps = np.zeros(n, np.int64)  # steps whose (v, w) the safety stop shortened
        self.robot_intrusion_steps = np.zeros(n, np.int64)
        self.crowdnav_intrusion_steps = np.zeros(n, np.int64)
        self.min_ttc = np.full(n, self.TTC_CAP_S)
        self.turn_total = np.zeros(n)  # rad turned in the episode
        self.turn_needed = np.zeros(n)  # rad between the start heading and the goal's bearing
        self.shortest_path = np.zeros(n)  # m: straight start -> goal region
        self.jerk_sum = np.zeros(n)
        self._velocity = np.zeros((n, 2))  # world-frame m/s of the last step, for the jerk
        self._acceleration = np.zeros((n, 2))
        self._encounters = np.zeros((n, 3))
        self._ended = np.zeros(n, bool)  # the episode ended at the last step and the sim was not reset since
        self._stopped = np.zeros(n, bool)  # this step's, set with the command
        self.rw = {k: float(p.reward.get(k, OPTIONAL_REWARDS.get(k))) for k in (*REWARD_KEYS, *OPTIONAL_REWARDS)}
        self._hits = np.zeros((n, 5), bool)
        self._values = np.zeros((n, 4))
        self._diag = float(np.hypot(*self.layout.size))
        self._obs = np.zeros((n, self.obs_dim), np.float32)
        self.expert = PredictiveExpert(self, self.expert_params) if self.expert_params.enabled else None
        # a field per episode around walls and obstacles, for the progress reward or the observed goal
        self.path_distance = (
            PathDistance(self._room_half, n, 0.1, p.collision_radius - 0.02, p.goal_radius)
            if "path" in (p.progress_distance, p.goal_observation)
            else None
        )
        self.to_goal = np.zeros(n)  # m, the progress reward's distance at the last step

    # ---- configuration -------------------------------------------------------
    def check_params(self, p: SocialNavParams) -> None:
        # (each number's type and range is declared in SocialNavParams.limits; here, what relates them)
        if p.num_people > p.max_people:
            raise ConfigError(
                "env.num_people", p.num_people, f"it must be an integer in [0, env.max_people = {p.max_people}]"
            )
        if set(p.reward_terms) - set(TERMS):
            raise ConfigError(
                "env.reward_terms", sorted(set(p.reward_terms) - set(TERMS))[0], f"reward terms are {', '.join(TERMS)}"
            )
        missing = set(REWARD_KEYS) - set(p.reward)
        unknown = set(p.reward) - set(REWARD_KEYS) - set(OPTIONAL_REWARDS)
        if unknown or missing:
            names = ", ".join((*REWARD_KEYS, *OPTIONAL_REWARDS))
            raise ConfigError("env.reward", sorted(unknown or missing)[0], f"reward constants are {names}")
        horizon = float(p.reward.get("ttc_horizon", OPTIONAL_REWARDS["ttc_horizon"]))
        if not 0.0 < horizon <= self.TTC_CAP_S:
            raise ConfigError("env.reward.ttc_horizon", horizon, f"it must be in (0, {self.TTC_CAP_S}] s")
        lo, hi = p.people_speed
        if lo > hi:
            raise ConfigError("env.people_speed", list(p.people_speed), "expected [low, high] with 0 < low <= high")
        self.crowd_params = self._sub(CrowdParams, p.crowd, "env.crowd")
        self.lidar_params = self._sub(LidarParams, p.lidar, "env.lidar")
        self.safety_stop_params = self._sub(SafetyStopParams, p.safety_stop, "env.safety_stop")
        self.expert_params = self._sub(ExpertParams, p.expert, "env.expert")
        # (with a layout file, its people walk their routes and a stage's num_people is unused)

    @staticmethod
    def _sub(cls, values: dict, key: str):
        check_section(f"{key}.", values, dataclass_keys(cls), owner=key)
        return cls(**values)

    def _layout(self, p: SocialNavParams) -> RoomLayout:
        if p.layout_file:
            layout = load_layout(p.layout_file)
            if layout.people_slots > p.max_people:
                raise ConfigError(
                    "env.max_people",
                    p.max_people,
                    f"the layout has up to {layout.people_slots} people; raise max_people to at least that",
                )
            checks = (
                ("start", layout.start, layout.start_region, p.collision_radius),
                ("goal", layout.goal, layout.goal_region, 0.0),
            )
            for name, point, region, clearance in checks:
                points = [point] if point is not None else region_grid(region) if region is not None else []
                for q in points:
                    hit = inside_obstacle(layout, q, clearance)
                    if hit is not None:  # every episode would end at its first step
                        raise ConfigError(
                            "env.layout_file",
                            p.layout_file,
                            f"its {name} {[round(v, 3) for v in q]} lies within "
                            f"{clearance:g} m (env.collision_radius for the start) of its obstacles[{hit}]",
                        )
            return layout
        if not (isinstance(p.room, (list, tuple)) and len(p.room) == 2 and min(p.room) > 0):
            raise ConfigError("env.room", p.room, "expected [width, depth] in m, both > 0")
        obstacles = [parse_obstacle(o, f"env.obstacles[{i}]", need_pos=False) for i, o in enumerate(p.obstacles)]
        return RoomLayout(size=tuple(p.room), obstacles=obstacles)

    # ---- episode sampling ---------------------------------------------------
    def _place(self, stream: str, ids: np.ndarray, shapes: Shapes, what: str, **kw) -> np.ndarray:
        """Points for envs ``ids`` from ``place_points``, drawn from ``stream``; a room too crowded to
        place them stops with one sentence."""
        points, failed = place_points(self.streams, stream, ids, shapes, self._room_half, **kw)
        if failed.any():
            raise ConfigError(
                "env.room",
                list(self.layout.size),
                f"could not place the {what} with the required clearance; use a larger room, "
                f"fewer or smaller obstacles, or a smaller min_gap / spawn_clearance",
            )
        return points

    def _place_obstacles(self, ids: np.ndarray) -> None:
        obstacles, base = self.layout.obstacles, self.num_walls
        if self.layout.fixed_obstacles:
            for k, o in enumerate(obstacles):
                self.shapes.center[ids, base + k] = o.pos
                self.shapes.yaw[ids, base + k] = o.yaw
            return
        if not obstacles:
            return
        # bounding circles min_gap from the walls and from each other
        radius = self.shapes.bounding_radius[base:]
        walls = self.shapes.columns(slice(0, base)).subset(ids)
        self.shapes.center[ids, base:] = self._place(
            "layout",
            ids,
            walls,
            "obstacles",
            count=len(obstacles),
            clearance=radius + self.p.min_gap,
            spacing=radius + self.p.min_gap / 2,
        )
        self.shapes.yaw[ids, base:] = (self.streams.uniform("layout", ids, len(obstacles)) * 2 - 1) * np.pi

    def _reset_sims(self, ids: np.ndarray) -> None:
        p, layout = self.p, self.layout
        for stream in ("layout", "start", "goal", "people", "waypoints"):
            self.streams.restart(stream, ids, self.episodes[ids])
        self._place_obstacles(ids)
        self.mocap_pos[ids[:, None], self._obstacle_mocap[None, :], :2] = self.shapes.center[ids, self.num_walls :]
        yaw = self.shapes.yaw[ids, self.num_walls :]
        self.mocap_quat[ids[:, None], self._obstacle_mocap[None, :]] = np.stack(
            [np.cos(yaw / 2), np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2)], axis=-1
        )
        shapes = self.shapes.subset(ids)
        robot_clear = p.collision_radius + p.spawn_clearance
        if layout.start is not None:
            start = np.broadcast_to(np.asarray(layout.start[:2]), (len(ids), 2)).copy()
            heading = np.full(len(ids), layout.start[2])
        elif layout.start_region is not None:
            drawn = self._in_region("start", ids, layout.start_region)
            start, heading = drawn[:, :2], drawn[:, 2]
        else:
            start = self._place("start", ids, shapes, "robot's start", clearance=robot_clear)[:, 0]
            heading = (self.streams.uniform("start", ids, 1)[:, 0] * 2 - 1) * np.pi
        if layout.goal is not None:
            self.goal[ids] = layout.goal
        elif layout.goal_region is not None:
            self.goal[ids] = self._in_region("goal", ids, layout.goal_region)
        else:
            self.goal[ids] = self._place(
                "goal", ids, shapes, "goal", clearance=robot_clear, anchors=start, anchor_min=p.goal_min_distance
            )[:, 0]
        self.mocap_pos[ids, self._goal_mocap, :2] = self.goal[ids]
        self.set_robot_pose(ids, start, heading)
        self._reset_people(ids, shapes, start)
        self.goal_distance[ids] = np.linalg.norm(self.goal[ids] - start, axis=1)
        self.to_goal[ids] = self.goal_distance[ids]
        if self.path_distance is not None:
            self.path_distance.compute(ids, self.shapes.subset(ids), self.goal[ids])
        if p.progress_distance == "path":
            path = self.path_distance.at(ids, start)
            self.to_goal[ids] = np.where(np.isfinite(path), path, self.goal_distance[ids])
        self.term_on[ids] = [bool(p.reward_terms.get(t, True)) for t in TERMS]
        self.path_length[ids] = 0.0
        self.min_person_gap[ids] = np.nan
        self.personal_steps[ids] = 0
        self.intimate_steps[ids] = 0
        self.stopped_steps[ids] = 0
        self.robot_intrusion_steps[ids] = 0
        self.crowdnav_intrusion_steps[ids] = 0
        self._ended[ids] = False
        self.min_ttc[ids] = self.TTC_CAP_S
        to_goal = self.goal[ids] - start
        bearing = np.arctan2(to_goal[:, 1], to_goal[:, 0]) - heading
        self.turn_needed[ids] = np.abs(np.arctan2(np.sin(bearing), np.cos(bearing)))
        self.turn_total[ids] = 0.0
        self.shortest_path[ids] = np.maximum(self.goal_distance[ids] - p.goal_radius, 0.0)
        self.jerk_sum[ids] = 0.0
        self._velocity[ids] = 0.0
        self._acceleration[ids] = 0.0
        dist, _ = self.lidar.scan(start, heading, ids)
        self.scan[ids] = dist

    def _in_region(self, stream: str, ids: np.ndarray, region: tuple) -> np.ndarray:
        """(len(ids), len(region)) uniform draws in a box of (lo, hi) ranges."""
        lo, hi = np.asarray(region, float).T
        return lo + (hi - lo) * self.streams.uniform(stream, ids, len(region))

    def _reset_people(self, ids: np.ndarray, shapes: Shapes, robot: np.ndarray) -> None:
        p, crowd, layout = self.p, self.crowd, self.layout
        crowd.active[ids] = False
        crowd.vel[ids] = 0.0
        crowd.pos[ids] = PARK + np.stack([2.0 * np.arange(p.max_people), np.zeros(p.max_people)], axis=1)
        if layout.routes:
            self._reset_walkers(ids)
        random_slots = slice(self._route_slots, p.max_people)
        if layout.random_people is not None:
            (c_lo, c_hi), (s_lo, s_hi) = layout.random_people
            count = c_lo + np.floor(self.streams.uniform("people", ids, 1)[:, 0] * (c_hi - c_lo + 1)).astype(int)
            crowd.active[ids, random_slots] = np.arange(c_hi)[None, :] < np.minimum(count, c_hi)[:, None]
            self._place_random_people(ids, shapes, robot, c_hi, (s_lo, s_hi), self._route_slots)
        elif not layout.routes and p.num_people:
            crowd.active[ids] = np.arange(p.max_people)[None, :] < p.num_people
            self._place_random_people(ids, shapes, robot, p.num_people, tuple(p.people_speed), 0)
        self._write_people(ids)

    def _place_random_people(self, ids, shapes: Shapes, robot, count: int, speed: tuple, first: int) -> None:
        """People ``first``..``first + count`` apart from each other and at least 1 m from the robot,
        walking towards random waypoints."""
        crowd, p = self.crowd, self.p
        clear = crowd.p.radius + p.spawn_clearance
        lo, hi = speed
        crowd.speed[ids] = lo + (hi - lo) * self.streams.uniform("people", ids, p.max_people)
        slots = slice(first, first + count)
        crowd.pos[ids, slots] = self._place(
            "people",
            ids,
            shapes,
            "people",
            count=count,
            clearance=clear,
            spacing=clear,
            anchors=robot,
            anchor_min=1.0,
        )
        crowd.goal[ids, slots] = self._place("waypoints", ids, shapes, "waypoints", count=count, clearance=clear)

    def _reset_walkers(self, ids: np.ndarray) -> None:
        """The layout's route walkers: per episode each route's speed, waypoint jitter, starting point
        along its first leg and group size are drawn; a group walks side by side."""
        crowd, n = self.crowd, len(ids)
        inner = self._room_half - crowd.p.radius
        for route, slots in zip(self.layout.routes, self._route_slot_ranges, strict=True):
            draw = self.streams.uniform("people", ids, 3 + 2 * len(route.points))
            speed = route.speed[0] + (route.speed[1] - route.speed[0]) * draw[:, 0]
            along = route.start_along[0] + (route.start_along[1] - route.start_along[0]) * draw[:, 1]
            g_lo, g_hi = route.group
            size = g_lo + np.minimum(np.floor(draw[:, 2] * (g_hi - g_lo + 1)), g_hi - g_lo).astype(int)
            jitter = route.jitter * (2 * draw[:, 3:].reshape(n, -1, 2) - 1)
            points = route.points[None] + jitter  # (n, k, 2)
            leg = points[:, 1] - points[:, 0]
            side = np.stack([-leg[:, 1], leg[:, 0]], 1) / np.maximum(np.linalg.norm(leg, axis=1), 1e-9)[:, None]
            for j, slot in enumerate(range(slots.start, slots.stop)):
                offset = (j - (size - 1) / 2)[:, None] * GROUP_SPACING * side  # (n, 2)
                walk = points + offset[:, None]
                if route.jitter or g_hi > 1:  # moved off the file's points: keep them inside the walls
                    walk = np.clip(walk, -inner, inner)
                self._waypoints[ids, slot, : len(route.points)] = walk
                crowd.pos[ids, slot] = walk[:, 0] + along[:, None] * (walk[:, 1] - walk[:, 0])
                crowd.goal[ids, slot] = walk[:, 1 % len(route.points)]
                crowd.speed[ids, slot] = speed
                crowd.active[ids, slot] = j < size
        self._route_index[ids] = 1

    def _new_waypoints(self, reached: np.ndarray) -> None:
        walkers = slice(0, self._route_slots)
        rows, people = np.nonzero(reached[:, walkers])
        for r, k in zip(rows, people, strict=True):
            self._route_index[r, k] = (self._route_index[r, k] + 1) % self._route_length[k]
            self.crowd.goal[r, k] = self._waypoints[r, k, self._route_index[r, k]]
        rows, people = np.nonzero(reached[:, self._route_slots :])
        if not len(rows):
            return
        people = people + self._route_slots
        envs = np.unique(rows)
        clear = self.crowd.p.radius + self.p.spawn_clearance
        # one draw per person slot of each env concerned keeps the draws a function of (env, episode, event)
        fresh = self._place(
            "waypoints", envs, self.shapes.subset(envs), "waypoints", count=self.p.max_people, clearance=clear
        )
        slot = np.searchsorted(envs, rows)
        self.crowd.goal[rows, people] = fresh[slot, people]

    def _write_people(self, ids: np.ndarray | None = None) -> None:
        if ids is None:
            self.mocap_pos[:, self._person_mocap, :2] = self.crowd.pos
        else:
            self.mocap_pos[ids[:, None], self._person_mocap[None, :], :2] = self.crowd.pos[ids]

    # ---- step ------------------------------------------------------------
    def commands(self, action: np.ndarray) -> np.ndarray:
        """(v, w) from the action; with the safety stop, shortened to what the last scan leaves free."""
        cmd = super().commands(action)
        if self.safety_stop is None:
            return cmd
        capped = self.safety_stop.cap(cmd, self.scan, self.robot_velocity())
        self._stopped = (capped != cmd).any(axis=1)
        self.stopped_steps += self._stopped
        return capped

    def _simulate(self, action: np.ndarray):
        p, rw = self.p, self.rw
        before, yaw_before = self.robot_pose()
        self.drive(action)
        pos, yaw = self.robot_pose()
        self.path_length += np.linalg.norm(pos - before, axis=1)
        turned = yaw - yaw_before
        self.turn_total += np.abs(np.arctan2(np.sin(turned), np.cos(turned)))
        velocity = (pos - before) / p.ctrl_dt
        acceleration = (velocity - self._velocity) / p.ctrl_dt
        self.jerk_sum += np.linalg.norm(acceleration - self._acceleration, axis=1) / p.ctrl_dt
        self._velocity, self._acceleration = velocity, acceleration
        reached = self.crowd.step(p.ctrl_dt, self.shapes, pos, p.collision_radius)
        self._new_waypoints(reached)
        self._write_people()
        self.scan, _ = self.lidar.scan(pos, yaw)
        shapes, crowd = self.shapes, self.crowd
        step_rules(
            pos,
            self.goal,
            shapes.center,
            shapes.yaw,
            shapes.half,
            shapes.radius,
            shapes.is_box,
            self.num_walls,
            crowd.pos,
            crowd.vel,
            crowd.active,
            p.collision_radius,
            crowd.p.radius,
            self.scan,
            rw["personal_zone"],
            rw["intimate_zone"],
            math.cos(rw["front_angle"]),
            rw["personal"],
            rw["intimate"],
            rw["front_cut"],
            self._hits,
            self._values,
        )
        encounter_rules(
            pos,
            velocity,
            crowd.pos,
            crowd.vel,
            crowd.active,
            p.collision_radius + crowd.p.radius,
            rw["intimate_zone"],
            self.PREDICTION_STEPS,
            p.ctrl_dt,
            self.TTC_CAP_S,
            self._encounters,
        )
        attributable = self._encounters[:, 0].astype(bool)
        self.robot_intrusion_steps += attributable
        self.crowdnav_intrusion_steps += self._encounters[:, 1].astype(bool)
        self.min_ttc = np.minimum(self.min_ttc, self._encounters[:, 2])
        hit_wall, hit_obstacle, hit_person, personal, intimate = self._hits.T
        distance, nearest, social, gap = self._values.T
        collision = hit_wall | hit_obstacle | hit_person
        success = (distance < p.goal_radius) & ~collision
        proximity = np.clip((rw["safety_margin"] - (nearest - p.collision_radius)) / rw["safety_margin"], 0.0, 1.0)
        safety = rw["collision"] * collision + rw["proximity"] * proximity
        if self.safety_stop is not None:
            safety = safety + self.safety_stop.penalty * self._stopped
        to_goal = distance
        if self.p.progress_distance == "path":  # a step whose field reads inf (grazing geometry) pays no progress
            path = self.path_distance.at(self._all, pos)
            to_goal = np.where(np.isfinite(path), path, self.to_goal)
        efficiency = rw["progress"] * (self.to_goal - to_goal) + rw["goal"] * success + rw["time"]
        self.goal_distance, self.to_goal = distance.copy(), to_goal.copy()
        social = social + rw["robot_intrusion"] * attributable  # the intrusions the robot's own motion causes
        # a person on a collision course is charged before the contact, from the first step it is foreseeable:
        # the robot learns to leave a fast person's line while stepping aside still works
        closing = np.clip(1.0 - self._encounters[:, 2] / rw["ttc_horizon"], 0.0, 1.0)
        social = social + rw["time_to_collision"] * closing
        terms = np.stack([safety, efficiency, social], axis=1) * self.term_on
        reward = terms.sum(axis=1)
        self.min_person_gap = np.fmin(self.min_person_gap, gap)
        self.personal_steps += personal
        self.intimate_steps += intimate
        terminated = success | collision
        self._last_terms = {
            "safety": terms[:, 0],
            "efficiency": terms[:, 1],
            "social": terms[:, 2],
            "person_gap": np.maximum(gap, 0.0),
            "lidar_clearance": nearest - p.collision_radius,
            "robot_intrusion": attributable.astype(np.float64),
        }
        self._ended = terminated | (self.steps + 1 >= self.max_steps)
        info = {
            "reward/safety": terms[:, 0],
            "reward/efficiency": terms[:, 1],
            "reward/social": terms[:, 2],
            "success": success,
            "collision": collision,
            "collision_wall": hit_wall.copy(),
            "collision_obstacle": hit_obstacle & ~hit_wall,
            "collision_person": hit_person & ~hit_wall & ~hit_obstacle,
            "timeout": (self.steps + 1 >= self.max_steps) & ~terminated,
            "goal_distance": distance.copy(),
            "path_length": self.path_length.copy(),
            "min_person_gap": self.min_person_gap.copy(),
            "personal_steps": self.personal_steps.copy(),
            "intimate_steps": self.intimate_steps.copy(),
            "stopped_steps": self.stopped_steps.copy(),
            "robot_intrusion_steps": self.robot_intrusion_steps.copy(),
            "crowdnav_intrusion_steps": self.crowdnav_intrusion_steps.copy(),
            "min_ttc": self.min_ttc.copy(),
            "turn_total": self.turn_total.copy(),
            "turn_needed": self.turn_needed.copy(),
            "jerk_sum": self.jerk_sum.copy(),
            "shortest_path": self.shortest_path.copy(),
        }
        return reward, terminated, info

    @property
    def has_expert(self) -> bool:  # type: ignore[override]
        return self.expert is not None

    def policy_features(self):
        if self.p.policy_features == "none":
            return None
        from torchrl_nav.tasks.social_nav.observation import ApproachFeatures, ObservationLayout

        return ApproachFeatures(ObservationLayout.of_task(self))

    def expert_action(self) -> np.ndarray:
        """The privileged teacher's label of each sim's state (env.expert.enabled; tasks/social_nav/expert.py)."""
        if self.expert is None:
            raise NotImplementedError("social_nav labels states only with env.expert.enabled=true")
        return self.expert.actions()

    def _observe(self, ids: np.ndarray | None = None) -> np.ndarray:
        """The whole batch's observation; with ``ids``, only those rows are recomputed (after a reset)."""
        if ids is None:
            obs, rows = np.empty((self.num_envs, self.obs_dim), np.float32), self._all
        else:
            obs, rows = self._obs.copy(), ids  # a copy: the last step's array may live on in a TensorDict
        pos, yaw = self.robot_pose()
        lp = self.lidar_params
        goal = self.goal
        if self.p.goal_observation == "path":  # observed: the path's distance and the way it leaves the robot
            goal = goal.copy()
            goal[rows] = self.path_distance.towards(rows, pos[rows], goal[rows])
        observe_rows(
            rows,
            pos,
            yaw,
            self.robot_velocity(),
            goal,
            self.scan,
            lp.policy_beams,
            lp.range_min,
            lp.range_max,
            lp.scale == "log",
            self.p.max_linear,
            self.p.max_angular,
            self._diag,
            self.crowd.pos,
            self.crowd.vel,
            self.crowd.active,
            self.observed_people,
            obs,
        )
        self._obs = obs
        return obs

    def _observe_after_reset(self, ids: np.ndarray) -> np.ndarray:
        return self._observe(None if len(ids) == self.num_envs else ids)

    # ---- policy.json -------------------------------------------------------
    def observation_fields(self) -> list[dict]:
        frame = "in the LiDAR's frame (x ahead, y left; the footprint centre)"
        return [
            self.lidar.field(),
            {"name": "v", "size": 1, "unit": "m/s", "scaling": "/ max_linear (forward speed, odometry)"},
            {"name": "w", "size": 1, "unit": "rad/s", "scaling": "/ max_angular (yaw rate, odometry)"},
            {"name": "goal_distance", "size": 1, "unit": "m", "scaling": "/ goal_scale_m"},
            {"name": "goal_bearing_sin", "size": 1, "unit": "", "scaling": f"sin of the goal's bearing {frame}"},
            {"name": "goal_bearing_cos", "size": 1, "unit": "", "scaling": "cos of the goal's bearing"},
            {
                "name": "people",
                "size": 5 * self.observed_people,
                "unit": "m, m/s",
                "scaling": f"the {self.observed_people} nearest people, nearest first, each x / range_max, "
                f"y / range_max, vx, vy (m/s) {frame} and 1; empty slots are 0",
            },
        ]

    def command_layout(self) -> dict:
        out = super().command_layout()
        stop = self.safety_stop_params
        out["safety_stop"] = asdict(stop) if stop.enabled else None
        return out

    def adapter_params(self) -> dict:
        return {
            "task": "social_nav",
            "lidar": self.lidar.interface(),
            "max_linear": float(self.p.max_linear),
            "max_angular": float(self.p.max_angular),
            "goal_scale_m": self._diag,
            "people_slots": int(self.observed_people),
            "people_scale_m": float(self.lidar_params.range_max),
        }

    def robot_sensors(self) -> list[dict]:
        """What each sim's robot senses, as torchrl_nav.deploy's SocialNavAdapter takes it: the raw scan
        (inf: no return) with its beam angles, odometry, the goal and the tracked people in the LiDAR's
        frame (the observation is computed from the same quantities)."""
        pos, yaw = self.robot_pose()
        goal = to_frame(self.goal - pos, yaw)
        people = to_frame(self.crowd.pos - pos[:, None], yaw)
        people_vel = to_frame(self.crowd.vel, yaw)
        velocity = self.robot_velocity()
        beams = self.lidar.scan_geometry()
        return [
            {
                "ranges": self.scan[i],
                **beams,
                "velocity": velocity[i],
                "goal": goal[i],
                "people": people[i][self.crowd.active[i]],
                "people_velocity": people_vel[i][self.crowd.active[i]],
            }
            for i in range(self.num_envs)
        ]

    # ---- evaluation ------------------------------------------------------
    headline_metric = "success"

    def episode_metrics(self, info):
        out = super().episode_metrics(info)
        length = np.maximum(info["episode_length"], 1)
        for key in ("collision", "collision_wall", "collision_obstacle", "collision_person", "timeout"):
            out[key] = info[key].astype(np.float64)
        success, path = info["success"], info["path_length"]
        out["time_to_goal_s"] = np.where(success, info["episode_length"] * self.p.ctrl_dt, np.nan)
        out["path_length_m"] = path
        # success weighted by (straight-line) path length: 1 for a straight drive into the goal region
        shortest = info["shortest_path"]
        out["spl"] = np.where(success, shortest / np.maximum(np.maximum(path, shortest), 1e-9), 0.0)
        # turning beyond what facing the goal at the start needs, per metre driven (nan when it never moved)
        extra_turn = np.maximum(info["turn_total"] - info["turn_needed"], 0.0)
        out["path_irregularity_rad_per_m"] = np.where(path > 0.01, extra_turn / np.maximum(path, 0.01), np.nan)
        out["jerk_m_per_s3"] = info["jerk_sum"] / length  # mean |d(acceleration)/dt| of the robot's position
        out["min_ttc_s"] = info["min_ttc"]  # constant-velocity time to collision, capped at TTC_CAP_S
        out["min_person_gap_m"] = np.maximum(info["min_person_gap"], 0.0)  # 0 on contact (nan: nobody around)
        out["personal_zone_ratio"] = info["personal_steps"] / length  # steps with anyone within 1.2 m
        out["intimate_zone_ratio"] = info["intimate_steps"] / length  # steps with anyone within 0.45 m
        # the intimate-zone steps the robot caused: its own velocity closes the distance to that person
        out["robot_intrusion_ratio"] = info["robot_intrusion_steps"] / length
        out["crowdnav_intrusion_ratio"] = info["crowdnav_intrusion_steps"] / length  # CrowdNav++'s definition
        out["stopped_ratio"] = info["stopped_steps"] / length  # 0 without env.safety_stop
        return out

    # ---- scene -----------------------------------------------------------
    def scene_state(self) -> dict[str, np.ndarray]:
        pos, yaw = self.robot_pose()
        return {
            "robot_pos": pos,
            "robot_yaw": yaw,
            "goal": self.goal.copy(),
            "scan": self.scan.copy(),
            "scan_angles": self.lidar.angles,
            "people_pos": self.crowd.pos.copy(),
            "people_vel": self.crowd.vel.copy(),
            "people_active": self.crowd.active.copy(),
            "shape_center": self.shapes.center.copy(),
            "shape_yaw": self.shapes.yaw.copy(),
            "shape_half": self.shapes.half,
            "shape_radius": self.shapes.radius,
            "shape_is_box": self.shapes.is_box,
            "num_walls": self.num_walls,
        }

    @classmethod
    def scene_blueprint(cls):
        from torchrl_nav.tasks.social_nav.scene import social_nav_blueprint

        return social_nav_blueprint()

    def log_scene(self, recorder, rows, agents=None) -> None:
        from torchrl_nav.tasks.social_nav.scene import (
            log_social_nav_scene,  # rerun only when recording
        )

        per_env = (
            "robot_pos",
            "robot_yaw",
            "goal",
            "scan",
            "people_pos",
            "people_vel",
            "people_active",
            "shape_center",
            "shape_yaw",
        )
        state = {k: (v[rows] if k in per_env else v) for k, v in self.scene_state().items()}
        state["episode"] = self.episodes[rows]
        state["ended"] = self._ended[rows]
        state["last_info"] = self.last_info_rows(rows)
        log_social_nav_scene(recorder, state, agents)

    def last_info_rows(self, rows) -> dict[str, np.ndarray]:
        """The latest step's reward terms for rows ``rows`` (for the scene's scalar plots)."""
        info = getattr(self, "_last_terms", None)
        if info is None:
            return {}
        return {k: v[rows] for k, v in info.items()}
