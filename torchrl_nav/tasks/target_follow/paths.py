"""Where target_follow's target is: the paper's parametric patterns and user waypoint files.

Every function takes arrays over envs (one row per env, its own parameters and its own
time) and returns the target's (x, y) for all of them in one NumPy call.

Patterns (docs/papers/target_follow.md):
  circle        x = x_c + R cos(a), y = y_c + R sin(a), a = a_0 + angular_speed t
  noisy_circle  the circle plus a fresh uniform deviation in [-noise, noise] on each axis at
                every step (a jitter around the circle, not a random walk)
  segment       back and forth along one axis between lo and hi at a constant speed
                (a triangle wave), the other coordinate fixed
  csv           timed waypoints t, x, y from a file, linearly interpolated, held at the last
                point after the end (and at the first before it); optionally jittered each step and
                shifted by a random time offset per episode
  spline        a smooth curve (Catmull-Rom) through random waypoints, walked at a constant speed, back
                and forth along it
  varying_speed the spline walked at a speed that swings between two fractions of the robot's top speed
                (a sine of random phase): the distance along it is the speed's integral, in closed form
  evasive       a target that wanders and, when the robot comes near, turns away and speeds up: it
                depends on the robot, so the task integrates it step by step (task.py)
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from torchrl_nav.errors import ConfigError
from torchrl_nav.paths import REPO_ROOT
from torchrl_nav.user_files import check_size

REPO = REPO_ROOT
# a pattern's id is its index here (new ones go at the end: recorded ids keep their meaning)
PATTERNS = ("noisy_circle", "circle", "segment", "csv", "spline", "varying_speed", "evasive")
PATTERN_IDS = {name: i for i, name in enumerate(PATTERNS)}
MIXED = ("noisy_circle", "circle", "segment")  # pattern=mixed: one of these per episode, uniformly
HARD = ("spline", "varying_speed", "evasive")  # pattern=hard: one of these per episode, uniformly
SPLINE_SAMPLES = 16  # points per waypoint-to-waypoint piece of a spline's polyline


def circle_points(
    center: np.ndarray, radius: np.ndarray, phase: np.ndarray, angular_speed: np.ndarray, t: np.ndarray
) -> np.ndarray:
    """(m, 2) points on circles of ``radius`` (m,) around ``center`` (m, 2) at angle phase + angular_speed t."""
    a = phase + angular_speed * t
    return center + radius[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1)


def bounce(
    start: np.ndarray, direction: np.ndarray, lo: np.ndarray, hi: np.ndarray, distance: np.ndarray
) -> np.ndarray:
    """(m,) positions after travelling ``distance`` >= 0 from ``start`` in ``direction`` (+1 or -1)
    between walls ``lo`` and ``hi``, reflecting off each.

    Unfolded, the motion is uniform on a circle of circumference 2 L (L = hi - lo): a point
    going up at p sits at s = p - lo, going down at s = 2 L - (p - lo); folding back gives
    L - |s - L| from lo.
    """
    length = hi - lo
    p = start - lo
    s = np.where(direction > 0, p, 2.0 * length - p)
    s = np.mod(s + distance, 2.0 * length)
    return lo + length - np.abs(s - length)


def segment_points(
    axis: np.ndarray,
    offset: np.ndarray,
    start: np.ndarray,
    direction: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    speed: np.ndarray,
    t: np.ndarray,
) -> np.ndarray:
    """(m, 2) points moving back and forth along x (axis 0) or y (axis 1) between lo and hi at
    ``speed``, from ``start`` in ``direction`` at t = 0; the other coordinate is ``offset``."""
    along = bounce(start, direction, lo, hi, speed * t)
    return np.where(axis[:, None] == 0, np.stack([along, offset], axis=1), np.stack([offset, along], axis=1))


def spline_polyline(waypoints: np.ndarray, samples: int = SPLINE_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Catmull-Rom curves through ``waypoints`` (m, K, 2), K >= 2, as polylines (m, (K - 1) samples + 1, 2)
    and the arc length at each of their points (m, same)."""
    w = np.concatenate([waypoints[:, :1], waypoints, waypoints[:, -1:]], axis=1)  # end tangents: the ends
    u = np.linspace(0.0, 1.0, samples, endpoint=False)[:, None]
    u2, u3 = u * u, u * u * u
    pieces = []
    for k in range(1, w.shape[1] - 2):
        p0, p1, p2, p3 = (w[:, k + j, None] for j in (-1, 0, 1, 2))
        pieces.append(
            0.5 * (2 * p1 + (p2 - p0) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u2 + (3 * p1 - p0 - 3 * p2 + p3) * u3)
        )
    points = np.concatenate([*pieces, waypoints[:, -1:]], axis=1)
    steps = np.linalg.norm(np.diff(points, axis=1), axis=-1)
    return points, np.concatenate([np.zeros((len(points), 1)), np.cumsum(steps, axis=1)], axis=1)


