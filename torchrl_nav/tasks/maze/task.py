"""maze: a LiDAR diff-drive student learns to exit mazes by following a right-hand expert
(docs/papers/maze_imitation.md).

The maze (generator.py) is generated per episode (seeded; train and test sets disjoint by seed) or
read from a text file (``env.maze_file``).  The student is the Turtlebot3-Waffle-sized base of
envs_mjcf/turtlebot3_waffle.xml (footprint circle 0.21 m, 0.26 m/s, 1.82 rad/s) driven by (v, w)
through MuJoCo's velocity servos; its position is the footprint centre, where the LiDAR sits.  The
corridors are 1.0 m wide by default (2.4 robot diameters: room to turn in place and to cut a
corner), walls 0.1 m thick.  The expert (torchrl_nav/tasks/maze/right_hand.py) walks the maze cell to
cell by the right-hand rule and waits for the student:

    expert speed = expert_speed * clip(1 - d / expert_stop_distance, 0, 1)    (0.2 m/s, 0.8 m)

with d the student-expert distance after the student's move.  C_max (``max_expert_distance``) is
1.0 m: the paper gives 0.3 in its own, unstated units; we scale it to the corridor, about one cell
pitch (1.1 m), so the expert leads by at most a cell and the student sees where it turns.  The
expert stops at 0.8 m, short of C_max, so a student that falls behind is waited for and only one
that moves away from the expert (e.g. turns into another corridor) breaks the C_max rule.  The
LiDAR does not see the expert (it is a marker in group 3).

Observation (the paper's final 33 values): the 25 ranges of a 180-degree forward fan (0.12-3.5 m,
divided by 3.5), then v, w, sin v, cos v, sin w, cos w, v', w', where v and w are the measured speed
along the heading and yaw rate as fractions of the speed limits (so the sines and cosines see a
range of about one radian) and v', w' their change over the last control step as fractions of the
limits (acceleration x ctrl_dt / limit).  It holds nothing about the expert: ``mode=solo`` has the
same observation, so a student trained following the expert runs alone.

An episode ends (terminated) when
  exit      the student's centre is past the inner face of the outer wall in the exit gap (success);
  stall     the sum of every fourth of the last 20 measured |v| (5 values, the latest included) is
            below stop_speed = 0.01 m/s, the paper's "sum is 0" for a servo that never reads exactly 0;
  collision the closest LiDAR return is below the robot's radius (the paper's rule), or, since a
            forward fan is blind behind, the footprint circle overlaps a wall (exact circle-box test);
  lost      (follow_expert only) the student is farther than C_max from the expert;
and is truncated at ``episode_seconds``.  stall, collision and lost are failures (isdone = 1).

Reward, per control step of 0.1 s (SI units; weights in conf/env/maze.yaml), each term in info:
  reward/dist      1.0 x the distance from the student's start to its position (m)
  reward/lid_rot   1.0 x (mean of the 5 central beams, misses read as range_max, - corridor width)
  reward/speed     1.0 x v (m/s)
  reward/turn      0.0015 x w^2
  reward/impasse   0.3 x impasse, impasse = +0.5 when stopped (sum of |v| over the last 5 steps
                   below stop_speed) and turning (sum of |w| over them above turn_speed = 0.05 rad/s),
                   -0.5 when stopped and not turning, else 0
  reward/finish    10 on reaching the exit
  reward/heading   -0.8 x rot_e, the absolute heading difference of student and expert (rad)
  reward/distance  -1.0 x C, the student-expert distance (m)
  reward/failure   -1.5 on a failure stop
In ``mode=solo`` there is no C_max stop and the heading and distance terms are 0; success is
reaching the exit.  The expert still walks as a ghost at full speed (scenes only).  Evaluation
episodes (``eval_params``) draw unseen test-set mazes.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from torchrl_nav.envs.task import MJCF_DIR, MujocoTask, load_mjcf
from torchrl_nav.errors import ConfigError
from torchrl_nav.schema import (
    Float,
    Int,
    Key,
    List,
    check_section,
    dataclass_keys,
    positive,
)
from torchrl_nav.sim.geometry2d import Shapes, clearance, wrap_angle
from torchrl_nav.sim.lidar import Lidar, LidarParams
from torchrl_nav.sim.planar_base import PlanarBase
from torchrl_nav.tasks.maze.generator import (
    LIDAR_GROUPS,
    OUTWARD,
    PARK,
    PARKED_GROUP,
    SETS,
    build_maze_model,
    check_grid,
    edge_grid,
    edge_slot_centers,
    edge_slot_halves,
    generate_mazes,
    load_maze_file,
    maze_seed,
    ring_side,
)
from torchrl_nav.tasks.maze.right_hand import (
    PathLeader,
    RightHandExpert,
    max_path_blocks,
)

MODES = ("follow_expert", "solo")
TERMS = ("dist", "lid_rot", "speed", "turn", "impasse", "finish", "heading", "distance", "failure")
DEFAULT_REWARD = {
    "dist": 1.0,
    "lid_rot": 1.0,
    "speed": 1.0,
    "turn": 0.0015,
    "impasse": 0.3,
    "impasse_value": 0.5,
    "finish": 10.0,
    "heading": -0.8,
    "distance": -1.0,
    "failure": -1.5,
}
DEFAULT_LIDAR = {
    "beams": 25,
    "fov": math.pi,
    "range_min": 0.12,
    "range_max": 3.5,
    "policy_beams": 25,
    "scale": "linear",
}
EXIT_FAR = 50.0  # m: the exit region reaches this far out of the maze
CENTRAL_BEAMS = 5


TURN_ALLOWANCE = 1.3  # the walk's time over its straight-line time at full speed (turns, slowing at corners)
DEFAULT_EPISODE_SECONDS = 400.0


@dataclass
class MazeParams:
    mode: str = "follow_expert"  # follow_expert (the paper's training) | solo (no expert)
    maze_file: str | None = None  # a text maze (generator.py); replaces the generator
    maze_set: str = "train"  # train (even maze seeds) | test (odd maze seeds)
    cells: list = field(default_factory=lambda: [5, 5])  # columns, rows of generated mazes
    max_cells: list | None = None  # the wall-slot budget (default: cells); a curriculum may grow cells to it
    corridor: float = 1.0  # m, corridor (cell) width
    wall_thickness: float = 0.1  # m
    wall_height: float = 0.3  # m (above the 0.172-m scan plane)
    loops: float = 0.0  # fraction of the standing interior walls removed (0: perfect mazes)
    start_distance: float = 0.5  # start >= this x the largest passage distance from the exit
    cell_size: float | None = None  # m per character of a text maze (default: corridor)
    lidar: dict = field(default_factory=dict)  # LidarParams overrides of DEFAULT_LIDAR
    ctrl_dt: float = 0.1  # s per action (physics 0.02 s)
    episode_seconds: float = DEFAULT_EPISODE_SECONDS  # time limit (truncation); a text maze's default grows to fit it
    max_linear: float = 0.26  # m/s (Turtlebot3 Waffle)
    max_angular: float = 1.82  # rad/s
    reverse: bool = False  # the action's v spans [0, max_linear]; true: [-max_linear, max_linear]
    robot_radius: float = 0.21  # m, the footprint's half-diagonal
    label_lookahead: float = 0.5  # m: the imitation label pursues the walk this far beyond the student
    max_expert_distance: float = 1.0  # C_max (m): farther from the expert ends the episode (follow_expert)
    expert_speed: float = 0.2  # m/s, the expert's walking speed with the student close
    expert_stop_distance: float = 0.8  # m: the expert stands still when the student is this far
    stall_steps: int = 20  # the stall rule's window (steps) ...
    stall_stride: int = 4  # ... of which every fourth speed is summed
    stop_speed: float = 0.01  # m/s: a sum of |v| below this is "0" (stall and impasse)
    impasse_steps: int = 5  # the impasse term's window (steps)
    turn_speed: float = 0.05  # rad/s: a sum of |w| above this is "turning"
    reward: dict = field(default_factory=dict)  # overrides of DEFAULT_REWARD
    limits: ClassVar[dict[str, Key]] = {
        "cells": List(Int(ge=2), length=2),
        "max_cells": List(Int(ge=2), length=2, nullable=True),
        "cell_size": Float(gt=0, nullable=True, doc="corridor + wall_thickness"),
        "loops": Float(ge=0, le=1),
        **positive(
            "corridor",
            "wall_thickness",
            "wall_height",
            "ctrl_dt",
            "episode_seconds",
            "max_linear",
            "max_angular",
            "robot_radius",
            "label_lookahead",
            "max_expert_distance",
            "expert_speed",
            "expert_stop_distance",
            "stop_speed",
            "turn_speed",
        ),
        "start_distance": Float(ge=0, le=1),
        "stall_steps": Int(ge=1),
        "stall_stride": Int(ge=1),
        "impasse_steps": Int(ge=1),
    }


class MazeTask(PlanarBase, MujocoTask):
    name = "maze"
    params_cls = MazeParams
    action_dim = 2
    forward_on_reset = False  # Batch.ray computes kinematics itself; observations read the task's arrays
    stage_params = ("cells", "loops", "start_distance", "mode")  # read when an episode starts
    eval_params = {"maze_set": "test"}  # evaluation episodes: unseen mazes
    info_keys = {
        **{f"reward/{t}": float for t in TERMS},
        "success": bool,
        "collision": bool,
        "stall": bool,
        "lost": bool,
        "timeout": bool,
        "expert_distance": float,
        "heading_error": float,
        "path_length": float,
        "expert_time": float,
        "expert_done": bool,
        "maze_seed": int,
    }

    def __init__(
        self,
        params: MazeParams,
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
        load_mjcf(mjcf)  # a clear error for a missing or malformed robot file
        robot_path = mjcf if str(mjcf).startswith("/") else MJCF_DIR / mjcf
        self.text_maze = None
        if p.maze_file:
            self.fixed_case = f"the text maze {p.maze_file}"
            cell = float(p.cell_size if p.cell_size is not None else p.corridor)
            self.text_maze = load_maze_file(p.maze_file, cell)
            self.episode_seconds = self._text_maze_seconds(p, self.text_maze)
            centers, halves = self.text_maze.wall_boxes()
            self.corridor_width = cell
            extent = max(self.text_maze.size) / 2 + 2.0
            max_points = len(self.text_maze.path) + 1
        else:
            centers = None
            halves, self._num_h = edge_slot_halves(self.max_rows, self.max_cols, p.corridor, p.wall_thickness)
            self.corridor_width = float(p.corridor)
            pitch = p.corridor + p.wall_thickness
            extent = max(self.max_rows, self.max_cols) * pitch / 2 + 2.0
            max_points = max_path_blocks(2 * self.max_rows + 1, 2 * self.max_cols + 1) + 1
        if not self.corridor_width > 2 * p.robot_radius:
            key = "env.cell_size" if p.maze_file else "env.corridor"
            raise ConfigError(
                key,
                self.corridor_width,
                f"corridors must be wider than the robot (2 x env.robot_radius = {2 * p.robot_radius:g} m)",
            )
        model = build_maze_model(robot_path, halves, p.wall_height, centers, extent)
        self._check_robot(model, mjcf)
        self.frame_skip = max(1, round(p.ctrl_dt / model.opt.timestep))
        self.dt = self.frame_skip * model.opt.timestep
        self.max_steps = max(1, int(round(getattr(self, "episode_seconds", p.episode_seconds) / p.ctrl_dt)))
        self.obs_dim = self.lidar_params.policy_beams + 8
        super().__init__(model, num_envs, seed, nthread, env_offset, action_mode, env_ids)
        n = self.num_envs
        self.mocap_pos = self.batch.bind("mocap_pos")
        mocap = lambda name: int(model.body_mocapid[model.body(name).id])  # noqa: E731
        # generated mazes move their wall slots per sim; a text maze's walls stay where they were compiled
        self._wall_geoms = None if p.maze_file else np.array([model.geom(f"wall{i}").id for i in range(len(halves))])
        self._geom_pos = None if p.maze_file else self.batch.expand("geom_pos")
        self._geom_group = None if p.maze_file else self.batch.expand("geom_group")
        self._expert_mocap, self._exit_mocap = mocap("expert"), mocap("exit")
        self._lidar_offset = float(model.site("lidar").pos[0])
        self.lidar = Lidar(
            self.lidar_params, self.batch, float(model.site("lidar").pos[2]), LIDAR_GROUPS, model.body("robot").id
        )
        s = len(halves)
        wall_center = np.full((n, s, 2), PARK) if centers is None else np.repeat(centers[None], n, 0)
        self.walls = Shapes(
            center=wall_center,
            yaw=np.zeros((n, s)),
            half=np.asarray(halves, float),
            radius=np.zeros(s),
            is_box=np.ones(s, bool),
        )
        self.expert = RightHandExpert(n, max_points, p.expert_speed, p.expert_stop_distance)
        self.leader = PathLeader(self.expert, p.label_lookahead)
        self.start_pos = np.zeros((n, 2))
        self.exit_lo = np.zeros((n, 2))
        self.exit_hi = np.zeros((n, 2))
        self.exit_center = np.zeros((n, 2))
        self.follow = np.ones(n, bool)  # the mode each sim's episode started with
        self.maze_seeds = np.full(n, -1, np.int64)
        self.scan = np.full((n, self.lidar_params.beams), np.inf)
        self.vel = np.zeros((n, 2))  # measured (v, w) after the last step
        self.prev_vel = np.zeros((n, 2))  # ... and the step before
        self.v_hist = np.zeros((n, max(p.stall_steps, p.impasse_steps)))
        self.w_hist = np.zeros((n, p.impasse_steps))
        self.path_length = np.zeros(n)
        self.rw = {k: float(v) for k, v in {**DEFAULT_REWARD, **p.reward}.items()}
        mid = self.lidar_params.beams // 2
        self._central = slice(max(0, mid - CENTRAL_BEAMS // 2), mid + CENTRAL_BEAMS // 2 + 1)

    # ---- configuration -------------------------------------------------------
    def check_params(self, p: MazeParams) -> None:
        if p.mode not in MODES:
            raise ConfigError("env.mode", p.mode, f"choose {' or '.join(MODES)}")
        if p.maze_set not in SETS:
            raise ConfigError("env.maze_set", p.maze_set, f"choose {' or '.join(SETS)}")
        cols, rows = check_grid(p.cells)
        if p.max_cells is None:
            if not hasattr(self, "max_cols"):
                self.max_cols, self.max_rows = cols, rows
        elif not hasattr(self, "max_cols"):
            self.max_cols, self.max_rows = check_grid(p.max_cells, "env.max_cells")
        if cols > self.max_cols or rows > self.max_rows:
            raise ConfigError(
                "env.cells",
                list(p.cells),
                f"the model holds walls for at most [{self.max_cols}, {self.max_rows}] cells (env.max_cells)",
            )
        # (each number's type and range is declared in MazeParams.limits)
        unknown = sorted(set(p.reward) - set(DEFAULT_REWARD))
        if unknown:
            raise ConfigError(
                f"env.reward.{unknown[0]}", p.reward[unknown[0]], f"reward constants are {', '.join(DEFAULT_REWARD)}"
            )
        check_section("env.lidar.", p.lidar, dataclass_keys(LidarParams), owner="env.lidar")
        self.lidar_params = LidarParams(**{**DEFAULT_LIDAR, **p.lidar})
        if self.lidar_params.fov >= 2 * math.pi or self.lidar_params.fov <= 0:
            raise ConfigError(
                "env.lidar.fov", self.lidar_params.fov, "the maze's LiDAR is a forward fan: 0 < fov < 2 pi rad"
            )

    @staticmethod
    def _text_maze_seconds(p: MazeParams, maze) -> float:
        """The episode limit of a text maze: env.episode_seconds, except that the default limit grows to
        fit the maze's right-hand walk (a 19 x 13 maze's takes about 755 s against the default 400 s)."""
        points = maze.points(maze.path)
        length = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
        speed = min(p.expert_speed, p.max_linear) if p.mode == "follow_expert" else p.max_linear
        needed = float(math.ceil(TURN_ALLOWANCE * length / speed))
        if p.episode_seconds == DEFAULT_EPISODE_SECONDS and needed > p.episode_seconds:
            logging.getLogger(__name__).warning(
                "%s: its right-hand walk is %.0f m, about %.0f s; its episodes last %.0f s instead of the default "
                "%.0f s (env.episode_seconds sets another limit)",
                p.maze_file,
                length,
                length / speed,
                needed,
                p.episode_seconds,
            )
            return needed
        return p.episode_seconds

    def _check_robot(self, model, mjcf) -> None:
        try:
            forward, turn = model.actuator("forward"), model.actuator("turn")
            model.actuator("lateral"), model.site("lidar"), model.body("robot")
        except KeyError:
            raise ConfigError(
                "env.mjcf",
                mjcf,
                "the maze student needs actuators forward, lateral, turn, a site "
                "lidar and a body robot (see envs_mjcf/turtlebot3_waffle.xml)",
            ) from None
        for key, value, act in (
            ("env.max_linear", self.p.max_linear, forward),
            ("env.max_angular", self.p.max_angular, turn),
        ):
            if model.actuator_ctrllimited[act.id] and value > act.ctrlrange[1] + 1e-9:
                raise ConfigError(
                    key, value, f"the robot's {act.name} servo ({mjcf}) is limited to {act.ctrlrange[1]:g}"
                )

    # ---- episode sampling ---------------------------------------------------
    def _draw_mazes(self, ids: np.ndarray):
        """This episode's mazes for sims ``ids``: block paths in world points (m, k, 2), their lengths,
        exit blocks' centres, half sizes and ring sides, the maze seeds."""
        p = self.p
        if self.text_maze is not None:
            maze = self.text_maze
            m = len(ids)
            pts = np.repeat(np.concatenate([maze.points(maze.path), np.zeros((1, 2))])[None], m, 0)
            counts = np.full(m, len(maze.path))
            xs, ys = maze.centers()
            er, ec = maze.exit
            half = np.array([maze.col_size[ec] / 2, maze.row_size[er] / 2])
            return (
                pts,
                counts,
                np.repeat([[xs[ec], ys[er]]], m, 0),
                np.repeat(half[None], m, 0),
                np.full(m, ring_side(maze.exit, maze.wall.shape)),
                maze.pitch,
                np.full(m, -1, np.int64),
            )
        k = (self.streams.uniform("maze", ids, 1)[:, 0] * float(2**52)).astype(np.int64)
        seeds = maze_seed(k, p.maze_set)
        mazes = generate_mazes(seeds, list(p.cells), p.loops, p.start_distance)
        centers = edge_slot_centers(mazes, self.max_rows, self.max_cols, p.corridor, p.wall_thickness)
        self.walls.center[ids] = centers
        self._geom_pos[ids[:, None], self._wall_geoms[None, :], :2] = centers
        self._geom_group[ids[:, None], self._wall_geoms[None, :]] = np.where(centers[..., 0] == PARK, PARKED_GROUP, 0)
        grid = edge_grid(mazes.rows, mazes.cols, float(p.corridor), float(p.wall_thickness))
        row_size, col_size, xs, ys = grid.row_size, grid.col_size, grid.xs, grid.ys
        pts = np.zeros((len(ids), mazes.path.shape[1] + 1, 2))
        pts[:, :-1, 0] = xs[mazes.path[:, :, 1]]
        pts[:, :-1, 1] = ys[mazes.path[:, :, 0]]
        er, ec = mazes.exit[:, 0], mazes.exit[:, 1]
        half = np.stack([col_size[ec] / 2, row_size[er] / 2], axis=1)
        sides = np.array([ring_side(b, mazes.block.shape[1:]) for b in mazes.exit])
        return (pts, mazes.count, np.stack([xs[ec], ys[er]], axis=1), half, sides, p.corridor + p.wall_thickness, seeds)

    def _reset_sims(self, ids: np.ndarray) -> None:
        p = self.p
        self.streams.restart("maze", ids, self.episodes[ids])
        pts, counts, exit_center, exit_half, sides, pitch, seeds = self._draw_mazes(ids)
        m = len(ids)
        rows = np.arange(m)
        outward = np.array([OUTWARD[int(s)] for s in sides])
        pts[rows, counts] = exit_center + outward * pitch  # one step beyond the exit: the expert leads the way out
        self.expert.set_paths(ids, pts, counts + 1, counts - 1)
        self.leader.restart(ids)
        start = pts[:, 0]
        first = pts[:, 1] - pts[:, 0]
        heading = np.arctan2(first[:, 1], first[:, 0])  # the student faces the expert's first move
        self.set_robot_pose(ids, start, heading)
        self.start_pos[ids] = start
        lo, hi = exit_center - exit_half, exit_center + exit_half
        hi = np.where(outward > 0, hi + EXIT_FAR, hi)
        lo = np.where(outward < 0, lo - EXIT_FAR, lo)
        self.exit_lo[ids], self.exit_hi[ids], self.exit_center[ids] = lo, hi, exit_center
        self.mocap_pos[ids, self._exit_mocap, :2] = exit_center
        self.mocap_pos[ids, self._expert_mocap, :2] = self.expert.position[ids]
        self.maze_seeds[ids] = seeds
        self.follow[ids] = p.mode == "follow_expert"
        self.vel[ids] = 0.0
        self.prev_vel[ids] = 0.0
        self.v_hist[ids] = 0.0
        self.w_hist[ids] = 0.0
        self.path_length[ids] = 0.0
        dist, _ = self.lidar.scan(start, heading, ids)
        self.scan[ids] = dist

    # ---- step ------------------------------------------------------------
    def _simulate(self, action: np.ndarray):
        before, _ = self.robot_pose()
        self.drive(action)
        pos, yaw = self.robot_pose()
        self.prev_vel = self.vel
        self.vel = self.robot_velocity()
        v, w = self.vel[:, 0], self.vel[:, 1]
        self.path_length += np.linalg.norm(pos - before, axis=1)
        self.leader.track(pos)
        # the expert reacts to the distance the student has left it at (solo: a ghost at full speed)
        gap = np.linalg.norm(pos - self.expert.position, axis=1)
        self.expert.step(self.dt, np.where(self.follow, gap, 0.0))
        self.mocap_pos[:, self._expert_mocap, :2] = self.expert.position
        return self._rules(pos, yaw, v, w)

    def _rules(self, pos: np.ndarray, yaw: np.ndarray, v: np.ndarray, w: np.ndarray):
        """Scan, stop rules and reward terms at the current state (the student at ``pos``, ``yaw``
        with measured speeds ``v``, ``w``); tests call it on constructed states too."""
        p, rw, lp = self.p, self.rw, self.lidar_params
        self.scan, _ = self.lidar.scan(pos, yaw)
        self.v_hist = np.roll(self.v_hist, -1, axis=1)
        self.v_hist[:, -1] = np.abs(v)
        self.w_hist = np.roll(self.w_hist, -1, axis=1)
        self.w_hist[:, -1] = np.abs(w)
        expert_distance = np.linalg.norm(pos - self.expert.position, axis=1)
        heading_error = np.abs(wrap_angle(yaw - self.expert.heading))
        # stop rules
        nearest = self.scan.min(axis=1)
        wall_gap = clearance(pos[:, None, :], self.walls)[:, 0]
        collision = (nearest < p.robot_radius) | (wall_gap < p.robot_radius)
        inside = ((pos >= self.exit_lo) & (pos <= self.exit_hi)).all(axis=1)
        success = inside & ~collision
        history_full = self.steps + 1 >= p.stall_steps
        sampled = self.v_hist[:, -p.stall_steps :][:, ::-1][:, :: p.stall_stride]
        stall = history_full & (sampled.sum(axis=1) < p.stop_speed) & ~success
        lost = self.follow & (expert_distance > p.max_expert_distance) & ~success
        failure = (collision | stall | lost) & ~success
        # reward terms
        stopped = self.v_hist[:, -p.impasse_steps :].sum(axis=1) < p.stop_speed
        turning = self.w_hist.sum(axis=1) > p.turn_speed
        impasse = np.where(stopped, np.where(turning, 1.0, -1.0) * rw["impasse_value"], 0.0)
        ahead = np.minimum(self.scan[:, self._central], lp.range_max).mean(axis=1)
        follow = self.follow.astype(np.float64)
        terms = {
            "dist": rw["dist"] * np.linalg.norm(pos - self.start_pos, axis=1),
            "lid_rot": rw["lid_rot"] * (ahead - self.corridor_width),
            "speed": rw["speed"] * v,
            "turn": rw["turn"] * w**2,
            "impasse": rw["impasse"] * impasse,
            "finish": rw["finish"] * success,
            "heading": rw["heading"] * heading_error * follow,
            "distance": rw["distance"] * expert_distance * follow,
            "failure": rw["failure"] * failure,
        }
        reward = sum(terms.values())
        self._last_terms = terms
        terminated = success | failure
        info = {f"reward/{k}": np.asarray(t, np.float64) for k, t in terms.items()}
        info.update(
            {
                "success": success,
                "collision": collision & ~success,
                "stall": stall & ~collision,
                "lost": lost & ~collision & ~stall,
                "timeout": (self.steps + 1 >= self.max_steps) & ~terminated,
                "expert_distance": expert_distance,
                "heading_error": heading_error,
                "path_length": self.path_length.copy(),
                "expert_time": self.expert.exit_length / p.expert_speed,
                "expert_done": self.expert.done,
                "maze_seed": self.maze_seeds.copy(),
            }
        )
        return reward, terminated, info

    has_expert = True

    def expert_action(self) -> np.ndarray:
        """The imitation label of each sim's state: pursue the point ``label_lookahead`` ahead of the
        student's progress along the expert's right-hand walk (right_hand.py PathLeader), in
        either mode: DAgger labels the states a solo student reaches."""
        pos, yaw = self.robot_pose()
        return self.leader.actions(pos, yaw, self.p.max_linear, self.p.max_angular, self.p.reverse)

    def _observe(self) -> np.ndarray:
        p = self.p
        ranges = self.lidar.observe(self.scan)
        v = self.vel[:, 0] / p.max_linear
        w = self.vel[:, 1] / p.max_angular
        dv = (self.vel[:, 0] - self.prev_vel[:, 0]) / p.max_linear
        dw = (self.vel[:, 1] - self.prev_vel[:, 1]) / p.max_angular
        feats = np.stack([v, w, np.sin(v), np.cos(v), np.sin(w), np.cos(w), dv, dw], axis=1)
        return np.concatenate([ranges, feats], axis=1).astype(np.float32)

    # ---- policy.json -------------------------------------------------------
    def observation_fields(self) -> list[dict]:
        n, a = "/ max_linear", "/ max_angular"
        return [
            self.lidar.field(),
            {"name": "v", "size": 1, "unit": "m/s", "scaling": f"{n} (forward speed, odometry)"},
            {"name": "w", "size": 1, "unit": "rad/s", "scaling": f"{a} (yaw rate, odometry)"},
            {"name": "sin_v", "size": 1, "unit": "", "scaling": f"sin(v {n})"},
            {"name": "cos_v", "size": 1, "unit": "", "scaling": f"cos(v {n})"},
            {"name": "sin_w", "size": 1, "unit": "", "scaling": f"sin(w {a})"},
            {"name": "cos_w", "size": 1, "unit": "", "scaling": f"cos(w {a})"},
            {"name": "dv", "size": 1, "unit": "m/s", "scaling": f"(v - v one control period before) {n}"},
            {"name": "dw", "size": 1, "unit": "rad/s", "scaling": f"(w - w one control period before) {a}"},
        ]

    def adapter_params(self) -> dict:
        return {
            "task": "maze",
            "lidar": self.lidar.interface(),
            "max_linear": float(self.p.max_linear),
            "max_angular": float(self.p.max_angular),
        }

    def robot_sensors(self) -> list[dict]:
        """What each sim's robot senses, as torchrl_nav.deploy's MazeAdapter takes it: the raw fan (inf: no
        return) with its beam angles and odometry."""
        beams = self.lidar.scan_geometry()
        return [{"ranges": self.scan[i], **beams, "velocity": self.vel[i]} for i in range(self.num_envs)]

    # ---- evaluation ------------------------------------------------------
    headline_metric = "success"

    def episode_metrics(self, info):
        out = super().episode_metrics(info)
        for key in ("collision", "stall", "lost", "timeout"):
            out[key] = np.asarray(info[key]).astype(np.float64)
        time = np.where(info["success"], np.asarray(info["episode_length"]) * self.dt, np.nan)
        out["time_to_exit_s"] = time
        out["expert_time_s"] = np.asarray(info["expert_time"], np.float64)
        out["time_ratio"] = time / np.maximum(out["expert_time_s"], 1e-9)
        out["path_length_m"] = np.asarray(info["path_length"], np.float64)
        return out

    # ---- scene -----------------------------------------------------------
    def scene_state(self) -> dict[str, np.ndarray]:
        """Walls (boxes: centres per env, parked ones 100 m away; half extents), the student's and the
        expert's poses, the LiDAR scan and its beam angles, the exit."""
        pos, yaw = self.robot_pose()
        return {
            "robot_pos": pos,
            "robot_yaw": yaw,
            "expert_pos": self.expert.position.copy(),
            "expert_yaw": self.expert.heading.copy(),
            "expert_done": self.expert.done,
            "scan": self.scan.copy(),
            "scan_angles": self.lidar.angles,
            "wall_center": self.walls.center.copy(),
            "wall_half": self.walls.half,
            "exit": self.exit_center.copy(),
            "follow": self.follow.copy(),
            "robot_radius": self.p.robot_radius,
        }

    @classmethod
    def scene_blueprint(cls):
        from torchrl_nav.tasks.maze.scene import maze_blueprint

        return maze_blueprint([f"env{i}" for i in range(3)])  # one view per recorded row: each has its own maze

    def log_scene(self, recorder, rows, agents=None) -> None:
        from torchrl_nav.tasks.maze.scene import (
            log_maze_scene,  # rerun only when recording
        )

        per_env = (
            "robot_pos",
            "robot_yaw",
            "expert_pos",
            "expert_yaw",
            "expert_done",
            "scan",
            "wall_center",
            "exit",
            "follow",
        )
        state = {k: (v[rows] if k in per_env else v) for k, v in self.scene_state().items()}
        state.update(
            episode=self.episodes[rows],
            exit_lo=self.exit_lo[rows],
            exit_hi=self.exit_hi[rows],
            velocity=self.vel[rows],
            range_max=self.lidar_params.range_max,
        )
        log_maze_scene(recorder, state, agents)
