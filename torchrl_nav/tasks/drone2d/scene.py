"""The drone2d scene in Rerun: drones, rotor thrusts, paths, balloons and scores.

Usage, with a :class:`torchrl_nav.logging.rerun.SceneRecorder`::

    rec = SceneRecorder("runs/x/rollouts/game.rrd", "torchrl_nav", blueprint=drone2d_blueprint())
    for step in range(task.max_steps):
        task.step(actions)
        rec.set_time(step, episode=0)
        log_drone2d_scene(rec, task.scene_state(), agents=["pid", "sac", "random"])
    rec.close()

Each env row is one agent (in a tournament every row flies the same balloon sequence).
The arena is drawn in a 2D view with x to the right and z up: Rerun's 2D views point y
down, so every point is logged as (x, -z). Entities:

* ``arena/bounds``, ``arena/start`` -- the balloon area and the start, static, logged once;
* ``agents/<name>/body`` (frame and rotors), ``/rotors`` (points, left orange, right blue),
  ``/thrust`` (one arrow per rotor along the body's up axis, ``THRUST_M_PER_N`` metres per
  newton: hover is about 1 m), ``/path`` (the last ``TRAIL_POINTS`` positions, broken at
  each crash), ``/balloon`` (a disc of the hit radius, with an outline) and ``/label``
  (name and score, written under the drone);
* ``scores/<name>`` -- balloons popped this episode, a time series.

A drone that is out of the game (crashed, waiting 3 s to respawn) is drawn faded at the
start and without thrust arrows.

``python launch/evaluate.py policy=pid`` records a PID game to try the viewer with.
"""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from torchrl_nav.logging.rerun import agent_names, scene_layout

ARM = 0.8516  # rotor sites at body x = +-ARM (m)
PROP_HALF = 0.3  # rotor disc radius (m), drawn as a bar above each rotor
PROP_HEIGHT = 0.1  # rotor discs sit this far above the frame (m)
HIT_RADIUS = 1.703  # balloon hit radius (m)
HALF_EXTENT = 6.81  # balloons appear in x, z in [-HALF_EXTENT, HALF_EXTENT]
THRUST_M_PER_N = 0.2  # arrow length per newton of rotor thrust
TRAIL_POINTS = 360  # positions kept per drone path (30 s of 12 steps/s)
JUMP_BREAK = 3.0  # a move longer than this in one step is a reset: the path breaks there (m)
LABEL_OFFSET = -0.9  # the name and score are written this far above the drone (m; below: < 0)

PALETTE = np.array(
    [
        (66, 165, 245),
        (255, 112, 67),
        (102, 187, 106),
        (171, 71, 188),
        (38, 198, 218),
        (236, 64, 122),
        (141, 110, 99),
        (158, 158, 158),
    ],
    dtype=np.uint8,
)
THRUST_COLOR = (255, 214, 0)
ROTOR_COLORS = ((255, 120, 60), (80, 160, 255))
OUT_ALPHA = 60
_SCRATCH = "drone2d_scene"


def _view(xz: np.ndarray) -> np.ndarray:
    """World (x, z) -> viewer (x, -z), so that up is up in Rerun's y-down 2D view."""
    xz = np.asarray(xz, dtype=np.float64)
    return np.stack([xz[..., 0], -xz[..., 1]], axis=-1)


def _rgba(rgb, alpha: int) -> np.ndarray:
    return np.array([*np.asarray(rgb)[:3], alpha], dtype=np.uint8)


def agent_color(i: int) -> np.ndarray:
    return PALETTE[i % len(PALETTE)]


class _Trails:
    """Per-agent paths: a list of segments (lists of world points), broken at crashes."""

    def __init__(self, n: int, max_points: int):
        self.max_points = max_points
        self.segments: list[list[list[np.ndarray]]] = [[[]] for _ in range(n)]
        self.count = [0] * n

    def add(self, i: int, point: np.ndarray, out: bool) -> None:
        segs = self.segments[i]
        if out:  # held at the start: end the current segment, add nothing
            if segs[-1]:
                segs.append([])
            return
        point = np.array(point, dtype=np.float64)
        if segs[-1] and np.hypot(*(point - segs[-1][-1])) > JUMP_BREAK:  # teleported: a reset
            segs.append([])
        segs[-1].append(point)
        self.count[i] += 1
        while self.count[i] > self.max_points:
            segs[0].pop(0)
            self.count[i] -= 1
            if not segs[0] and len(segs) > 1:
                segs.pop(0)

    def reset(self, i: int) -> None:
        self.segments[i] = [[]]
        self.count[i] = 0

    def strips(self, i: int) -> list[np.ndarray]:
        return [_view(np.stack(s)) for s in self.segments[i] if len(s) >= 2]


