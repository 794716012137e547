"""The social_nav scene in Rerun: the room, the robot, its LiDAR, people, the goal and rewards.

Usage, with a :class:`torchrl_nav.logging.rerun.SceneRecorder`::

    rec = SceneRecorder("runs/x/rollouts/nav.rrd", "torchrl_nav", blueprint=social_nav_blueprint())
    for step in range(task.max_steps):
        task.step(actions)
        rec.set_time(step, episode=0)
        task.log_scene(rec, rows, agents)   # calls log_social_nav_scene
    rec.close()

Each env row is drawn top-down in world coordinates (x right, y up): Rerun's 2D views point
y down, so every point is logged as (x, -y). Entities, per row ``<name>``:

* ``envs/<name>/walls`` (grey) and ``/obstacles`` (brown) -- closed outlines, logged again
  only when the row's episode changes (each episode draws a new layout);
* ``envs/<name>/robot`` -- the 281 x 306 mm footprint with a heading line; ``/path`` -- the
  robot's path this episode;
* ``envs/<name>/lidar/rays`` (at most ``MAX_RAYS`` segments to finite hits) and ``/lidar/hits``;
* ``envs/<name>/people`` (discs), ``/people/velocity`` (arrows), ``/people/personal`` and
  ``/people/intimate`` -- the circles the robot's centre must stay out of;
* ``envs/<name>/goal`` -- a red disc of the goal radius, with an outline;
* ``rewards/<term>/<name>`` -- the safety, efficiency and social terms, one plot per term (the goal bonus
  is in efficiency's plot only, so it does not flatten the others);
* ``encounters/<series>/<name>`` -- the gap to the nearest person, the LiDAR clearance (nearest return
  beyond the footprint) and the robot-attributable intrusion (1 on a step inside someone's intimate zone
  while the robot's own velocity closes the distance), time series.

Every row gets its own view (a tab per scenario for names ``<scenario>/<policy>``), sent once the row's
name is known; a row's scene is cleared the step after its episode ends, so a finished episode's room does
not linger under the next.
"""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from torchrl_nav.logging.rerun import agent_names, scene_layout
from torchrl_nav.logging.scene2d import box_outline, circle_outline
from torchrl_nav.logging.scene2d import view as _view

FOOTPRINT_HALF = (0.1405, 0.153)  # m, half length (along the heading) and half width of the robot
PERSON_RADIUS = 0.25  # m, a person's footprint
ROBOT_RADIUS = 0.21  # m, the robot's footprint circle (zones are measured between footprints)
PERSONAL_ZONE = 1.2  # m of gap between footprints
INTIMATE_ZONE = 0.45
GOAL_RADIUS = 0.3
MAX_RAYS = 90  # LiDAR rays drawn per row (all hit points are drawn)
PATH_POINTS = 2000  # positions kept per path (an episode is 300 steps by default)
TERMS = ("safety", "efficiency", "social")
ENCOUNTERS = ("person_gap", "lidar_clearance", "robot_intrusion")  # the series under encounters/
ENCOUNTER_COLORS = ((236, 64, 122), (255, 160, 0), (244, 67, 54))
VIEW_RANGE = 3.6  # m either side of the room's centre (6 x 6 m room and walls)

WALL_COLOR = (150, 150, 150)
OBSTACLE_COLOR = (141, 98, 62)
ROBOT_COLOR = (66, 165, 245)
RAY_COLOR = (255, 214, 0, 70)
HIT_COLOR = (255, 160, 0)
PERSON_COLOR = (236, 64, 122)
GOAL_COLOR = (229, 57, 53)
TERM_COLORS = ((239, 83, 80), (102, 187, 106), (171, 71, 188))
_SCRATCH = "social_nav_scene"


