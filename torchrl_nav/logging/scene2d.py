"""Top-down drawing helpers shared by the planar task scenes (social_nav, target_follow)."""

from __future__ import annotations

import numpy as np


def view(xy) -> np.ndarray:
    """World (x, y) -> viewer (x, -y), so that Rerun's y-down 2D view is not mirrored."""
    xy = np.asarray(xy, dtype=np.float64)
    return np.stack([xy[..., 0], -xy[..., 1]], axis=-1)


def rotation(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def box_outline(center, yaw: float, half) -> np.ndarray:
    """(5, 2) world corners of a box rotated by ``yaw``, closed (the first corner repeated)."""
    hx, hy = float(half[0]), float(half[1])
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy], [hx, hy]])
    return np.asarray(center, np.float64) + local @ rotation(yaw).T


def circle_outline(center, radius: float, n: int = 48) -> np.ndarray:
    """(n + 1, 2) world points on a circle, closed."""
    t = np.linspace(0.0, 2.0 * np.pi, n + 1)
    return np.asarray(center, np.float64) + radius * np.stack([np.cos(t), np.sin(t)], axis=1)