def _circle(center: np.ndarray, radius: float, n: int = 64) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n + 1)
    return center[None, :] + radius * np.stack([np.cos(t), np.sin(t)], axis=1)


def _log_static(rec: rr.RecordingStream) -> None:
    h = HALF_EXTENT
    square = np.array([[-h, -h], [h, -h], [h, h], [-h, h], [-h, -h]])
    rec.log(
        "arena/bounds",
        rr.LineStrips2D(
            [_view(square)],
            radii=0.03,
            colors=[(200, 200, 200, 140)],
            labels=["balloon area"],
            show_labels=False,
            draw_order=0.0,
        ),
        static=True,
    )
    cross = [np.array([[-0.4, 0.0], [0.4, 0.0]]), np.array([[0.0, -0.4], [0.0, 0.4]])]
    rec.log(
        "arena/start",
        rr.LineStrips2D([_view(c) for c in cross], radii=0.025, colors=[(200, 200, 200, 160)], draw_order=0.5),
        static=True,
    )


def _log_series_styles(rec: rr.RecordingStream, agents: list[str]) -> None:
    for i, name in enumerate(agents):
        rec.log(["scores", name], rr.SeriesLines(colors=[agent_color(i)], names=[name], widths=[2.5]), static=True)


def log_drone2d_scene(recorder, state: dict, agents: list[str] | None = None, static: bool = False) -> None:
    """Log one frame of the drone2d scene for every env row of ``state`` (``task.scene_state()``).

    Args:
        recorder: a :class:`~torchrl_nav.logging.rerun.SceneRecorder` (anything with ``.rec``,
            an ``rr.RecordingStream``, and a ``.scratch`` dict); call its ``set_time`` first.
        state: ``drone_pos`` (N, 2), ``drone_angle`` (N,), ``thrust`` (N, 2), ``balloon_pos``
            (N, 2), ``score`` (N,), ``out`` (N,) bool, in world units (x, z metres).
        agents: one name per row (entity ``agents/<name>``); default ``env0``, ``env1``...
        static: log this frame as static data (a snapshot with no time), e.g. for a single
            picture; the score series is then not logged. The arena is always logged once.

    An optional ``state["episode"]`` (N,) restarts a row's path when its episode changes;
    without it a path restarts when the score drops, and breaks wherever the drone jumps.
    """
    rec: rr.RecordingStream = recorder.rec
    pos = np.asarray(state["drone_pos"], dtype=np.float64).reshape(-1, 2)
    n = pos.shape[0]
    angle = np.asarray(state["drone_angle"], dtype=np.float64).reshape(n)
    thrust = np.asarray(state["thrust"], dtype=np.float64).reshape(n, 2)
    balloon = np.asarray(state["balloon_pos"], dtype=np.float64).reshape(n, 2)
    score = np.asarray(state["score"]).reshape(n)
    out = np.asarray(state["out"], dtype=bool).reshape(n)
    agents = agent_names(agents, n, "log_drone2d_scene")

    scratch = recorder.scratch.setdefault(_SCRATCH, {})
    if not scratch.get("static_logged"):
        _log_static(rec)
        scratch["static_logged"] = True
    if scratch.get("agents") != agents:
        _log_series_styles(rec, agents)
        scratch["agents"] = agents
        scratch["trails"] = _Trails(n, TRAIL_POINTS)
        scratch["last_score"] = score.copy()
        scratch["last_episode"] = None
    trails: _Trails = scratch["trails"]
    last_score = scratch["last_score"]
    episode = state.get("episode")
    episode = None if episode is None else np.asarray(episode).reshape(n)
    last_episode = scratch["last_episode"]

    ex = np.stack([np.cos(angle), np.sin(angle)], axis=1)  # body x axis in the world
    up = np.stack([-np.sin(angle), np.cos(angle)], axis=1)  # body up axis (thrust direction)
    for i, name in enumerate(agents):
        color = agent_color(i)
        alpha = OUT_ALPHA if out[i] else 255
        new_episode = (
            score[i] < last_score[i] if episode is None or last_episode is None else episode[i] != last_episode[i]
        )
        if new_episode:  # start the path afresh
            trails.reset(i)
        trails.add(i, pos[i], bool(out[i]))
        p, e, u = pos[i], ex[i], up[i]
        rotors = np.stack([p - ARM * e, p + ARM * e])
        tops = rotors + PROP_HEIGHT * u
        body = [np.stack([rotors[0], rotors[1]])]
        body += [np.stack([r, t]) for r, t in zip(rotors, tops, strict=True)]
        body += [np.stack([t - PROP_HALF * e, t + PROP_HALF * e]) for t in tops]
        entity = ["agents", name]
        rec.log(
            [*entity, "body"],
            rr.LineStrips2D(
                [_view(s) for s in body],
                radii=[0.07, 0.035, 0.035, 0.05, 0.05],
                colors=[_rgba(color, alpha)] * 3 + [_rgba(c, alpha) for c in ROTOR_COLORS],
                draw_order=5.0,
            ),
            static=static,
        )
        rec.log(
            [*entity, "rotors"],
            rr.Points2D(_view(rotors), radii=0.11, colors=[_rgba(c, alpha) for c in ROTOR_COLORS], draw_order=6.0),
            static=static,
        )
        rec.log(
            [*entity, "label"],
            rr.Points2D(
                _view(p[None] + [0.0, LABEL_OFFSET]),
                radii=0.01,
                colors=[_rgba((235, 235, 235), alpha)],
                labels=[f"{name}: {int(score[i])}" + (" (out)" if out[i] else "")],
                show_labels=True,
                draw_order=6.5,
            ),
            static=static,
        )
        if out[i]:
            rec.log([*entity, "thrust"], rr.Clear(recursive=False), static=static)
        else:
            rec.log(
                [*entity, "thrust"],
                rr.Arrows2D(
                    origins=_view(rotors),
                    vectors=_view(u[None] * thrust[i][:, None] * THRUST_M_PER_N),
                    radii=0.05,
                    colors=[THRUST_COLOR],
                    draw_order=7.0,
                ),
                static=static,
            )
        strips = trails.strips(i)
        if strips:
            rec.log(
                [*entity, "path"],
                rr.LineStrips2D(strips, radii=0.035, colors=[_rgba(color, 170)], draw_order=2.0),
                static=static,
            )
        else:
            rec.log([*entity, "path"], rr.Clear(recursive=False), static=static)
        b = balloon[i]
        rec.log(
            [*entity, "balloon"],
            rr.Points2D(_view(b[None]), radii=HIT_RADIUS, colors=[_rgba(color, 90)], draw_order=1.0),
            static=static,
        )
        rec.log(
            [*entity, "balloon", "outline"],
            rr.LineStrips2D([_view(_circle(b, HIT_RADIUS))], radii=0.04, colors=[_rgba(color, 220)], draw_order=1.5),
            static=static,
        )
        if not static:
            rec.log(["scores", name], rr.Scalars(float(score[i])))
    scratch["last_score"] = score.copy()
    scratch["last_episode"] = None if episode is None else episode.copy()


def drone2d_blueprint(agents_view_range: float = HALF_EXTENT + 3.0) -> rrb.Blueprint:
    """The arena (2D, x right and z up) beside a time series of every agent's score."""
    r = float(agents_view_range)
    arena = rrb.Spatial2DView(
        name="drone2d arena (x right, z up)",
        origin="/",
        contents=["+ /arena/**", "+ /agents/**"],
        visual_bounds=rrb.VisualBounds2D(x_range=[-r, r], y_range=[-r, r]),
        background=(24, 26, 32),
    )
    scores = rrb.TimeSeriesView(
        name="balloons popped", origin="/scores", plot_legend=rrb.PlotLegend(corner="LeftTop", visible=True)
    )
    return scene_layout(arena, scores)
