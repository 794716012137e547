"""Path distance to a goal around a room's static shapes: a grid field per env (Dijkstra).

The straight-line distance to a goal behind a wall has a local minimum at the wall: a progress reward
built on it pays a robot for pressing against the wall and charges it for the detour to the door. The
field's value at a point is the length of the shortest grid path from it to the goal region through
cells whose clearance lets the robot's centre pass; between cells it is interpolated bilinearly, so a
potential built on it changes smoothly as the robot moves.
"""

from __future__ import annotations

import heapq
import math

import numba
import numpy as np

from torchrl_nav.sim.geometry2d import Shapes, clearance

# the 8 neighbours; with the knight's moves, 16 directions: a straight line's grid path is then within ~3% of
# its length (8 directions: up to 8%, which tilts a potential's steepest descent off the line to the goal)
NEIGHBOURS_8 = np.array([(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1) if (a, b) != (0, 0)], np.int64)
DIRECTIONS_16 = np.array(
    [(a, b) for a in range(-2, 3) for b in range(-2, 3) if (a, b) != (0, 0) and math.gcd(abs(a), abs(b)) == 1],
    np.int64,
)


@numba.njit(cache=True)
def grid_distance(passable: np.ndarray, start: np.ndarray, cell: float, moves: np.ndarray) -> np.ndarray:
    """(X, Y) path lengths (m) to the goal: ``start`` holds the source cells' own distances (finite) and inf
    elsewhere; paths move between passable cells in 8 directions (a diagonal step costs cell x sqrt 2);
    inf where no path leads."""
    nx, ny = passable.shape
    out = start.copy()
    heap = [(0.0, 0, 0)]
    heap.pop()
    for i in range(nx):
        for j in range(ny):
            if np.isfinite(start[i, j]):
                heap.append((start[i, j], i, j))
    heapq.heapify(heap)
    while heap:
        d, i, j = heapq.heappop(heap)
        if d > out[i, j]:
            continue
        for m in range(moves.shape[0]):
            a, b = i + moves[m, 0], j + moves[m, 1]
            if a < 0 or b < 0 or a >= nx or b >= ny or not passable[a, b]:
                continue
            step = cell * math.hypot(moves[m, 0], moves[m, 1])
            if d + step < out[a, b]:
                out[a, b] = d + step
                heapq.heappush(heap, (d + step, a, b))
    return out


class PathDistance:
    """Per env, the path distance (m) from any point of the room to that env's goal.

    ``passable_clearance`` is the clearance a cell needs for the robot's centre to stand in it; the goal
    region (cells within ``goal_radius`` of the goal) is always passable. ``compute`` after every new
    goal or new obstacle poses; ``at`` reads the field.
    """

    def __init__(self, half: np.ndarray, num_envs: int, cell: float, passable_clearance: float, goal_radius: float):
        self.half, self.cell = np.asarray(half, np.float64), float(cell)
        self.passable_clearance, self.goal_radius = float(passable_clearance), float(goal_radius)
        self.cells = (np.ceil(2 * self.half / self.cell).astype(int) + 1).tolist()
        xs = -self.half[0] + self.cell * np.arange(self.cells[0])
        ys = -self.half[1] + self.cell * np.arange(self.cells[1])
        self.cell_xy = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
        self.field = np.zeros((num_envs, *self.cells))

    def compute(self, ids: np.ndarray, shapes: Shapes, goal: np.ndarray) -> None:
        """Fields for envs ``ids``, whose static shapes are ``shapes`` (a subset of ``ids``' rows) and goals
        ``goal`` (len(ids), 2)."""
        clear = clearance(np.broadcast_to(self.cell_xy, (len(ids), *self.cell_xy.shape)), shapes)
        for row, i in enumerate(ids):
            to_goal = np.linalg.norm(self.cell_xy - goal[row], axis=1).reshape(self.cells)
            near = to_goal < self.goal_radius  # the goal region's cells start at their straight distance
            passable = (clear[row] > self.passable_clearance).reshape(self.cells) | near
            self.field[i] = grid_distance(passable, np.where(near, to_goal, np.inf), self.cell, DIRECTIONS_16)

    def at(self, ids: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """(len(ids),) the field at points ``xy`` (len(ids), 2), bilinear between the finite corners around
        each point; inf where none is finite."""
        f = (np.asarray(xy, np.float64) + self.half) / self.cell
        hi = np.array(self.cells) - 1
        i0 = np.clip(np.floor(f).astype(np.int64), 0, hi - 1)
        t = np.clip(f - i0, 0.0, 1.0)
        rows = np.asarray(ids)
        total = np.zeros(len(rows))
        weight = np.zeros(len(rows))
        for di in (0, 1):
            for dj in (0, 1):
                w = (t[:, 0] if di else 1 - t[:, 0]) * (t[:, 1] if dj else 1 - t[:, 1])
                v = self.field[rows, i0[:, 0] + di, i0[:, 1] + dj]
                ok = np.isfinite(v)
                total += w * np.where(ok, v, 0.0)
                weight += w * ok
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(weight > 1e-9, total / np.maximum(weight, 1e-12), np.inf)

    RING = 0.3  # m: where ``towards`` reads which way the path leaves a point
    _ring = np.stack([np.cos(np.arange(16) * np.pi / 8), np.sin(np.arange(16) * np.pi / 8)], -1)

    def towards(self, ids: np.ndarray, xy: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """(len(ids), 2): a point at the path distance from ``xy`` in the direction the path leaves it (a soft
        minimum of the field on a ring of 16 points 0.3 m around), so its bearing and distance are the
        path's; the goal itself where it is nearer than the ring or the field is no guide (inf around)."""
        k = len(ids)
        ring = xy[:, None] + self.RING * self._ring[None]  # (k, 16, 2)
        values = self.at(np.repeat(np.asarray(ids), 16), ring.reshape(-1, 2)).reshape(k, 16)
        here = self.at(ids, xy)
        best = values.min(1)
        usable = np.isfinite(best) & np.isfinite(here) & (np.linalg.norm(goal - xy, axis=1) > self.RING)
        # weights fall by e per 2 cm above the ring's minimum: the direction turns smoothly with the robot
        w = np.exp(-(np.where(np.isfinite(values), values, np.inf) - np.where(usable, best, 0.0)[:, None]) / 0.02)
        direction = (w[..., None] * self._ring[None]).sum(1)
        norm = np.linalg.norm(direction, axis=1, keepdims=True)
        usable &= norm[:, 0] > 1e-9
        point = xy + direction / np.maximum(norm, 1e-12) * np.where(usable, here, 0.0)[:, None]
        return np.where(usable[:, None], point, goal)
