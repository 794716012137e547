"""Planar geometry of a room's static shapes, vectorised over envs and query points.

Walls and obstacles are oriented boxes or circles (a cylinder's footprint).  The
crowd model needs the nearest point of every shape to every person, and the layout
sampler needs every candidate point's clearance; both come from ``signed_distance``,
a compiled kernel (numba) because these arrays are small and many: NumPy would spend
its time dispatching tiny operations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from torchrl_nav.envs.streams import draw_uniform


@dataclass
class Shapes:
    """S shapes per env: ``center`` (n, S, 2) and ``yaw`` (n, S) vary per env; the sizes do not.

    ``half`` (S, 2) are a box's half extents (unused for circles), ``radius`` (S,) a circle's
    radius (unused for boxes), ``is_box`` (S,) picks the kind.
    """

    center: np.ndarray
    yaw: np.ndarray
    half: np.ndarray
    radius: np.ndarray
    is_box: np.ndarray

    def __post_init__(self):
        self._bounding = np.where(self.is_box, np.hypot(self.half[:, 0], self.half[:, 1]), self.radius)

    @property
    def bounding_radius(self) -> np.ndarray:
        """(S,): the radius of a circle around each shape (a box's half-diagonal)."""
        return self._bounding

    def subset(self, ids) -> Shapes:
        """The same shapes for envs ``ids``."""
        out = object.__new__(Shapes)
        out.__dict__.update(self.__dict__, center=self.center[ids], yaw=self.yaw[ids])
        return out

    def columns(self, cols: slice) -> Shapes:
        """Only shapes ``cols`` (e.g. the walls)."""
        return Shapes(self.center[:, cols], self.yaw[:, cols], self.half[cols], self.radius[cols], self.is_box[cols])


@numba.njit(cache=True, inline="always")
def shape_distance(px, py, cx, cy, yaw, hx, hy, radius, is_box):
    """Signed distance from (px, py) to one shape's boundary and the outward unit normal there."""
    rx, ry = px - cx, py - cy
    if not is_box:
        length = math.hypot(rx, ry)
        inv = 1.0 / max(length, 1e-12)
        return length - radius, rx * inv, ry * inv
    c, s = math.cos(yaw), math.sin(yaw)
    lx, ly = c * rx + s * ry, c * ry - s * rx  # in the box's frame
    sx = -1.0 if lx < 0 else 1.0
    sy = -1.0 if ly < 0 else 1.0
    ox, oy = abs(lx) - hx, abs(ly) - hy
    mx, my = max(ox, 0.0), max(oy, 0.0)
    out_len = math.hypot(mx, my)
    if out_len > 0:  # outside: toward the clamped point
        nx, ny, d = sx * mx / out_len, sy * my / out_len, out_len
    elif ox >= oy:  # inside: through the nearest face
        nx, ny, d = sx, 0.0, ox
    else:
        nx, ny, d = 0.0, sy, oy
    return d, c * nx - s * ny, s * nx + c * ny


@numba.njit(cache=True)
def _signed_distance(points, center, yaw, half, radius, is_box, dist, normal):
    n, num_points, num_shapes = dist.shape
    for i in range(n):
        for p in range(num_points):
            for k in range(num_shapes):
                d, nx, ny = shape_distance(
                    points[i, p, 0],
                    points[i, p, 1],
                    center[i, k, 0],
                    center[i, k, 1],
                    yaw[i, k],
                    half[k, 0],
                    half[k, 1],
                    radius[k],
                    is_box[k],
                )
                dist[i, p, k] = d
                normal[i, p, k, 0] = nx
                normal[i, p, k, 1] = ny


def signed_distance(points: np.ndarray, shapes: Shapes, normals: bool = False):
    """Distance from each point to each shape's boundary (negative inside), and with
    ``normals`` the outward unit normal at the nearest boundary point.

    points: (n, P, 2).  Returns dist (n, P, S), or (dist, normal (n, P, S, 2)).
    """
    n, num_points = points.shape[:2]
    dist = np.empty((n, num_points, len(shapes.radius)))
    normal = np.empty((*dist.shape, 2))
    _signed_distance(
        np.ascontiguousarray(points, np.float64),
        shapes.center,
        shapes.yaw,
        shapes.half,
        shapes.radius,
        shapes.is_box,
        dist,
        normal,
    )
    return (dist, normal) if normals else dist


@numba.njit(cache=True)
def _clearance(points, center, yaw, half, radius, is_box, bounding, out):
    n, num_points = out.shape
    for i in range(n):
        for p in range(num_points):
            px, py = points[i, p, 0], points[i, p, 1]
            best = math.inf
            for k in range(center.shape[1]):
                # a shape whose bounding circle is no nearer than the best so far cannot be nearer
                # itself (the maze's parked wall slots, 100 m away, all end here)
                reach = best + bounding[k]
                dx, dy = px - center[i, k, 0], py - center[i, k, 1]
                if reach <= 0.0 or dx * dx + dy * dy >= reach * reach:
                    continue
                d = shape_distance(
                    px, py, center[i, k, 0], center[i, k, 1], yaw[i, k], half[k, 0], half[k, 1], radius[k], is_box[k]
                )[0]
                best = min(best, d)
            out[i, p] = best


def clearance(points: np.ndarray, shapes: Shapes) -> np.ndarray:
    """(n, P): each point's distance to the nearest shape (negative inside one)."""
    out = np.empty(points.shape[:2])
    _clearance(
        np.ascontiguousarray(points, np.float64),
        shapes.center,
        shapes.yaw,
        shapes.half,
        shapes.radius,
        shapes.is_box,
        shapes.bounding_radius,
        out,
    )
    return out


def to_frame(vectors: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """World-frame vectors (n, ..., 2) in the frames of headings ``yaw`` (n,): x ahead, y left."""
    c = np.cos(yaw).reshape(-1, *([1] * (vectors.ndim - 2)))
    s = np.sin(yaw).reshape(c.shape)
    x, y = vectors[..., 0], vectors[..., 1]
    return np.stack([c * x + s * y, -s * x + c * y], axis=-1)


def wrap_angle(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@numba.njit(cache=True)
def _place_greedy(i, cands, center, yaw, half, radius, is_box, clearance, spacing, anchors, anchor_min, out, todo):
    """Greedy placement in env i: point k takes its first candidate (cands (count, C, 2)) that is
    ``clearance[k]`` from every shape, ``spacing[k] + spacing[j]`` from the points placed before it
    and ``anchor_min`` from every anchor.  Points without a passing candidate keep ``todo`` set."""
    count, num_cands = cands.shape[:2]
    for k in range(count):
        if not todo[i, k]:
            continue
        for c in range(num_cands):
            x, y = cands[k, c, 0], cands[k, c, 1]
            ok = True
            for a in range(anchors.shape[1]):
                if math.hypot(x - anchors[i, a, 0], y - anchors[i, a, 1]) < anchor_min:
                    ok = False
                    break
            for j in range(count):
                if not ok:
                    break
                if (
                    j != k
                    and not todo[i, j]
                    and spacing[k] + spacing[j] > 0
                    and math.hypot(x - out[i, j, 0], y - out[i, j, 1]) < spacing[k] + spacing[j]
                ):
                    ok = False
            for s in range(radius.shape[0]):
                if not ok:
                    break
                d, _, _ = shape_distance(
                    x, y, center[i, s, 0], center[i, s, 1], yaw[i, s], half[s, 0], half[s, 1], radius[s], is_box[s]
                )
                if d < clearance[k]:
                    ok = False
            if ok:
                out[i, k, 0], out[i, k, 1] = x, y
                todo[i, k] = False
                break


@numba.njit(cache=True)
def _place_points(
    keys,
    counters,
    rows,
    inset,
    center,
    yaw,
    half,
    radius,
    is_box,
    clearance,
    spacing,
    anchors,
    anchor_min,
    candidates,
    rounds,
    restart_after,
    out,
    todo,
):
    """Per env i: up to ``rounds`` rounds of ``candidates`` uniform draws per point from its stream
    (key ``keys[i]``, counter ``counters[rows[i]]``) until every point is placed; after
    ``restart_after`` fruitless rounds the env starts over with all its points (greedy placement can
    paint itself into a corner)."""
    count = out.shape[1]
    u = np.empty(2 * count * candidates)
    cands = np.empty((count, candidates, 2))
    for i in range(out.shape[0]):
        stuck = 0
        for _ in range(rounds):
            if not todo[i].any():
                break
            stuck += 1
            if stuck > restart_after:
                todo[i, :] = True
                stuck = 0
            draw_uniform(keys[i], counters, rows[i], u)
            for k in range(count):
                for c in range(candidates):
                    for d in range(2):
                        cands[k, c, d] = (u[(k * candidates + c) * 2 + d] * 2.0 - 1.0) * inset[k, d]
            _place_greedy(
                i, cands, center, yaw, half, radius, is_box, clearance, spacing, anchors, anchor_min, out, todo
            )


def _per_point(value, count: int) -> np.ndarray:
    """A scalar or per-point value as a fresh float64 array of ``count``."""
    out = np.empty(count)
    out[:] = value
    return out


def place_points(
    streams,
    stream: str,
    ids: np.ndarray,
    shapes: Shapes,
    room_half: np.ndarray,
    clearance,
    spacing=0.0,
    anchors=None,
    anchor_min: float = 0.0,
    count: int = 1,
    candidates: int = 16,
    rounds: int = 200,
    restart_after: int = 8,
):
    """``count`` points per env of ``shapes`` (the shapes of envs ``ids``), (n, count, 2), uniform in
    the room inset by each point's clearance, placed greedily (see ``_place_greedy``) with draws
    from stream ``stream`` of ``streams`` (an EnvStreams).  Returns the points and a mask of those
    that found no place within ``rounds`` rounds of ``candidates`` draws."""
    n = shapes.center.shape[0]
    clearance, spacing = _per_point(clearance, count), _per_point(spacing, count)
    anchors = np.zeros((n, 0, 2)) if anchors is None else np.ascontiguousarray(anchors, np.float64).reshape(n, -1, 2)
    inset = np.maximum(room_half[None, :] - clearance[:, None], 1e-6)  # (count, 2)
    out = np.zeros((n, count, 2))
    todo = np.ones((n, count), bool)
    keys, counters = streams.kernel_state(stream, ids)
    _place_points(
        keys,
        counters,
        np.asarray(ids, np.int64),
        inset,
        np.ascontiguousarray(shapes.center),
        np.ascontiguousarray(shapes.yaw),
        shapes.half,
        shapes.radius,
        shapes.is_box,
        clearance,
        spacing,
        anchors,
        float(anchor_min),
        candidates,
        rounds,
        restart_after,
        out,
        todo,
    )
    return out, todo
