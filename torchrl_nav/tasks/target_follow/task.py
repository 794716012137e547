"""target_follow: a differential-drive robot chases a moving target (docs/papers/target_follow.md).

Two robots take the same action (V, W) and give the same 15-value observation, so a policy
trained on one runs on the other (the paper pre-trains on the cheap one, then fine-tunes):
  kinematic  envs_mjcf/diffdrive_kinematic.xml, the paper's "mathematical model": a planar
             base whose velocity follows the unicycle model (stiff velocity servos in the
             robot's frame, no contact, no gravity);
  wheeled    envs_mjcf/diffdrive_wheeled.xml, the paper's "physics simulator": a free chassis
             on a floor, two velocity-driven wheels and a passive caster; (V, W) becomes the
             wheel speeds w_r = (V + W b / 2) / r, w_l = (V - W b / 2) / r, with r and b read
             from the model.
Both start each episode at (0, 0) facing +x, at rest, as in the paper.

The target (a mocap marker) moves along a pattern drawn per episode (paths.py):
noisy_circle, circle, segment, a uniform choice of the three (mixed), or a CSV of timed
waypoints. Its position is a function of the episode's time, so it does not depend on the
robot, and every draw is keyed by (seed, env, episode).

Observation (the paper's 15 values, SI units, world frame): robot position x, y, z (the axle
midpoint on the floor), orientation quaternion w, x, y, z, linear velocity (3), angular
velocity (3), target x, y.

Reward (the paper's tables; constants in conf/env/target_follow.yaml), per step:
  distance  r = clip(offset - slope (d_new - d_old), -max, max) = clip(15 - 25 (d_new - d_old), -17, 17),
            with d the robot-target distance after the previous step and after this one. The
            paper writes the ramp as -25 |d_old - d_new| + 15 between a +17 plateau (the distance
            shrinks by a clear margin) and a -17 plateau (it grows). With the absolute value the
            ramp never exceeds 15 and cannot meet the +17 plateau, so we read the change as
            signed: the only reading in which the ramp is continuous with both plateaus. The
            thresholds follow from continuity:
              +17 when the distance shrinks by (17 - 15) / 25 = 0.08 m or more in one step,
              -17 when it grows by (17 + 15) / 25 = 1.28 m or more in one step,
              the ramp in between (15 when the distance does not change).
  heading   gamma = the angle from the robot's heading to the direction of the target, in (-pi, pi]:
              +17 for |gamma| <= heading_tolerance (0.01 rad: "gamma = 0" for a float),
              16 - 20.4 |gamma| for |gamma| < pi/2 (16 down to -16.04),
              -17 beyond (the paper's table: a small step from -16.04 to -17 at pi/2).
  reach     +400 on the step the robot comes within success_radius of the target; that ends
            the episode (terminated, success).
r = distance + heading (+ reach). Episodes also end at episode_seconds (truncated).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import mujoco
import numpy as np

from torchrl_nav.envs.task import MujocoTask, load_mjcf
from torchrl_nav.errors import ConfigError
from torchrl_nav.paths import MJCF_DIR
from torchrl_nav.schema import Float, Int, Key, List, check_section, dataclass_keys, non_negative, positive
from torchrl_nav.sim.geometry2d import to_frame
from torchrl_nav.sim.lidar import Lidar, LidarParams
from torchrl_nav.sim.planar_base import UnicycleCommands
from torchrl_nav.tasks.target_follow.obstacles import (
    LIDAR_HEIGHT,
    OBSTACLE_GROUP,
    PARKED,
    obstacle_gaps,
    place_obstacles,
    with_obstacles,
)
from torchrl_nav.tasks.target_follow.paths import (
    HARD,
    MIXED,
    PATTERN_IDS,
    PATTERNS,
    WaypointPath,
    along_polyline,
    circle_points,
    load_waypoints,
    segment_points,
    spline_polyline,
    varying_distance,
)

ROBOTS = ("kinematic", "wheeled")
OBSERVATIONS = {"paper": 15, "egocentric": 9, "egocentric_lidar": 9}  # name -> size (the LiDAR's sectors come after)
PATH_FREE = ("evasive", "hard", "all")  # patterns whose path depends on the robot: no obstacle can be placed ahead
FAR = 10.0  # m: the egocentric observation's distance scale
PATTERN_CHOICES = (
    *("noisy_circle", "circle", "segment", "mixed", "csv"),
    *("spline", "varying_speed", "evasive", "hard", "all"),  # all: the paper's three and the hard three
)
# what each family's speed profile makes of it, against the robot's top speed (the benchmark's "catchable")
CATCHABLE = {
    "noisy_circle": "yes: 0.3 m/s on the circle",
    "circle": "yes: 0.3 m/s",
    "segment": "yes: target_speed",
    "spline": "yes: spline_speed < max_linear",
    "varying_speed": "yes on average: its mean speed is below the robot's, its peak above",
    "evasive": "yes: evade_speed < 1 (a fraction of max_linear)",
    "csv": "as the file's speeds allow",
}
DEFAULT_REWARD = {
    "distance_max": 17.0,  # the distance term's plateaus, +-17
    "distance_offset": 15.0,  # the ramp's value when the distance does not change
    "distance_slope": 25.0,  # per m the distance grows in one step
    "heading_max": 17.0,  # at gamma = 0; -17 beyond heading_limit
    "heading_offset": 16.0,  # the ramp 16 - 20.4 |gamma| ...
    "heading_slope": 20.4,  # ... per rad
    "heading_limit": math.pi / 2,  # rad: the ramp's end
    "heading_tolerance": 0.01,  # rad within which gamma counts as 0
    "reach": 400.0,  # on reaching the target region (ends the episode)
    # per step: the paper's two terms are up to +34 a step, so an agent that hovers next to the
    # target out-earns the +400 for reaching it; -34 makes every step cost (0 = the paper's values)
    "step_offset": -34.0,
    # on touching an obstacle (env.obstacles > 0), which ends the episode: more than the steps it saves cost
    "collision": -2000.0,
}


@dataclass
class TargetFollowParams:
    robot: str = "kinematic"  # kinematic (the "mathematical model") | wheeled (the "physics simulator")
    pattern: str = "mixed"  # noisy_circle | circle | segment | mixed (one of the three per episode) | csv
    path_file: str | None = None  # CSV of timed waypoints t,x,y (s, m, m) for pattern=csv
    circle_radius: float = 3.0  # m (paper: 3)
    center_range: list = field(default_factory=lambda: [2.0, 9.0])  # circle centre x_c, y_c uniform in it (m)
    noise: float = 0.1  # m: noisy_circle's uniform deviation per axis and step (paper: +-0.1)
    angle_step: float = 0.1  # rad/s: the circle's angular speed (paper: "a = a + 1 each step")
    segment_range: list = field(default_factory=lambda: [2.0, 10.0])  # m: the segment's bounds (paper: [2, 10])
    target_speed: float = 0.3  # m/s along the segment
    ctrl_dt: float = 0.1  # s per action (physics at 5 ms)
    episode_seconds: float = 120.0  # time limit (truncation)
    max_linear: float = 0.5  # m/s: the robot's speed limit (faster than the target's 0.3)
    max_angular: float = 2.0  # rad/s
    reverse: bool = False  # the action's V spans [0, max_linear]; true: [-max_linear, max_linear]
    success_radius: float = 0.5  # m: reaching the target region
    observation: str = "egocentric"  # paper: its 15 world-frame values; egocentric: 9 values in the robot's frame
    spline_waypoints: int = 8  # random waypoints (uniform in segment_range^2) a spline passes through
    spline_speed: float = 0.3  # m/s along the spline
    speed_range: list = field(default_factory=lambda: [0.5, 1.3])  # varying_speed: x max_linear, low and high
    speed_period: float = 20.0  # s: varying_speed's swing
    wander_speed: float = 0.6  # evasive: x max_linear while the robot is far
    evade_speed: float = 0.9  # evasive: x max_linear while fleeing
    evade_radius: float = 2.0  # m: the evasive target flees a robot nearer than this
    evade_turn: float = 1.0  # rad/s: the evasive target's turn rate
    path_noise: float = 0.0  # m: pattern=csv's uniform deviation per axis and step
    path_time_offset: float = 0.0  # s: pattern=csv starts at a uniform time in [0, this] of the file
    end_on_reach: bool = True  # paper: reaching the target ends the episode; false: chase on to the time
    # limit (success = reached once), so the tracking share can be measured
    reward: dict = field(default_factory=lambda: dict(DEFAULT_REWARD))  # overrides of DEFAULT_REWARD
    obstacles: int = 0  # static round obstacles per episode, placed where the target passes behind them
    # (obstacles.py); touching one ends the episode as a collision. 0: the paper's empty floor
    obstacle_radius: float = 0.4  # m
    obstacle_gap: list = field(default_factory=lambda: [0.3, 1.0])  # m between the target's path and an obstacle
    robot_radius: float = 0.12  # m: the footprint's radius, for collisions with obstacles
    lidar: dict = field(default_factory=dict)  # observation=egocentric_lidar's fan (LidarParams' keys)
    limits: ClassVar[dict[str, Key]] = {
        "obstacles": Int(ge=0),
        "obstacle_gap": List(Float(ge=0), length=2),
        "center_range": List(Float(ge=0), length=2),
        "segment_range": List(Float(gt=0), length=2),
        "speed_range": List(Float(gt=0), length=2),
        "spline_waypoints": Int(ge=2),
        **positive(
            "circle_radius",
            "target_speed",
            "ctrl_dt",
            "episode_seconds",
            "max_linear",
            "max_angular",
            "success_radius",
            "spline_speed",
            "speed_period",
            "wander_speed",
            "evade_speed",
            "evade_radius",
            "evade_turn",
            "obstacle_radius",
            "robot_radius",
        ),
        **non_negative("noise", "angle_step", "path_noise", "path_time_offset"),
    }


class TargetFollowTask(UnicycleCommands, MujocoTask):
    name = "target_follow"
    params_cls = TargetFollowParams
    obs_dim = 15  # the paper's; env.observation=egocentric has 9
    action_dim = 2
    forward_on_reset = False  # observations read qpos, qvel and the task's own arrays
    # all read when an episode starts: a curriculum can start with a slow, clean circle
    stage_params = ("pattern", "target_speed", "angle_step", "noise", "circle_radius", "center_range", "segment_range")
    ARENA = (0.0, 12.0)  # m: the evasive target stays in this square (the paper's patterns live in [2, 10])
    info_keys = {
        "reward/distance": float,
        "reward/heading": float,
        "reward/reach": float,
        "reward/step": float,
        "reward/collision": float,  # 0 without obstacles
        "success": bool,
        "distance": float,
        "pattern": int,
        "tracking_steps": int,  # steps within success_radius since the first reach
        "after_reach_steps": int,  # steps since the first reach
        "distance_sum": float,
        "path_length": float,
        "collision": bool,  # touched an obstacle (env.obstacles > 0): the episode ends, a failure
    }

    def __init__(
        self,
        params: TargetFollowParams,
        num_envs: int,
        seed: int = 0,
        nthread: int = 0,
        env_offset: int = 0,
        action_mode: str = "continuous",
        mjcf: str | None = None,
        env_ids: np.ndarray | None = None,
    ):
        p = self.p = params
        if p.robot not in ROBOTS:
            raise ConfigError("env.robot", p.robot, f"choose {' or '.join(ROBOTS)}")
        self.check_params(p)
        unknown = sorted(set(p.reward) - set(DEFAULT_REWARD))
        if unknown:
            raise ConfigError(
                f"env.reward.{unknown[0]}", p.reward[unknown[0]], f"reward constants are {', '.join(DEFAULT_REWARD)}"
            )
        self.rw = {k: float(v) for k, v in {**DEFAULT_REWARD, **p.reward}.items()}
        if p.observation not in OBSERVATIONS:
            raise ConfigError("env.observation", p.observation, f"choose {' or '.join(OBSERVATIONS)}")
        self.lidar_params = self._lidar_params(p)
        self.obs_dim = OBSERVATIONS[p.observation] + (self.lidar_params.policy_beams if self.lidar_params else 0)
        self.mjcf = mjcf or f"diffdrive_{p.robot}.xml"
        model = load_mjcf(self.mjcf)  # checked first: a missing or broken file is one sentence
        if self.lidar_params is not None or p.obstacles:
            path = self.mjcf if str(self.mjcf).startswith("/") else MJCF_DIR / self.mjcf
            model = with_obstacles(path, p.obstacles, p.obstacle_radius)
        self._bind_model(model)
        self.frame_skip = max(1, round(p.ctrl_dt / model.opt.timestep))
        self.dt = self.frame_skip * model.opt.timestep  # the control step as simulated
        self.max_steps = max(1, int(round(p.episode_seconds / p.ctrl_dt)))
        super().__init__(model, num_envs, seed, nthread, env_offset, action_mode, env_ids)
        n = self.num_envs
        self.mocap_pos = self.batch.bind("mocap_pos")
        # each episode's target path, drawn at reset
        self.pattern = np.zeros(n, np.int64)
        self.center = np.zeros((n, 2))
        self.radius = np.zeros(n)
        self.phase = np.zeros(n)
        self.angular_speed = np.zeros(n)
        self.noise = np.zeros(n)  # 0 unless the episode's pattern is noisy_circle
        self.seg_axis = np.zeros(n, np.int64)
        self.seg_offset = np.zeros(n)
        self.seg_start = np.zeros(n)
        self.seg_direction = np.ones(n)
        self.seg_lo = np.zeros(n)
        self.seg_hi = np.ones(n)
        self.seg_speed = np.zeros(n)
        self.target = np.zeros((n, 2))
        self.target_before = np.zeros((n, 2))  # a step earlier: its motion, for the egocentric observation
        self.distance = np.zeros(n)
        m = (p.spline_waypoints - 1) * 16 + 1  # paths.SPLINE_SAMPLES per piece
        self.spline = np.zeros((n, m, 2))  # spline and varying_speed: the polyline and its arc length
        self.spline_arc = np.zeros((n, m))
        self.speed_phase = np.zeros(n)
        self.evade_heading = np.zeros(n)  # evasive: the target's walking direction
        self.time_offset = np.zeros(n)  # csv: where in the file the episode starts (s)
        self.reached = np.zeros(n, bool)
        self.tracking_steps = np.zeros(n, np.int64)
        self.after_reach_steps = np.zeros(n, np.int64)
        self.distance_sum = np.zeros(n)
        self.path_length = np.zeros(n)
        self._obs = np.zeros((n, self.obs_dim), np.float32)
        self._obstacle_mocap = np.array(
            [int(model.body_mocapid[model.body(f"obstacle_{k}").id]) for k in range(p.obstacles)], np.int64
        )
        self.obstacle_center = np.full((n, p.obstacles, 2), PARKED)
        self.collided = np.zeros(n, bool)
        self.lidar = None
        self.scan = np.zeros((n, 0))
        if self.lidar_params is not None:
            groups = np.zeros(6, np.uint8)
            groups[OBSTACLE_GROUP] = 1
            robot = int(model.body("robot").id)
            self.lidar = Lidar(self.lidar_params, self.batch, LIDAR_HEIGHT, groups, robot, key="env.lidar")
            self.scan = np.full((n, self.lidar_params.beams), np.inf)

    @staticmethod
    def _lidar_params(p: TargetFollowParams) -> LidarParams | None:
        if p.observation != "egocentric_lidar":
            if p.lidar:
                raise ConfigError("env.lidar", dict(p.lidar), "only observation=egocentric_lidar has a LiDAR")
            return None
        check_section("env.lidar.", p.lidar, dataclass_keys(LidarParams), owner="env.lidar")
        return LidarParams(**p.lidar)

    # ---- configuration -------------------------------------------------------
    def check_params(self, p: TargetFollowParams) -> None:
        if p.pattern not in PATTERN_CHOICES:
            raise ConfigError("env.pattern", p.pattern, f"choose {', '.join(PATTERN_CHOICES)}")
        if p.pattern == "csv" and not p.path_file:
            raise ConfigError(
                "env.path_file", p.path_file, "pattern=csv needs a CSV file of timed waypoints (header t,x,y)"
            )
        # obstacles are placed per episode along the path: with them no two episodes are the same case
        fixed_csv = p.pattern == "csv" and p.path_noise == 0 and p.path_time_offset == 0 and p.obstacles == 0
        self.fixed_case = (
            f"the CSV path {p.path_file} (no path_noise, no path_time_offset, no obstacles)" if fixed_csv else ""
        )
        if p.path_file and getattr(self, "_path_source", None) != p.path_file:
            self.path: WaypointPath | None = load_waypoints(p.path_file)
            self._path_source = p.path_file
        elif not p.path_file:
            self.path = None
        # (each number's range is declared in TargetFollowParams.limits; here, what relates two of them)
        self._lidar_params(p)  # env.lidar's keys, and only beside observation=egocentric_lidar
        if p.obstacles and p.pattern in PATH_FREE:
            raise ConfigError(
                "env.obstacles",
                p.obstacles,
                f"obstacles are placed along the target's path; pattern={p.pattern} "
                f"has none known ahead (choose a pattern other than {', '.join(PATH_FREE)}, or obstacles=0)",
            )
        if p.obstacle_gap[0] > p.obstacle_gap[1]:
            raise ConfigError("env.obstacle_gap", list(p.obstacle_gap), "expected [low, high] in m with low <= high")
        if p.speed_range[0] > p.speed_range[1]:
            raise ConfigError("env.speed_range", list(p.speed_range), "expected [low, high] with low <= high")
        for key, value, strict in (("center_range", p.center_range, False), ("segment_range", p.segment_range, True)):
            if value[0] >= value[1] if strict else value[0] > value[1]:
                relation = "<" if strict else "<="
                raise ConfigError(f"env.{key}", value, f"expected [low, high] in m with low {relation} high")

    def _bind_model(self, model: mujoco.MjModel) -> None:
        """Actuator, joint and body indices the task uses, with one sentence if the file lacks them."""
        need = (
            "actuators forward, lateral, turn, joints x, y, yaw"
            if self.p.robot == "kinematic"
            else "actuators wheel_left, wheel_right, a free joint root, geom tyre_left, bodies wheel_left, wheel_right"
        )
        try:
            self._target_mocap = int(model.body_mocapid[model.body("target").id])
            if self.p.robot == "kinematic":
                self._act = [model.actuator(a).id for a in ("forward", "lateral", "turn")]
                self._qpos_adr = [int(model.joint(j).qposadr[0]) for j in ("x", "y", "yaw")]
                self._dof_adr = [int(model.joint(j).dofadr[0]) for j in ("x", "y", "yaw")]
            else:
                self._act = [model.actuator(a).id for a in ("wheel_left", "wheel_right")]
                root = model.joint("root")
                if root.type[0] != mujoco.mjtJoint.mjJNT_FREE:
                    raise KeyError("root")
                self._qpos_adr, self._dof_adr = int(root.qposadr[0]), int(root.dofadr[0])
                self.wheel_radius = float(model.geom("tyre_left").size[0])
                self.track = float(abs(model.body("wheel_left").pos[1] - model.body("wheel_right").pos[1]))
        except KeyError:
            raise ConfigError(
                "env.mjcf",
                self.mjcf,
                f"a {self.p.robot} target_follow robot needs {need} and a mocap "
                f"body target (see envs_mjcf/diffdrive_{self.p.robot}.xml)",
            ) from None
        if self._target_mocap < 0:
            raise ConfigError("env.mjcf", self.mjcf, "the body target must be a mocap body")

    # ---- robot state -----------------------------------------------------
    def robot_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """World-frame position (n, 3), quaternion w, x, y, z (n, 4), linear and angular velocity (n, 3 each)."""
        n = self.num_envs
        if self.p.robot == "kinematic":
            (ix, iy, iyaw), (dx, dy, dyaw) = self._qpos_adr, self._dof_adr
            yaw = self.qpos[:, iyaw]
            zero = np.zeros(n)
            pos = np.stack([self.qpos[:, ix], self.qpos[:, iy], zero], axis=1)
            quat = np.stack([np.cos(yaw / 2), zero, zero, np.sin(yaw / 2)], axis=1)
            lin = np.stack([self.qvel[:, dx], self.qvel[:, dy], zero], axis=1)
            ang = np.stack([zero, zero, self.qvel[:, dyaw]], axis=1)
            return pos, quat, lin, ang
        a, d = self._qpos_adr, self._dof_adr
        pos = self.qpos[:, a : a + 3].copy()
        quat = self.qpos[:, a + 3 : a + 7].copy()
        lin = self.qvel[:, d : d + 3].copy()  # a free joint's linear velocity is in the world frame
        ang = _rotate(quat, self.qvel[:, d + 3 : d + 6])  # its angular velocity is in the body frame
        return pos, quat, lin, ang

    def robot_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Position (n, 2) and heading (n,) in the world."""
        if self.p.robot == "kinematic":
            ix, iy, iyaw = self._qpos_adr
            return np.stack([self.qpos[:, ix], self.qpos[:, iy]], axis=1), self.qpos[:, iyaw].copy()
        a = self._qpos_adr
        w, x, y, z = (self.qpos[:, a + 3 + k] for k in range(4))
        return self.qpos[:, a : a + 2].copy(), np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))

    # ---- the target --------------------------------------------------------
    def _reset_targets(self, ids: np.ndarray) -> None:
        """Draw each episode's pattern and its parameters: a fixed number of draws per stream, so
        the draws do not depend on the pattern or on the other envs."""
        p = self.p
        for stream in ("pattern", "target", "target_noise"):
            self.streams.restart(stream, ids, self.episodes[ids])
        choice = self.streams.uniform("pattern", ids, 1)[:, 0]
        if p.pattern in ("mixed", "hard", "all"):
            family = {"mixed": MIXED, "hard": HARD, "all": MIXED + HARD}[p.pattern]
            names = np.array(family)[np.minimum((choice * len(family)).astype(np.int64), len(family) - 1)]
            self.pattern[ids] = [PATTERN_IDS[s] for s in names]
        else:
            self.pattern[ids] = PATTERN_IDS[p.pattern]
        u = self.streams.uniform("target", ids, 7)
        lo, hi = p.center_range
        self.center[ids] = lo + (hi - lo) * u[:, :2]
        self.radius[ids] = p.circle_radius
        self.phase[ids] = 2 * np.pi * u[:, 2]
        self.angular_speed[ids] = p.angle_step
        self.noise[ids] = np.where(self.pattern[ids] == PATTERN_IDS["noisy_circle"], p.noise, 0.0)
        self.noise[ids] = np.where(self.pattern[ids] == PATTERN_IDS["csv"], p.path_noise, self.noise[ids])
        slo, shi = p.segment_range
        self.seg_lo[ids], self.seg_hi[ids] = slo, shi
        self.seg_axis[ids] = (u[:, 3] >= 0.5).astype(np.int64)
        self.seg_start[ids] = slo + (shi - slo) * u[:, 4]
        self.seg_direction[ids] = np.where(u[:, 5] < 0.5, -1.0, 1.0)
        self.seg_offset[ids] = slo + (shi - slo) * u[:, 6]
        self.seg_speed[ids] = p.target_speed
        self._reset_hard_families(ids)
        self._move_targets(ids, np.zeros(len(ids)))

    def _reset_hard_families(self, ids: np.ndarray) -> None:
        """The spline (and varying_speed) waypoints and speed phase, the evasive target's start, the CSV's
        time offset: drawn from their own streams, so the paper's patterns draw exactly as before."""
        p = self.p
        for stream in ("spline", "evade"):
            self.streams.restart(stream, ids, self.episodes[ids])
        u = self.streams.uniform("spline", ids, 2 * p.spline_waypoints + 2)
        lo, hi = p.segment_range
        waypoints = lo + (hi - lo) * u[:, : 2 * p.spline_waypoints].reshape(len(ids), -1, 2)
        self.spline[ids], self.spline_arc[ids] = spline_polyline(waypoints)
        self.speed_phase[ids] = 2 * np.pi * u[:, -2]
        self.time_offset[ids] = p.path_time_offset * u[:, -1]
        e = self.streams.uniform("evade", ids, 3)
        evasive = self.pattern[ids] == PATTERN_IDS["evasive"]
        self.evade_heading[ids] = 2 * np.pi * e[:, 2]
        start = lo + (hi - lo) * e[:, :2]
        self.target[ids] = np.where(evasive[:, None], start, self.target[ids])
        self.reached[ids] = False
        self.tracking_steps[ids] = 0
        self.after_reach_steps[ids] = 0
        self.distance_sum[ids] = 0.0
        self.path_length[ids] = 0.0

    def clean_target(self, ids: np.ndarray, t: np.ndarray) -> np.ndarray:
        """(m, 2): where the targets of envs ``ids`` are at episode times ``t``, without the noise."""
        out = np.zeros((len(ids), 2))
        pattern = self.pattern[ids]
        circle = np.flatnonzero(pattern <= PATTERN_IDS["circle"])
        if len(circle):
            rows = ids[circle]
            out[circle] = circle_points(
                self.center[rows], self.radius[rows], self.phase[rows], self.angular_speed[rows], t[circle]
            )
        segment = np.flatnonzero(pattern == PATTERN_IDS["segment"])
        if len(segment):
            rows = ids[segment]
            out[segment] = segment_points(
                self.seg_axis[rows],
                self.seg_offset[rows],
                self.seg_start[rows],
                self.seg_direction[rows],
                self.seg_lo[rows],
                self.seg_hi[rows],
                self.seg_speed[rows],
                t[segment],
            )
        waypoints = np.flatnonzero(pattern == PATTERN_IDS["csv"])
        if len(waypoints):
            out[waypoints] = self.path.at(t[waypoints] + self.time_offset[ids[waypoints]])
        p = self.p
        spline = np.flatnonzero(pattern == PATTERN_IDS["spline"])
        if len(spline):
            rows = ids[spline]
            out[spline] = along_polyline(self.spline[rows], self.spline_arc[rows], p.spline_speed * t[spline])
        varying = np.flatnonzero(pattern == PATTERN_IDS["varying_speed"])
        if len(varying):
            rows = ids[varying]
            lo, hi = (f * p.max_linear for f in p.speed_range)
            walked = varying_distance(t[varying], (lo + hi) / 2, (hi - lo) / 2, p.speed_period, self.speed_phase[rows])
            out[varying] = along_polyline(self.spline[rows], self.spline_arc[rows], walked)
        evasive = np.flatnonzero(pattern == PATTERN_IDS["evasive"])
        if len(evasive):
            out[evasive] = self.target[ids[evasive]]  # integrated step by step in _evade
        return out

    def _evade(self, ids: np.ndarray) -> None:
        """One control step of the evasive targets among ``ids``: wander (a random turn rate), flee a
        robot within evade_radius (turn away from it at evade_turn and speed up), turn back into the arena
        near its edge."""
        p = self.p
        rows = ids[self.pattern[ids] == PATTERN_IDS["evasive"]]
        if not len(rows):
            return
        pos, _ = self.robot_pose()
        away = self.target[rows] - pos[rows]
        fleeing = np.hypot(away[:, 0], away[:, 1]) < p.evade_radius
        lo, hi = self.ARENA
        margin = 1.0
        outside = ((self.target[rows] < lo + margin) | (self.target[rows] > hi - margin)).any(axis=1)
        centre = (lo + hi) / 2 - self.target[rows]
        wanted = np.where(outside, np.arctan2(centre[:, 1], centre[:, 0]), np.arctan2(away[:, 1], away[:, 0]))
        error = np.mod(wanted - self.evade_heading[rows] + np.pi, 2 * np.pi) - np.pi
        steer = np.clip(error / self.dt, -p.evade_turn, p.evade_turn)
        wander = (self.streams.uniform("evade", rows, 1)[:, 0] * 2 - 1) * p.evade_turn
        turn = np.where(fleeing | outside, steer, wander)
        self.evade_heading[rows] += turn * self.dt
        speed = np.where(fleeing, p.evade_speed, p.wander_speed) * p.max_linear
        step = (
            speed[:, None] * self.dt * np.stack([np.cos(self.evade_heading[rows]), np.sin(self.evade_heading[rows])], 1)
        )
        self.target[rows] = np.clip(self.target[rows] + step, lo, hi)

    def _move_targets(self, ids: np.ndarray, t: np.ndarray, advance: bool = False) -> None:
        """Put the targets of ``ids`` where they are at episode times ``t``; ``advance``: a control step
        passed (the evasive targets take theirs)."""
        self.target_before[ids] = self.target[ids]
        if advance:
            self._evade(ids)
        jitter = (self.streams.uniform("target_noise", ids, 2) * 2.0 - 1.0) * self.noise[ids, None]
        self.target[ids] = self.clean_target(ids, t) + jitter
        self.mocap_pos[ids, self._target_mocap, :2] = self.target[ids]

    # ---- episodes ------------------------------------------------------------
    def _reset_sims(self, ids: np.ndarray) -> None:
        # the robot starts at (0, 0) facing +x at rest: MuJoCo's reset state of both models
        self._reset_targets(ids)
        self.target_before[ids] = self.target[ids]
        pos, yaw = self.robot_pose()
        self.distance[ids] = np.linalg.norm(self.target[ids] - pos[ids], axis=1)
        self.collided[ids] = False
        if self.p.obstacles:
            self._place_obstacles(ids, pos[ids])
        if self.lidar is not None:
            self.batch.forward(ids=ids)  # the obstacles moved: the rays must find them where they now stand
            self.scan[ids] = self.lidar.scan(pos[ids], yaw[ids], ids)[0]

    def _place_obstacles(self, ids: np.ndarray, start: np.ndarray) -> None:
        """Each obstacle where the target will pass behind it: at a moment drawn in [5 s, 60 s] of its path
        (their own stream: the other draws stay as they were)."""
        p, k = self.p, self.p.obstacles
        self.streams.restart("obstacles", ids, self.episodes[ids])
        u = self.streams.uniform("obstacles", ids, 2 * k)
        times = 5.0 + (min(60.0, p.episode_seconds) - 5.0) * u[:, :k]
        points = self.clean_target(np.repeat(ids, k), times.ravel()).reshape(len(ids), k, 2)
        lo, hi = p.obstacle_gap
        gap = lo + (hi - lo) * u[:, k:]
        centres = place_obstacles(points, start, p.obstacle_radius, gap, start_clearance=p.robot_radius + 0.5)
        self.obstacle_center[ids] = centres
        self.mocap_pos[ids[:, None], self._obstacle_mocap[None, :], :2] = centres

    def wheel_speeds(self, cmd: np.ndarray) -> np.ndarray:
        """(n, 2) wheel speeds (left, right) in rad/s for (V, W): the diff-drive kinematics."""
        half = cmd[:, 1] * self.track / 2
        return np.stack([cmd[:, 0] - half, cmd[:, 0] + half], axis=1) / self.wheel_radius

    def _simulate(self, action: np.ndarray):
        rw = self.rw
        cmd = self.commands(action)
        if self.p.robot == "kinematic":
            forward, lateral, turn = self._act
            self.ctrl[:, forward] = cmd[:, 0]
            self.ctrl[:, lateral] = 0.0
            self.ctrl[:, turn] = cmd[:, 1]
        else:
            self.ctrl[:, self._act] = self.wheel_speeds(cmd)
        before, _ = self.robot_pose()
        self.physics_step(self.frame_skip)
        self._move_targets(self._all, (self.steps + 1) * self.dt, advance=True)
        pos, yaw = self.robot_pose()
        self.path_length += np.hypot(*(pos - before).T)
        offset = self.target - pos
        distance = np.hypot(offset[:, 0], offset[:, 1])
        r_distance = self.distance_reward(distance - self.distance)
        gamma = np.mod(np.arctan2(offset[:, 1], offset[:, 0]) - yaw + np.pi, 2 * np.pi) - np.pi
        r_heading = self.heading_reward(gamma)
        inside = distance < self.p.success_radius
        first = inside & ~self.reached
        self.after_reach_steps += self.reached
        self.tracking_steps += self.reached & inside
        self.reached |= inside
        self.distance_sum += distance
        hit = np.zeros(self.num_envs, bool)
        if self.p.obstacles:
            hit = obstacle_gaps(self.obstacle_center, pos, self.p.obstacle_radius) < self.p.robot_radius
            self.collided |= hit
        if self.lidar is not None:
            self.scan = self.lidar.scan(pos, yaw)[0]
        success = (inside if self.p.end_on_reach else self.reached.copy()) & ~self.collided
        r_reach = rw["reach"] * first
        self.distance = distance
        r_step = np.full(self.num_envs, rw["step_offset"])
        reward = r_distance + r_heading + r_reach + r_step
        r_collision = rw["collision"] * hit
        if self.p.obstacles:  # (without them the sum stays the paper's, bit for bit)
            reward = reward + r_collision
        info = {
            "reward/distance": r_distance,
            "reward/heading": r_heading,
            "reward/reach": r_reach,
            "reward/step": r_step,
            "reward/collision": r_collision,
            "success": success,
            "distance": distance.copy(),
            "pattern": self.pattern.copy(),
            "tracking_steps": self.tracking_steps.copy(),
            "after_reach_steps": self.after_reach_steps.copy(),
            "distance_sum": self.distance_sum.copy(),
            "path_length": self.path_length.copy(),
            "collision": hit,
        }
        terminated = inside.copy() if self.p.end_on_reach else np.zeros(self.num_envs, bool)
        return reward, terminated | hit, info

    def distance_reward(self, growth: np.ndarray) -> np.ndarray:
        """The distance term for the change d_new - d_old (m, > 0 when the target gets farther)."""
        rw = self.rw
        ramp = rw["distance_offset"] - rw["distance_slope"] * growth
        return np.clip(ramp, -rw["distance_max"], rw["distance_max"])

    def heading_reward(self, gamma: np.ndarray) -> np.ndarray:
        """The heading term for the heading error ``gamma`` (rad, in (-pi, pi])."""
        rw = self.rw
        g = np.abs(gamma)
        ramp = rw["heading_offset"] - rw["heading_slope"] * g
        out = np.where(g < rw["heading_limit"], ramp, -rw["heading_max"])
        return np.where(g <= rw["heading_tolerance"], rw["heading_max"], out)

    def _observe(self) -> np.ndarray:
        if self.p.observation.startswith("egocentric"):
            return self._observe_egocentric()
        pos, quat, lin, ang = self.robot_state()
        obs = np.empty((self.num_envs, self.obs_dim), np.float32)  # fresh: the last one may live on in a TensorDict
        obs[:, 0:3] = pos
        obs[:, 3:7] = quat
        obs[:, 7:10] = lin
        obs[:, 10:13] = ang
        obs[:, 13:15] = self.target
        self._obs = obs
        return obs

    def _observe_egocentric(self) -> np.ndarray:
        """What the paper's 15 values imply, computed for the policy: the target's offset in the
        robot's frame and its distance (/ 10 m), sin and cos of the heading error, the robot's
        speed and yaw rate (/ their limits), and the target's velocity in the robot's frame (m/s)."""
        pos, yaw = self.robot_pose()
        _, _, lin, ang = self.robot_state()
        c, s = np.cos(yaw), np.sin(yaw)
        off = self.target - pos
        vel = (self.target - self.target_before) / self.dt
        gamma = np.arctan2(off[:, 1], off[:, 0]) - yaw
        obs = np.empty((self.num_envs, self.obs_dim), np.float32)
        obs[:, 0] = (c * off[:, 0] + s * off[:, 1]) / FAR
        obs[:, 1] = (-s * off[:, 0] + c * off[:, 1]) / FAR
        obs[:, 2] = np.hypot(off[:, 0], off[:, 1]) / FAR
        obs[:, 3], obs[:, 4] = np.sin(gamma), np.cos(gamma)
        obs[:, 5] = (c * lin[:, 0] + s * lin[:, 1]) / self.p.max_linear
        obs[:, 6] = ang[:, 2] / self.p.max_angular
        obs[:, 7] = c * vel[:, 0] + s * vel[:, 1]
        obs[:, 8] = -s * vel[:, 0] + c * vel[:, 1]
        if self.lidar is not None:
            obs[:, 9:] = self.lidar.observe(self.scan)
        self._obs = obs
        return obs

    # ---- policy.json -------------------------------------------------------
    def observation_fields(self) -> list[dict]:
        if not self.p.observation.startswith("egocentric"):
            world = "in the world frame (x, y; z up)"
            return [
                {"name": "position", "size": 3, "unit": "m", "scaling": f"the robot's base {world}"},
                {"name": "orientation", "size": 4, "unit": "", "scaling": "the base's quaternion (w, x, y, z)"},
                {"name": "linear_velocity", "size": 3, "unit": "m/s", "scaling": world},
                {"name": "angular_velocity", "size": 3, "unit": "rad/s", "scaling": world},
                {"name": "target", "size": 2, "unit": "m", "scaling": f"the target's position {world}"},
            ]
        frame = "in the robot's frame (x ahead, y left)"
        return [
            {"name": "target_x", "size": 1, "unit": "m", "scaling": f"/ target_scale_m, {frame}"},
            {"name": "target_y", "size": 1, "unit": "m", "scaling": f"/ target_scale_m, {frame}"},
            {"name": "target_distance", "size": 1, "unit": "m", "scaling": "/ target_scale_m"},
            {"name": "heading_error_sin", "size": 1, "unit": "", "scaling": "sin of the target's bearing"},
            {"name": "heading_error_cos", "size": 1, "unit": "", "scaling": "cos of the target's bearing"},
            {"name": "v", "size": 1, "unit": "m/s", "scaling": "/ max_linear (forward speed, odometry)"},
            {"name": "w", "size": 1, "unit": "rad/s", "scaling": "/ max_angular (yaw rate, odometry)"},
            {"name": "target_vx", "size": 1, "unit": "m/s", "scaling": f"the target's own velocity {frame}"},
            {"name": "target_vy", "size": 1, "unit": "m/s", "scaling": f"the target's own velocity {frame}"},
            *([self.lidar.field()] if self.lidar is not None else []),
        ]

    def adapter_params(self) -> dict:
        if not self.p.observation.startswith("egocentric"):
            return {}  # the paper's world-frame observation: nothing to adapt, the robot gives it as is
        return {
            "task": "target_follow",
            "target_scale_m": FAR,
            "max_linear": float(self.p.max_linear),
            "max_angular": float(self.p.max_angular),
            **({"lidar": self.lidar.interface()} if self.lidar is not None else {}),
        }

    def robot_sensors(self) -> list[dict]:
        """What each sim's robot senses, as torchrl_nav.deploy's TargetFollowAdapter takes it: the target's
        position and velocity in the robot's frame (a tracker's output) and odometry."""
        pos, yaw = self.robot_pose()
        _, _, lin, ang = self.robot_state()
        target = to_frame(self.target - pos, yaw)
        target_vel = to_frame((self.target - self.target_before) / self.dt, yaw)
        v = to_frame(lin[:, :2], yaw)[:, 0]
        rows = [
            {"target": target[i], "target_velocity": target_vel[i], "velocity": (v[i], ang[i, 2])}
            for i in range(self.num_envs)
        ]
        if self.lidar is not None:
            beams = self.lidar.scan_geometry()
            for i, row in enumerate(rows):
                row.update(ranges=self.scan[i], **beams)
        return rows

    # ---- evaluation ------------------------------------------------------
    headline_metric = "success"

    def episode_metrics(self, info):
        out = super().episode_metrics(info)
        out["final_distance_m"] = np.asarray(info["distance"], np.float64)
        length = np.maximum(info["episode_length"], 1)
        if self.p.end_on_reach:
            out["time_to_target_s"] = np.where(info["success"], info["episode_length"] * self.dt, np.nan)
        else:  # the first reach happened after_reach_steps before the end
            first = info["episode_length"] - info["after_reach_steps"]
            out["time_to_target_s"] = np.where(info["success"], first * self.dt, np.nan)
            # the share of the steps after the first reach spent within the target region
            after = info["after_reach_steps"]
            out["tracking_share"] = np.where(after > 0, info["tracking_steps"] / np.maximum(after, 1), np.nan)
        out["mean_distance_m"] = info["distance_sum"] / length
        out["path_length_m"] = info["path_length"]
        if self.p.obstacles:
            out["collision"] = np.asarray(info["collision"], np.float64)
        return out

    # ---- scene -----------------------------------------------------------
    def scene_state(self) -> dict[str, np.ndarray]:
        """World-frame state for the Rerun scene recorder and the viewer."""
        pos, yaw = self.robot_pose()
        return {
            "robot_pos": pos,
            "robot_yaw": yaw,
            "target_pos": self.target.copy(),
            "distance": self.distance.copy(),
            "pattern": self.pattern.copy(),
            "pattern_names": PATTERNS,
            "success_radius": self.p.success_radius,
            "ctrl": np.asarray(self.ctrl).copy(),
        }

    @classmethod
    def scene_blueprint(cls):
        from torchrl_nav.tasks.target_follow.scene import target_follow_blueprint

        return target_follow_blueprint()

    def log_scene(self, recorder, rows, agents=None) -> None:
        from torchrl_nav.tasks.target_follow.scene import (
            log_target_follow_scene,  # rerun only when recording
        )

        per_env = ("robot_pos", "robot_yaw", "target_pos", "distance", "pattern", "ctrl")
        state = {k: (v[rows] if k in per_env else v) for k, v in self.scene_state().items()}
        state["episode"] = self.episodes[rows]
        if self.p.robot == "wheeled":  # its ctrl are the commanded wheel speeds (left, right)
            state["wheel_speeds"] = np.asarray(self.ctrl)[rows][:, self._act]
        else:  # the wheel speeds the current forward speed and yaw rate need
            if not hasattr(self, "wheel_radius"):  # the kinematic model's wheels are viewer geoms, not joints
                try:
                    left, right = self.model.geom("wheel_left"), self.model.geom("wheel_right")
                    self.wheel_radius = float(left.size[0])
                    self.track = float(abs(left.pos[1] - right.pos[1]))
                except KeyError:  # a model without them: diffdrive_wheeled.xml's r and b
                    self.wheel_radius, self.track = 0.033, 0.16
            _, _, lin, ang = self.robot_state()
            _, yaw = self.robot_pose()
            forward = np.cos(yaw) * lin[:, 0] + np.sin(yaw) * lin[:, 1]
            state["wheel_speeds"] = self.wheel_speeds(np.stack([forward, ang[:, 2]], axis=1)[rows])
        state["success_radius"] = self.p.success_radius
        log_target_follow_scene(recorder, state, agents)


def _rotate(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (n, 3) by unit quaternions ``quat`` (n, 4; w, x, y, z)."""
    w, q = quat[:, :1], quat[:, 1:]
    t = 2.0 * np.cross(q, v)
    return v + w * t + np.cross(q, t)