def footprint(pos, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """The robot's closed footprint outline and its heading line (centre to front edge)."""
    outline = box_outline(pos, yaw, FOOTPRINT_HALF)
    heading = np.stack([pos, pos + FOOTPRINT_HALF[0] * np.array([np.cos(yaw), np.sin(yaw)])])
    return outline, heading


def lidar_segments(pos, yaw: float, scan, angles, max_rays: int = MAX_RAYS) -> tuple[np.ndarray, np.ndarray]:
    """All finite hits (H, 2) and every k-th of them as rays (R, 2, 2), R <= ``max_rays``."""
    scan = np.asarray(scan, np.float64)
    ok = np.flatnonzero(np.isfinite(scan))
    a = yaw + np.asarray(angles, np.float64)[ok]
    hits = np.asarray(pos, np.float64) + scan[ok, None] * np.stack([np.cos(a), np.sin(a)], axis=1)
    step = max(1, -(-len(ok) // max_rays))  # ceil: evenly spread, never more than max_rays
    drawn = hits[::step]
    rays = np.stack([np.broadcast_to(pos, drawn.shape), drawn], axis=1)
    return hits, rays


def _log_layout(rec, entity, state, i, static) -> None:
    w = int(state["num_walls"])
    center = np.asarray(state["shape_center"], np.float64)[i]
    yaw = np.asarray(state["shape_yaw"], np.float64)[i]
    half, radius = np.asarray(state["shape_half"]), np.asarray(state["shape_radius"])
    is_box = np.asarray(state["shape_is_box"], bool)
    outlines = [
        _view(box_outline(center[k], yaw[k], half[k]) if is_box[k] else circle_outline(center[k], radius[k]))
        for k in range(len(is_box))
    ]
    for part, sl, color in (("walls", slice(0, w), WALL_COLOR), ("obstacles", slice(w, None), OBSTACLE_COLOR)):
        strips = outlines[sl]
        if strips:
            rec.log([*entity, part], rr.LineStrips2D(strips, radii=0.03, colors=[color], draw_order=1.0), static=static)
        else:
            rec.log([*entity, part], rr.Clear(recursive=False), static=static)


def _log_robot(rec, entity, pos, yaw, path, static) -> None:
    outline, heading = footprint(pos, yaw)
    rec.log(
        [*entity, "robot"],
        rr.LineStrips2D([_view(outline), _view(heading)], radii=[0.02, 0.025], colors=[ROBOT_COLOR], draw_order=6.0),
        static=static,
    )
    if len(path) >= 2:
        rec.log(
            [*entity, "path"],
            rr.LineStrips2D([_view(np.stack(path))], radii=0.015, colors=[(*ROBOT_COLOR, 150)], draw_order=2.0),
            static=static,
        )
    else:
        rec.log([*entity, "path"], rr.Clear(recursive=False), static=static)


def _log_lidar(rec, entity, pos, yaw, scan, angles, static) -> None:
    hits, rays = lidar_segments(pos, yaw, scan, angles)
    if not len(hits):  # nothing within range: clear last step's rays
        rec.log([*entity, "lidar"], rr.Clear(recursive=True), static=static)
        return
    rec.log(
        [*entity, "lidar", "rays"],
        rr.LineStrips2D(list(_view(rays)), radii=0.005, colors=[RAY_COLOR], draw_order=3.0),
        static=static,
    )
    rec.log(
        [*entity, "lidar", "hits"],
        rr.Points2D(_view(hits), radii=0.025, colors=[HIT_COLOR], draw_order=3.5),
        static=static,
    )


def _log_people(rec, entity, pos, vel, active, static) -> None:
    pos, vel = pos[active], vel[active]
    if not len(pos):
        rec.log([*entity, "people"], rr.Clear(recursive=True), static=static)
        return
    rec.log(
        [*entity, "people"],
        rr.Points2D(_view(pos), radii=PERSON_RADIUS, colors=[(*PERSON_COLOR, 200)], draw_order=5.0),
        static=static,
    )
    rec.log(
        [*entity, "people", "velocity"],
        rr.Arrows2D(origins=_view(pos), vectors=_view(vel), radii=0.02, colors=[PERSON_COLOR], draw_order=5.5),
        static=static,
    )
    for part, zone, alpha in (("personal", PERSONAL_ZONE, 90), ("intimate", INTIMATE_ZONE, 50)):
        r = zone + PERSON_RADIUS + ROBOT_RADIUS  # where the robot's centre enters the zone
        rec.log(
            [*entity, "people", part],
            rr.LineStrips2D(
                [_view(circle_outline(p, r)) for p in pos], radii=0.01, colors=[(*PERSON_COLOR, alpha)], draw_order=4.0
            ),
            static=static,
        )


def _log_goal(rec, entity, goal, static) -> None:
    rec.log(
        [*entity, "goal"],
        rr.Points2D(_view(goal[None]), radii=GOAL_RADIUS, colors=[(*GOAL_COLOR, 110)], draw_order=1.5),
        static=static,
    )
    rec.log(
        [*entity, "goal", "outline"],
        rr.LineStrips2D([_view(circle_outline(goal, GOAL_RADIUS))], radii=0.02, colors=[GOAL_COLOR], draw_order=1.6),
        static=static,
    )


def _log_series_styles(rec, agents: list[str]) -> None:
    for name in agents:
        for group, series, colors in (("rewards", TERMS, TERM_COLORS), ("encounters", ENCOUNTERS, ENCOUNTER_COLORS)):
            for key, color in zip(series, colors, strict=True):
                rec.log([group, key, name], rr.SeriesLines(colors=[color], names=[name], widths=[2.0]), static=True)


def room_bounds(state: dict, i: int) -> tuple[list[float], list[float]]:
    """The x and y ranges of row ``i``'s room, outer walls included (a view that fits the room)."""
    center = np.abs(np.asarray(state["shape_center"], np.float64)[i, :4])
    half = np.asarray(state["shape_half"], np.float64)[:4]
    x, y = float((center[:, 0] + half[:, 0]).max()) + 0.2, float((center[:, 1] + half[:, 1]).max()) + 0.2
    return [-x, x], [-y, y]


def log_social_nav_scene(recorder, state: dict, agents: list[str] | None = None, static: bool = False) -> None:
    """Log one frame of the social_nav scene for every env row of ``state``.

    Args:
        recorder: a :class:`~torchrl_nav.logging.rerun.SceneRecorder` (anything with ``.rec``,
            an ``rr.RecordingStream``, and a ``.scratch`` dict); call its ``set_time`` first.
        state: ``task.scene_state()`` sliced to the recorded rows, plus ``episode`` (N,) and
            ``last_info`` (the reward terms, (N,) each; may be empty before the first step).
        agents: one name per row (entity ``envs/<name>``); default ``env0``, ``env1``...
        static: log this frame as static data (a snapshot with no time); the layout is then
            logged too and the reward series are not.
    """
    rec: rr.RecordingStream = recorder.rec
    pos = np.asarray(state["robot_pos"], np.float64).reshape(-1, 2)
    n = pos.shape[0]
    yaw = np.asarray(state["robot_yaw"], np.float64).reshape(n)
    goal = np.asarray(state["goal"], np.float64).reshape(n, 2)
    scan = np.asarray(state["scan"], np.float64).reshape(n, -1)
    people_pos = np.asarray(state["people_pos"], np.float64).reshape(n, -1, 2)
    people_vel = np.asarray(state["people_vel"], np.float64).reshape(people_pos.shape)
    active = np.asarray(state["people_active"], bool).reshape(people_pos.shape[:2])
    episode = np.asarray(state.get("episode", np.zeros(n, np.int64))).reshape(n)
    ended = np.asarray(state.get("ended", np.zeros(n, bool)), bool).reshape(n)
    agents = agent_names(agents, n, "log_social_nav_scene")

    # per row name: its path, its episode, whether its ended episode is drawn / cleared; the names seen
    scratch = recorder.scratch.setdefault(
        _SCRATCH, {"paths": {}, "episode": {}, "ended": set(), "cleared": set(), "shown": [], "bounds": {}}
    )
    fresh = [a for a in agents if a not in scratch["bounds"]]
    for name in fresh:
        scratch["bounds"][name] = room_bounds(state, agents.index(name))
    if fresh and not static:
        _log_series_styles(rec, fresh)
        scratch["shown"] += fresh
        rec.send_blueprint(social_nav_blueprint(scratch["shown"], bounds=scratch["bounds"]), make_active=True)
    info = state.get("last_info") or {}
    for i, name in enumerate(agents):
        entity = ["envs", name]
        new_episode = scratch["episode"].get(name) != episode[i]
        if new_episode:
            scratch["paths"][name] = []
            scratch["ended"].discard(name)
            scratch["cleared"].discard(name)
        if ended[i] and not static and name in scratch["ended"]:  # drawn at its last step: now gone
            if name not in scratch["cleared"]:
                rec.log(entity, rr.Clear(recursive=True))
                scratch["cleared"].add(name)
            continue
        if ended[i]:
            scratch["ended"].add(name)
        if new_episode or static:
            _log_layout(rec, entity, state, i, static)
        path = scratch["paths"][name] = (scratch["paths"][name] + [pos[i].copy()])[-PATH_POINTS:]
        _log_robot(rec, entity, pos[i], yaw[i], path, static)
        _log_lidar(rec, entity, pos[i], yaw[i], scan[i], state["scan_angles"], static)
        _log_people(rec, entity, people_pos[i], people_vel[i], active[i], static)
        _log_goal(rec, entity, goal[i], static)
        if not static:
            for key in (*TERMS, *ENCOUNTERS):
                if key in info:
                    group = "rewards" if key in TERMS else "encounters"
                    rec.log([group, key, name], rr.Scalars(float(np.asarray(info[key]).reshape(n)[i])))
        scratch["episode"][name] = episode[i]


def social_nav_blueprint(
    agents: list[str] | None = None, view_range: float = VIEW_RANGE, bounds: dict | None = None
) -> rrb.Blueprint:
    """The rooms (2D, x right and y up) beside the reward terms and the encounter series.

    Rows are unknown until the first frame, so by default one 2D view shows every row under
    ``envs``; with ``agents``, one view per row (``bounds``: name -> (x range, y range) of its room),
    and names ``<scenario>/<policy>`` get a tab per scenario with its policies side by side.
    """
    r = float(view_range)

    def room(name: str) -> rrb.Spatial2DView:
        x, y = (bounds or {}).get(name, ([-r, r], [-r, r]))
        fit = rrb.VisualBounds2D(x_range=x, y_range=[-y[1], -y[0]])  # the scene is logged as (x, -y)
        return rrb.Spatial2DView(name=str(name), origin=f"/envs/{name}", visual_bounds=fit, background=(24, 26, 32))

    if agents:
        groups: dict[str, list[str]] = {}
        for name in agents:
            groups.setdefault(name.split("/")[0] if "/" in name else "", []).append(name)
        grids = [rrb.Grid(*[room(a) for a in names], name=group or "envs") for group, names in groups.items()]
        rooms = grids[0] if len(grids) == 1 else rrb.Tabs(*grids)
    else:
        fit = rrb.VisualBounds2D(x_range=[-r, r], y_range=[-r, r])
        rooms = rrb.Spatial2DView(
            name="social_nav (x right, y up)", origin="/envs", visual_bounds=fit, background=(24, 26, 32)
        )
    legend = rrb.PlotLegend(corner="LeftTop", visible=True)
    series = [
        rrb.TimeSeriesView(name=f"reward: {term}", origin=f"/rewards/{term}", plot_legend=legend) for term in TERMS
    ]
    series += [rrb.TimeSeriesView(name=key, origin=f"/encounters/{key}", plot_legend=legend) for key in ENCOUNTERS]
    return scene_layout(rooms, rrb.Vertical(*series))
