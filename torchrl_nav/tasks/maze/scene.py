"""The maze scene in Rerun: the walls, the exit, the student with its LiDAR fan, the right-hand
expert, both paths, and how far apart the two are.

Usage: ``MazeTask.log_scene`` calls :func:`log_maze_scene` each step of a recorded rollout, e.g. the
final evaluation of a run (torchrl_nav/train.py)::

    env = make_eval_env(cfg.env, episodes=20, seed=1000, action_mode="continuous")
    with SceneRecorder("runs/x/rollouts/eval.rrd", blueprint=env.task.scene_blueprint()) as rec:
        evaluate(policy, env, recorder=rec, record_rows=3)   # rows env0, env1, env2

The paper (docs/papers/maze_imitation.md) trains the student to keep close to an expert
that walks the maze by the right-hand rule; the scene shows both and the gap between them.
Each env row is drawn top-down in world coordinates (x right, y up): Rerun's 2D views point y
down, so every point is logged as (x, -y). Entities, per row ``<name>``:

* ``envs/<name>/walls`` -- the standing wall boxes, drawn solid (a generated maze's parked slots
  are left out) and ``/exit`` -- the exit region, the gap in the outer wall and ``EXIT_SHOWN`` m beyond
  it (success is the student's centre anywhere in it; the task's region reaches 50 m out);
  both logged again only when the row's episode changes (each episode may be a new maze);
* ``envs/<name>/student`` -- the footprint circle the collision rule uses, with a heading
  line; ``/student_path`` -- its path this episode;
* ``envs/<name>/expert`` -- a disc with a heading arrow, faded in ``mode=solo`` (there it
  walks as a ghost the student does not follow); ``/expert_path`` -- its path this episode;
* ``envs/<name>/lidar/hits`` -- the beams that returned, up to the wall they hit, with
  ``/lidar/returns`` the points hit; ``/lidar/misses`` -- the beams with no return within
  ``range_max``, drawn faint to that range;
* ``distance/<name>`` -- the student-expert distance (m), ``speed/<name>/v`` (m/s) and
  ``speed/<name>/w`` (rad/s), the measured speeds -- time series.
"""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from torchrl_nav.logging.rerun import agent_names, scene_layout
from torchrl_nav.logging.scene2d import circle_outline
from torchrl_nav.logging.scene2d import view as _view
from torchrl_nav.tasks.maze.generator import PARK

EXIT_SHOWN = 1.0  # m from the exit gap's centre: how much of the exit region is drawn
EXPERT_RADIUS = 0.12  # m, the expert disc (larger than the 0.08-m MJCF marker, to be seen beside the student)
HEADING_LENGTH = 0.35  # m, the expert's heading arrow
PATH_POINTS = 4000  # positions kept per path (an episode is 4000 steps by default)
VIEW_RANGE = 4.0  # m either side of the origin: a 5 x 5-cell maze (5.6 m) and its exit region

WALL_COLOR = (170, 170, 180)
EXIT_COLOR = (229, 57, 53)
STUDENT_COLOR = (66, 165, 245)
EXPERT_COLOR = (102, 187, 106)
GHOST_ALPHA = 90
HIT_COLOR = (255, 160, 0)
RAY_COLOR = (255, 160, 0, 110)
MISS_COLOR = (255, 214, 0, 45)
DISTANCE_COLOR = (171, 71, 188)
SPEED_COLORS = {"v": (66, 165, 245), "w": (255, 112, 67)}
_SCRATCH = "maze_scene"
_PATHS = ("student_path", "expert_path")


def standing_walls(center, half) -> tuple[np.ndarray, np.ndarray]:
    """Centres (k, 2) and half extents (k, 2) of the wall boxes in place: every slot not parked
    at ``PARK`` (text mazes have no parked slots)."""
    center = np.asarray(center, np.float64).reshape(-1, 2)
    half = np.asarray(half, np.float64).reshape(-1, 2)
    placed = np.abs(center).max(axis=1) < PARK / 2
    return center[placed], half[placed]


def exit_box(exit_lo, exit_hi, exit_center, reach: float = EXIT_SHOWN) -> tuple[np.ndarray, np.ndarray]:
    """Centre and half extents of the drawn exit region: the task's box cut to ``reach`` m around
    the gap's centre (the box runs 50 m out of the maze, which would swamp the view)."""
    exit_center = np.asarray(exit_center, np.float64)
    lo = np.maximum(np.asarray(exit_lo, np.float64), exit_center - reach)
    hi = np.minimum(np.asarray(exit_hi, np.float64), exit_center + reach)
    return (lo + hi) / 2, (hi - lo) / 2