def along_polyline(points: np.ndarray, arc: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """(m, 2): the point ``distance`` (m,) along each polyline, walking it back and forth."""
    total = np.maximum(arc[:, -1], 1e-9)
    s = bounce(np.zeros_like(total), np.ones_like(total), np.zeros_like(total), total, distance)
    rows = np.arange(len(points))
    k = np.clip((arc <= s[:, None]).sum(axis=1) - 1, 0, arc.shape[1] - 2)  # the piece s falls on
    a0, a1 = arc[rows, k], arc[rows, k + 1]
    f = np.clip((s - a0) / np.maximum(a1 - a0, 1e-12), 0.0, 1.0)
    return points[rows, k] + f[:, None] * (points[rows, k + 1] - points[rows, k])


def varying_distance(t: np.ndarray, mean: np.ndarray, swing: np.ndarray, period: float, phase: np.ndarray):
    """Distance walked by time ``t`` at speed mean + swing sin(2 pi t / period + phase) (the integral)."""
    omega = 2 * math.pi / period
    return mean * t - swing / omega * (np.cos(omega * t + phase) - np.cos(phase))


@dataclass(frozen=True)
class WaypointPath:
    """A target path from timed waypoints: times (k,) strictly increasing, points (k, 2)."""

    times: np.ndarray
    points: np.ndarray

    def at(self, t: np.ndarray) -> np.ndarray:
        """(m, 2) positions at times ``t`` (m,): linear between waypoints, held before the first
        and after the last."""
        t = np.asarray(t, np.float64)
        return np.stack(
            [np.interp(t, self.times, self.points[:, 0]), np.interp(t, self.times, self.points[:, 1])], axis=1
        )


MAX_COORDINATE = 1e4  # m
MAX_TARGET_SPEED = 10.0  # m/s: a running person, a fast cart; 30x the robot's top speed


def load_waypoints(path: str | Path, key: str = "env.path_file") -> WaypointPath:
    """Read a CSV of timed waypoints: a header ``t,x,y`` then one row per waypoint (s, m, m).

    Every problem stops with one sentence naming ``key``, the file and what is wrong.
    """
    path = Path(path)
    if not path.is_absolute() and not path.exists():
        path = REPO / path  # scenarios/... from anywhere
    where = str(path)
    if not path.is_file():
        raise ConfigError(key, where, "expected an existing CSV file of timed waypoints with the header t,x,y")
    check_size(path, key, "path")
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = [row for row in csv.reader(f) if any(cell.strip() for cell in row)]
    except (UnicodeDecodeError, csv.Error):
        raise ConfigError(
            key, where, "the file must be a UTF-8 text CSV with the header t,x,y; this one is binary"
        ) from None
    header = [cell.strip() for cell in rows[0]] if rows else []
    if header != ["t", "x", "y"]:
        raise ConfigError(key, where, f"the header must be exactly t,x,y (found {','.join(header) or 'nothing'})")
    values = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != 3:
            raise ConfigError(key, where, f"row {line} has {len(row)} values; each row is t,x,y")
        try:
            numbers = [float(cell) for cell in row]
        except ValueError:
            bad = next(cell for cell in row if not _is_number(cell))
            raise ConfigError(key, where, f"row {line}: {bad.strip()!r} is not a number") from None
        if not all(math.isfinite(v) for v in numbers):
            raise ConfigError(key, where, f"row {line}: every value must be a finite number")
        if max(abs(numbers[1]), abs(numbers[2])) > MAX_COORDINATE:  # beyond that, float physics breaks down
            raise ConfigError(key, where, f"row {line}: x and y must lie within +-{MAX_COORDINATE:g} m")
        values.append(numbers)
    if len(values) < 2:
        raise ConfigError(key, where, f"a path needs at least 2 waypoints (found {len(values)})")
    data = np.asarray(values, np.float64)
    if data[0, 0] < 0:
        raise ConfigError(key, where, f"time starts at t={data[0, 0]:g}; the first waypoint's t must be >= 0")
    steps = np.diff(data[:, 0])
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0))
        raise ConfigError(
            key, where, f"time must be strictly increasing: row {k + 3} has t={data[k + 1, 0]:g} after t={data[k, 0]:g}"
        )
    speed = np.hypot(*np.diff(data[:, 1:], axis=0).T) / steps
    if (speed > MAX_TARGET_SPEED).any():
        k = int(np.argmax(speed > MAX_TARGET_SPEED))
        raise ConfigError(
            key,
            where,
            f"rows {k + 2}-{k + 3} move the target at {speed[k]:.3g} m/s; a ground target moves at most "
            f"{MAX_TARGET_SPEED:g} m/s",
        )
    return WaypointPath(times=data[:, 0].copy(), points=data[:, 1:].copy())


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True
