"""The target_follow scene in Rerun: the robot, the moving target, their paths and the wheel speeds.

Usage, with a :class:`torchrl_nav.logging.rerun.SceneRecorder`::

    rec = SceneRecorder("runs/x/rollouts/follow.rrd", "torchrl_nav", blueprint=target_follow_blueprint())
    for step in range(task.max_steps):
        task.step(actions)
        rec.set_time(step, episode=0)
        task.log_scene(rec, rows, agents)   # calls log_target_follow_scene
    rec.close()

The paper's figures (docs/papers/target_follow.md) show the robot's and the target's
trajectories and the left and right wheel speeds over time; this scene draws the same. Each
env row is drawn top-down in world coordinates (x right, y up): Rerun's 2D views point y
down, so every point is logged as (x, -y). Entities, per row ``<name>``:

* ``envs/<name>/robot`` -- the 138 x 178 mm footprint (a Turtlebot3 Burger's, 32 mm behind
  the wheel axle) with a heading line from the axle; ``/robot_path`` -- its path this episode;
* ``envs/<name>/target`` -- a disc labelled with the episode's pattern; ``/target_path`` --
  the target's path this episode;
* ``envs/<name>/success_region`` -- the circle of the success radius around the target;
* ``wheels/<name>/left`` and ``/right`` -- the wheel speeds (rad/s), time series;
* ``distance/<name>`` -- the robot-target distance (m), time series.

Both paths restart when the row's episode changes.
"""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from torchrl_nav.logging.rerun import agent_names, scene_layout
from torchrl_nav.logging.scene2d import box_outline, circle_outline
from torchrl_nav.logging.scene2d import view as _view

FOOTPRINT_HALF = (0.069, 0.089)  # m, half length (along the heading) and half width (the MJCF chassis)
FOOTPRINT_OFFSET = -0.032  # m, the footprint's centre along the heading from the axle midpoint
HEADING_LENGTH = 0.3  # m, the heading line from the axle midpoint (longer than the robot, to be seen)
TARGET_RADIUS = 0.1  # m, the target marker (the MJCF's mocap sphere)
PATH_POINTS = 2000  # positions kept per path (an episode is 1200 steps by default)
VIEW_X = (-1.5, 12.5)  # m, world x and y the view shows: the start (0, 0) and every pattern's
VIEW_Y = (-1.5, 12.5)  # reach (circle centres in [2, 9] with radius 3, segments in [2, 10])

ROBOT_COLOR = (66, 165, 245)
TARGET_COLOR = (255, 115, 26)
REGION_COLOR = (102, 187, 106)
WHEEL_COLORS = {"left": (239, 83, 80), "right": (66, 165, 245)}
DISTANCE_COLOR = (171, 71, 188)
_SCRATCH = "target_follow_scene"