def lidar_fan(pos, yaw: float, scan, angles, range_max: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fan as segments from the sensor: beams that hit (h, 2, 2), beams that missed, drawn to
    ``range_max`` (m, 2, 2), and the hit points (h, 2). ``scan`` holds inf for a miss."""
    pos = np.asarray(pos, np.float64)
    scan = np.asarray(scan, np.float64)
    a = yaw + np.asarray(angles, np.float64)
    hit = np.isfinite(scan)
    ends = pos + np.where(hit, scan, range_max)[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1)
    rays = np.stack([np.broadcast_to(pos, ends.shape), ends], axis=1)
    return rays[hit], rays[~hit], ends[hit]


def student_outline(pos, yaw: float, radius: float) -> list[np.ndarray]:
    """The footprint circle and a heading line from the centre to its edge (world points)."""
    pos = np.asarray(pos, np.float64)
    tip = pos + radius * np.array([np.cos(yaw), np.sin(yaw)])
    return [circle_outline(pos, radius), np.stack([pos, tip])]


def _log_layout(rec, entity, walls, exit_region, static) -> int:
    """The row's standing walls and exit region; returns how many walls were drawn."""
    centers, halves = walls
    # Boxes2D draws outlines only: a box shrunk by half its thinner side, with a stroke that wide,
    # covers exactly the wall, so walls read as solid
    stroke = halves.min(axis=1) / 2
    rec.log(
        [*entity, "walls"],
        rr.Boxes2D(
            centers=_view(centers),
            half_sizes=halves - stroke[:, None],
            radii=stroke,
            colors=[WALL_COLOR],
            draw_order=1.0,
        ),
        static=static,
    )
    gap_center, gap_half = exit_region
    rec.log(
        [*entity, "exit"],
        rr.Boxes2D(
            centers=_view(gap_center[None]),
            half_sizes=gap_half[None],
            radii=0.03,
            colors=[EXIT_COLOR],
            labels=["exit"],
            show_labels=True,
            draw_order=1.5,
        ),
        static=static,
    )
    return len(centers)


def _log_agents(rec, entity, student, expert, ghost: bool, static) -> None:
    pos, yaw, radius = student
    rec.log(
        [*entity, "student"],
        rr.LineStrips2D(
            [_view(s) for s in student_outline(pos, yaw, radius)],
            radii=[0.02, 0.025],
            colors=[STUDENT_COLOR],
            draw_order=6.0,
        ),
        static=static,
    )
    where, heading = expert
    color = (*EXPERT_COLOR, GHOST_ALPHA if ghost else 255)
    ahead = HEADING_LENGTH * np.array([np.cos(heading), np.sin(heading)])
    rec.log(
        [*entity, "expert"],
        rr.Points2D(_view(where[None]), radii=EXPERT_RADIUS, colors=[color], draw_order=5.0),
        static=static,
    )
    rec.log(
        [*entity, "expert", "heading"],
        rr.Arrows2D(origins=_view(where[None]), vectors=_view(ahead[None]), radii=0.02, colors=[color], draw_order=5.5),
        static=static,
    )


def _log_paths(rec, entity, paths: dict[str, list], static) -> None:
    # the expert's path wide and under the student's, which often runs along it
    looks = {"student_path": ((*STUDENT_COLOR, 220), 0.015, 2.5), "expert_path": ((*EXPERT_COLOR, 110), 0.04, 2.0)}
    for part, points in paths.items():
        if len(points) < 2:  # a new episode: last episode's path goes
            rec.log([*entity, part], rr.Clear(recursive=False), static=static)
            continue
        color, radius, order = looks[part]
        rec.log(
            [*entity, part],
            rr.LineStrips2D([_view(np.stack(points))], radii=radius, colors=[color], draw_order=order),
            static=static,
        )


def _log_lidar(rec, entity, hits, misses, returns, static) -> None:
    for part, rays, color in (("hits", hits, RAY_COLOR), ("misses", misses, MISS_COLOR)):
        strips = list(_view(rays))
        archetype = (
            rr.LineStrips2D(strips, radii=0.006, colors=[color], draw_order=3.0)
            if strips
            else rr.Clear(recursive=False)
        )
        rec.log([*entity, "lidar", part], archetype, static=static)
    points = (
        rr.Points2D(_view(returns), radii=0.03, colors=[HIT_COLOR], draw_order=3.5)
        if len(returns)
        else rr.Clear(recursive=False)
    )
    rec.log([*entity, "lidar", "returns"], points, static=static)


def _log_series_styles(rec, agents: list[str]) -> None:
    for name in agents:
        rec.log(
            ["distance", name],
            rr.SeriesLines(colors=[DISTANCE_COLOR], names=[f"{name} distance"], widths=[2.0]),
            static=True,
        )
        for part, color in SPEED_COLORS.items():
            rec.log(
                ["speed", name, part],
                rr.SeriesLines(colors=[color], names=[f"{name} {part}"], widths=[2.0]),
                static=True,
            )


def log_maze_scene(recorder, state: dict, agents: list[str] | None = None, static: bool = False) -> None:
    """Log one frame of the maze scene for every env row of ``state``.

    ``recorder`` is a :class:`~torchrl_nav.logging.rerun.SceneRecorder` whose ``set_time`` was
    called (the paths live in its ``scratch``). ``state`` is what ``MazeTask.log_scene`` builds:
    ``task.scene_state()`` cut to the recorded rows, plus ``exit_lo`` and ``exit_hi`` (N, 2: the
    exit region's corners), ``range_max`` (m), ``episode`` (N,) and optionally ``velocity``
    (N, 2: v, w). ``agents`` names the rows (entities ``envs/<name>``; default env0, env1, ...).
    ``static`` logs a snapshot with no time: the walls with it, the time series not.
    """
    rec: rr.RecordingStream = recorder.rec
    n = np.asarray(state["robot_pos"]).reshape(-1, 2).shape[0]

    def rows(key, *shape, dtype=np.float64):
        return np.asarray(state[key], dtype).reshape(n, *shape)

    pos, expert_pos, exit_center, exit_lo, exit_hi = (
        rows(k, 2) for k in ("robot_pos", "expert_pos", "exit", "exit_lo", "exit_hi")
    )
    yaw, expert_yaw = rows("robot_yaw"), rows("expert_yaw")
    scan, wall_center, follow = rows("scan", -1), rows("wall_center", -1, 2), rows("follow", dtype=bool)
    velocity = rows("velocity", 2) if "velocity" in state else np.zeros((n, 2))
    episode = rows("episode", dtype=np.int64) if "episode" in state else np.zeros(n, np.int64)
    radius, range_max = float(state["robot_radius"]), float(state["range_max"])
    agents = agent_names(agents, n, "log_maze_scene")

    scratch = recorder.scratch.setdefault(_SCRATCH, {})
    if scratch.get("agents") != agents:  # new rows: fresh paths, walls logged again
        _log_series_styles(rec, agents)
        scratch.update(
            agents=agents,
            paths=[{part: [] for part in _PATHS} for _ in range(n)],
            walls_drawn=[0] * n,
            last_episode=None,
        )
    last = scratch["last_episode"]
    gap = np.linalg.norm(expert_pos - pos, axis=1)
    for i, name in enumerate(agents):
        entity = ["envs", name]
        paths = scratch["paths"][i]
        new_episode = last is None or episode[i] != last[i]
        if new_episode:
            paths.update({part: [] for part in _PATHS})
        if new_episode or static:
            scratch["walls_drawn"][i] = _log_layout(
                rec,
                entity,
                standing_walls(wall_center[i], state["wall_half"]),
                exit_box(exit_lo[i], exit_hi[i], exit_center[i]),
                static,
            )
        for part, point in zip(_PATHS, (pos[i], expert_pos[i]), strict=True):
            paths[part] = (paths[part] + [point.copy()])[-PATH_POINTS:]
        _log_agents(rec, entity, (pos[i], yaw[i], radius), (expert_pos[i], expert_yaw[i]), not follow[i], static)
        _log_paths(rec, entity, paths, static)
        _log_lidar(rec, entity, *lidar_fan(pos[i], yaw[i], scan[i], state["scan_angles"], range_max), static)
        if not static:
            rec.log(["distance", name], rr.Scalars(float(gap[i])))
            for k, part in enumerate(SPEED_COLORS):
                rec.log(["speed", name, part], rr.Scalars(float(velocity[i, k])))
    scratch["last_episode"] = episode.copy()


def maze_blueprint(agents: list[str] | None = None, view_range: float = VIEW_RANGE) -> rrb.Blueprint:
    """The mazes (2D, x right and y up) beside the student-expert distance and the speeds.

    Rows are unknown until the first frame, so by default one 2D view shows every row under
    ``envs`` (hide rows in the blueprint panel); pass ``agents`` for a grid of one view per row.
    ``view_range`` is the half width (m) the views open on; a maze larger than 5 x 5 cells
    wants about half its width plus 1 m.
    """
    r = float(view_range)
    bounds = rrb.VisualBounds2D(x_range=[-r, r], y_range=[-r, r])
    origins = [(str(a), f"/envs/{a}") for a in agents] if agents else [("maze (x right, y up)", "/envs")]
    views = [
        rrb.Spatial2DView(name=title, origin=origin, visual_bounds=bounds, background=(24, 26, 32))
        for title, origin in origins
    ]
    legend = rrb.PlotLegend(corner="LeftTop", visible=True)
    series = rrb.Vertical(
        rrb.TimeSeriesView(name="student-expert distance (m)", origin="/distance", plot_legend=legend),
        rrb.TimeSeriesView(name="speeds (v m/s, w rad/s)", origin="/speed", plot_legend=legend),
    )
    return scene_layout(views[0] if len(views) == 1 else rrb.Grid(*views), series)
