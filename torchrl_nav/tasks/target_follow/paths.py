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
                point after the end (and at the first before it)
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from torchrl_nav.errors import ConfigError
from torchrl_nav.paths import REPO_ROOT

REPO = REPO_ROOT
PATTERNS = ("noisy_circle", "circle", "segment", "csv")  # a pattern's id is its index here
PATTERN_IDS = {name: i for i, name in enumerate(PATTERNS)}
MIXED = ("noisy_circle", "circle", "segment")  # pattern=mixed: one of these per episode, uniformly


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
    steps = np.diff(data[:, 0])
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0))
        raise ConfigError(
            key, where, f"time must be strictly increasing: row {k + 3} has t={data[k + 1, 0]:g} after t={data[k, 0]:g}"
        )
    return WaypointPath(times=data[:, 0].copy(), points=data[:, 1:].copy())


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True