def footprint(pos, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """The robot's closed footprint outline and its heading line (axle midpoint to ``HEADING_LENGTH`` ahead)."""
    pos = np.asarray(pos, np.float64)
    ahead = np.array([np.cos(yaw), np.sin(yaw)])
    outline = box_outline(pos + FOOTPRINT_OFFSET * ahead, yaw, FOOTPRINT_HALF)
    heading = np.stack([pos, pos + HEADING_LENGTH * ahead])
    return outline, heading


def _log_path(rec, entity, path, color, static) -> None:
    if len(path) >= 2:
        rec.log(
            entity,
            rr.LineStrips2D([_view(np.stack(path))], radii=0.02, colors=[(*color, 150)], draw_order=2.0),
            static=static,
        )
    else:
        rec.log(entity, rr.Clear(recursive=False), static=static)


def _log_robot(rec, entity, pos, yaw, path, static) -> None:
    outline, heading = footprint(pos, yaw)
    rec.log(
        [*entity, "robot"],
        rr.LineStrips2D([_view(outline), _view(heading)], radii=[0.025, 0.03], colors=[ROBOT_COLOR], draw_order=6.0),
        static=static,
    )
    _log_path(rec, [*entity, "robot_path"], path, ROBOT_COLOR, static)


def _log_target(rec, entity, target, path, label, success_radius, static) -> None:
    rec.log(
        [*entity, "target"],
        rr.Points2D(
            _view(target[None]),
            radii=TARGET_RADIUS,
            colors=[TARGET_COLOR],
            labels=[label] if label else None,
            show_labels=bool(label),
            draw_order=5.0,
        ),
        static=static,
    )
    _log_path(rec, [*entity, "target_path"], path, TARGET_COLOR, static)
    rec.log(
        [*entity, "success_region"],
        rr.LineStrips2D(
            [_view(circle_outline(target, success_radius))], radii=0.02, colors=[(*REGION_COLOR, 200)], draw_order=4.0
        ),
        static=static,
    )


def _log_series_styles(rec, agents: list[str]) -> None:
    for name in agents:
        for side, color in WHEEL_COLORS.items():
            rec.log(
                ["wheels", name, side],
                rr.SeriesLines(colors=[color], names=[f"{name} {side}"], widths=[2.0]),
                static=True,
            )
        rec.log(
            ["distance", name],
            rr.SeriesLines(colors=[DISTANCE_COLOR], names=[f"{name} distance"], widths=[2.0]),
            static=True,
        )


def _pattern_label(state: dict, pattern, i: int) -> str:
    names = state.get("pattern_names")
    if pattern is None or names is None:
        return ""
    k = int(pattern[i])
    return str(names[k]) if 0 <= k < len(names) else ""


def log_target_follow_scene(recorder, state: dict, agents: list[str] | None = None, static: bool = False) -> None:
    """Log one frame of the target_follow scene for every env row of ``state``.

    Args:
        recorder: a :class:`~torchrl_nav.logging.rerun.SceneRecorder` (anything with ``.rec``,
            an ``rr.RecordingStream``, and a ``.scratch`` dict); call its ``set_time`` first.
        state: ``task.scene_state()`` sliced to the recorded rows (``robot_pos`` (N, 2),
            ``robot_yaw``, ``target_pos`` (N, 2), ``distance``, optionally ``pattern`` with
            ``pattern_names``), plus ``episode`` (N,), ``wheel_speeds`` (N, 2: left, right,
            rad/s) and ``success_radius`` (m).
        agents: one name per row (entity ``envs/<name>``); default ``env0``, ``env1``...
        static: log this frame as static data (a snapshot with no time); the time series are
            then not logged.
    """
    rec: rr.RecordingStream = recorder.rec
    pos = np.asarray(state["robot_pos"], np.float64).reshape(-1, 2)
    n = pos.shape[0]
    yaw = np.asarray(state["robot_yaw"], np.float64).reshape(n)
    target = np.asarray(state["target_pos"], np.float64).reshape(n, 2)
    distance = np.asarray(state["distance"], np.float64).reshape(n)
    wheels = np.asarray(state["wheel_speeds"], np.float64).reshape(n, 2)
    success_radius = float(state["success_radius"])
    pattern = np.asarray(state["pattern"]).reshape(n) if "pattern" in state else None
    episode = np.asarray(state.get("episode", np.zeros(n, np.int64))).reshape(n)
    agents = agent_names(agents, n, "log_target_follow_scene")

    scratch = recorder.scratch.setdefault(_SCRATCH, {})
    if scratch.get("agents") != agents:  # new rows: fresh paths and series styles
        _log_series_styles(rec, agents)
        scratch.update(
            agents=agents, robot_paths=[[] for _ in range(n)], target_paths=[[] for _ in range(n)], last_episode=None
        )
    last, robot_paths, target_paths = scratch["last_episode"], scratch["robot_paths"], scratch["target_paths"]
    for i, name in enumerate(agents):
        entity = ["envs", name]
        if last is None or episode[i] != last[i]:
            robot_paths[i], target_paths[i] = [], []
        robot_paths[i] = (robot_paths[i] + [pos[i].copy()])[-PATH_POINTS:]
        target_paths[i] = (target_paths[i] + [target[i].copy()])[-PATH_POINTS:]
        _log_robot(rec, entity, pos[i], yaw[i], robot_paths[i], static)
        _log_target(rec, entity, target[i], target_paths[i], _pattern_label(state, pattern, i), success_radius, static)
        if not static:
            rec.log(["wheels", name, "left"], rr.Scalars(float(wheels[i, 0])))
            rec.log(["wheels", name, "right"], rr.Scalars(float(wheels[i, 1])))
            rec.log(["distance", name], rr.Scalars(float(distance[i])))
    scratch["last_episode"] = episode.copy()


def target_follow_blueprint(x_range=VIEW_X, y_range=VIEW_Y) -> rrb.Blueprint:
    """The rows' top-down view (2D, x right and y up) beside the wheel speeds and the distance.

    ``x_range`` and ``y_range`` are the world extents the view opens on (m). Rows are unknown
    until the first frame, so one 2D view shows every row under ``envs`` (hide rows in the
    blueprint panel).
    """
    bounds = rrb.VisualBounds2D(
        x_range=[float(x_range[0]), float(x_range[1])], y_range=[-float(y_range[1]), -float(y_range[0])]
    )  # the view's y is -y
    scene = rrb.Spatial2DView(
        name="target_follow (x right, y up)", origin="/envs", visual_bounds=bounds, background=(24, 26, 32)
    )
    legend = rrb.PlotLegend(corner="LeftTop", visible=True)
    wheels = rrb.TimeSeriesView(name="wheel speeds (rad/s)", origin="/wheels", plot_legend=legend)
    distance = rrb.TimeSeriesView(name="distance to the target (m)", origin="/distance", plot_legend=legend)
    return scene_layout(scene, rrb.Vertical(wheels, distance))
