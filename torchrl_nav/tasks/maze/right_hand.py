"""The maze expert: a point agent that walks a maze block to block by the right-hand rule
(docs/papers/maze_imitation.md).

The maze is a grid of blocks, ``wall`` (H, W) bool, row 0 the northern (+y) row, column 0 the
western (-x) column (torchrl_nav/tasks/maze/generator.py builds it from a generated maze or a text file).
Headings are 0 east, 1 north, 2 west, 3 south, so heading k points at angle k * pi / 2 in the world.
Blocks outside the grid count as walls.

The rule (a wall follower), from block b facing d:
  searching   (only at the start, while no wall touches the right hand: a start in an open room)
              walk straight; once a wall is at the right hand, follow it; if the way ahead is
              blocked first, turn left in place, which puts that wall at the right hand;
  following   move to the first free block of right, straight, left, back (turning to face it).
The walk ends in the exit block. Meeting a (block, heading) state twice means the follower is
circling a wall that is not connected to the outer wall (an island): the exit cannot be reached
by wall following from there, and the walk reports that (``right_hand_path`` returns
``exited = False``); the maze module turns it into a clear error or picks another start.

``RightHandExpert`` moves n such agents continuously, vectorised over envs: each walks the
polyline through the centres of its path's blocks (plus one point beyond the exit, so that it
leads the student out) at

    speed = expert_speed * clip(1 - d / stop_distance, 0, 1)

with d its distance to the student (the paper's only coupling: it lowers its speed as the student
falls behind and waits for it at ``stop_distance``). Without a distance (solo runs) it walks at
``expert_speed``. It exposes its position, its heading (the direction of the segment it is on) and
whether it has reached the exit.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# row and column steps of headings 0 E, 1 N, 2 W, 3 S (row 0 is the north)
DROW = np.array([0, -1, 0, 1], np.int64)
DCOL = np.array([1, 0, -1, 0], np.int64)


@numba.njit(cache=True, inline="always")
def _blocked(wall, r, c):
    return r < 0 or c < 0 or r >= wall.shape[0] or c >= wall.shape[1] or wall[r, c]


@numba.njit(cache=True)
def walk(wall, r, c, d, exit_r, exit_c, out):
    """Right-hand walk from block (r, c) facing d to block (exit_r, exit_c), writing the blocks
    visited (start included) into ``out`` (L, 2). Returns their count, negated when the walk
    cannot reach the exit (it circles an island, is walled in, or ``out`` is too short)."""
    drow = (0, -1, 0, 1)
    dcol = (1, 0, -1, 0)
    seen = np.zeros((wall.shape[0], wall.shape[1], 4), np.bool_)
    out[0, 0], out[0, 1] = r, c
    n = 1
    rd = (d + 3) % 4
    bd = (d + 2) % 4
    touched = _blocked(wall, r + drow[rd], c + dcol[rd]) or _blocked(
        wall, r + drow[rd] + drow[bd], c + dcol[rd] + dcol[bd]
    )
    while not (r == exit_r and c == exit_c):
        if n >= out.shape[0]:
            return -n
        if not touched:
            rd = (d + 3) % 4
            if _blocked(wall, r + drow[rd], c + dcol[rd]):
                touched = True
            elif not _blocked(wall, r + drow[d], c + dcol[d]):
                r, c = r + drow[d], c + dcol[d]
                out[n, 0], out[n, 1] = r, c
                n += 1
                continue
            else:
                d = (d + 1) % 4  # blocked ahead: turn left in place, the wall is now at the right hand
                touched = True
                continue
        if seen[r, c, d]:
            return -n
        seen[r, c, d] = True
        moved = False
        for turn in (3, 0, 1, 2):  # right, straight, left, back
            nd = (d + turn) % 4
            rr, cc = r + drow[nd], c + dcol[nd]
            if not _blocked(wall, rr, cc):
                r, c, d = rr, cc, nd
                out[n, 0], out[n, 1] = r, c
                n += 1
                moved = True
                break
        if not moved:
            return -n
    return n


def max_path_blocks(height: int, width: int) -> int:
    """An upper bound on a walk's length in blocks: every (block, heading) state at most once while
    following, plus the straight run of a search."""
    return 4 * height * width + height + width + 2


def right_hand_path(
    wall: np.ndarray, start: tuple[int, int], heading: int, exit_block: tuple[int, int]
) -> tuple[np.ndarray, bool]:
    """The blocks (k, 2) of the right-hand walk from ``start`` facing ``heading`` (0 E, 1 N, 2 W, 3 S),
    and whether it reaches ``exit_block`` (the blocks walked until it was found circling if not)."""
    wall = np.ascontiguousarray(wall, np.bool_)
    out = np.zeros((max_path_blocks(*wall.shape), 2), np.int64)
    n = walk(wall, int(start[0]), int(start[1]), int(heading), int(exit_block[0]), int(exit_block[1]), out)
    return out[: abs(n)].copy(), n > 0


@numba.njit(cache=True)
def _advance(path, cum, count, s, seg, pos, heading):
    """Move each agent to arc length s[i] along its polyline; update its segment, position, heading."""
    for i in range(path.shape[0]):
        last = count[i] - 1
        if s[i] >= cum[i, last]:
            s[i] = cum[i, last]
        k = seg[i]
        while k < last - 1 and cum[i, k + 1] <= s[i]:
            k += 1
        seg[i] = k
        length = cum[i, k + 1] - cum[i, k]
        t = (s[i] - cum[i, k]) / length if length > 0 else 1.0
        if t > 1.0:
            t = 1.0
        dx, dy = path[i, k + 1, 0] - path[i, k, 0], path[i, k + 1, 1] - path[i, k, 1]
        pos[i, 0] = path[i, k, 0] + t * dx
        pos[i, 1] = path[i, k, 1] + t * dy
        heading[i] = math.atan2(dy, dx)


class RightHandExpert:
    """``num_envs`` right-hand walkers, each on its own polyline of at most ``max_points`` points.

    ``set_paths`` gives envs their walks (world points of the blocks' centres and the arc length at
    which a walker stands in the exit); ``step`` moves them all; ``position`` (n, 2), ``heading`` (n,)
    and ``done`` (n,) (it has reached the exit) describe them.
    """

    def __init__(self, num_envs: int, max_points: int, speed: float, stop_distance: float):
        n = int(num_envs)
        self.speed = float(speed)
        self.stop_distance = float(stop_distance)
        self.path = np.zeros((n, max_points, 2))
        self.cum = np.zeros((n, max_points))  # arc length at each point (m)
        self.count = np.full(n, 2, np.int64)
        self.cum[:, 1] = 1.0
        self.path[:, 1, 0] = 1.0
        self.s = np.zeros(n)  # arc length walked (m)
        self.exit_s = np.zeros(n)  # arc length of the exit block's centre (m)
        self.seg = np.zeros(n, np.int64)
        self.position = np.zeros((n, 2))
        self.heading = np.zeros(n)

    @property
    def done(self) -> np.ndarray:
        """(n,): the walker has reached the exit block."""
        return self.s >= self.exit_s - 1e-9

    @property
    def exit_length(self) -> np.ndarray:
        """(n,): the length of the walk from the start to the exit block (m)."""
        return self.exit_s.copy()

    def set_paths(self, ids: np.ndarray, points: np.ndarray, counts: np.ndarray, exit_index: np.ndarray) -> None:
        """Envs ``ids`` start new walks: ``points`` (m, k, 2) world points (the first ``counts`` of each
        row are used, at least 2), the exit block being point ``exit_index``."""
        ids = np.asarray(ids, np.int64)
        if not len(ids):
            return
        k = points.shape[1]
        if k > self.path.shape[1]:
            raise ValueError(f"a walk of {k} points exceeds the expert's {self.path.shape[1]}")
        self.path[ids] = 0.0
        self.path[ids, :k] = points
        counts = np.asarray(counts, np.int64)
        steps = np.linalg.norm(np.diff(self.path[ids], axis=1), axis=2)
        steps[np.arange(self.path.shape[1] - 1)[None, :] >= (counts - 1)[:, None]] = 0.0
        self.cum[ids, 0] = 0.0
        self.cum[ids, 1:] = np.cumsum(steps, axis=1)
        self.count[ids] = counts
        self.exit_s[ids] = self.cum[ids, np.asarray(exit_index, np.int64)]
        self.s[ids] = 0.0
        self.seg[ids] = 0
        self._move()

    def speeds(self, distance: np.ndarray | None) -> np.ndarray:
        """(n,) m/s: the walking speed at each student distance (full speed without one)."""
        if distance is None:
            return np.full(len(self.s), self.speed)
        return self.speed * np.clip(1.0 - np.asarray(distance) / self.stop_distance, 0.0, 1.0)

    def step(self, dt: float, distance: np.ndarray | None = None) -> np.ndarray:
        """Walk for ``dt`` seconds at the speed the student's ``distance`` (n,) allows; returns the speeds."""
        speed = self.speeds(distance)
        self.s += speed * dt
        self._move()
        return speed

    def _move(self) -> None:
        _advance(self.path, self.cum, self.count, self.s, self.seg, self.position, self.heading)


def pursuit_action(
    pos: np.ndarray,
    yaw: np.ndarray,
    target: np.ndarray,
    max_linear: float,
    max_angular: float,
    reverse: bool = False,
    turn_gain: float = 2.0,
    slow_distance: float = 0.5,
    behind: float | None = None,
) -> np.ndarray:
    """(n, 2) actions in [-1, 1] that drive a diff-drive student at ``pos`` (n, 2) facing ``yaw`` (n,)
    towards ``target`` (n, 2), e.g. the expert: yaw rate ``turn_gain`` x the bearing (clipped), speed
    ``max_linear`` x min(1, distance / slow_distance) x max(cos bearing, 0) (it turns in place towards a
    target behind it; with ``behind``, one beyond that bearing is turned to through the left). A scripted
    follower for tests and demonstrations, and the imitation labels (PathLeader)."""
    delta = np.asarray(target) - np.asarray(pos)
    distance = np.linalg.norm(delta, axis=1)
    bearing = (np.arctan2(delta[:, 1], delta[:, 0]) - yaw + np.pi) % (2 * np.pi) - np.pi
    w = np.clip(turn_gain * bearing, -max_angular, max_angular)
    if behind is not None:  # a target behind (|bearing| > behind) is always turned to through the left
        w = np.where(np.abs(bearing) > behind, max_angular, w)
    v = max_linear * np.minimum(1.0, distance / slow_distance) * np.maximum(np.cos(bearing), 0.0) ** 2
    a0 = v / max_linear if reverse else 2.0 * v / max_linear - 1.0
    return np.stack([a0, w / max_angular], axis=1)


@numba.njit(cache=True)
def _track(path, cum, count, pos, s, back, ahead, tie):
    """Advance each agent's progress ``s[i]`` (arc length) to the point of its polyline nearest to
    ``pos[i]`` among arc lengths [s - back, s + ahead]; of points within ``tie`` metres of the nearest
    distance, the farthest along wins (where a walk leaves a dead end along the way it came in,
    both legs are equally near: the way out is the progress)."""
    for i in range(path.shape[0]):
        lo, hi = s[i] - back, s[i] + ahead
        best_d = 1e18
        n_seg = count[i] - 1
        # two passes over the window's segments: the nearest distance, then the farthest near point
        for k in range(n_seg):
            if cum[i, k + 1] < lo or cum[i, k] > hi:
                continue
            d, _ = _project(path, cum, i, k, pos[i, 0], pos[i, 1], lo, hi)
            if d < best_d:
                best_d = d
        best_s = s[i]
        for k in range(n_seg):
            if cum[i, k + 1] < lo or cum[i, k] > hi:
                continue
            d, sk = _project(path, cum, i, k, pos[i, 0], pos[i, 1], lo, hi)
            if d <= best_d + tie and sk > best_s:
                best_s = sk
        s[i] = min(best_s, cum[i, n_seg])


@numba.njit(cache=True, inline="always")
def _project(path, cum, i, k, x, y, lo, hi):
    """Distance from (x, y) to segment k of polyline i clipped to arc lengths [lo, hi], and the arc
    length of the nearest point."""
    ax, ay = path[i, k, 0], path[i, k, 1]
    dx, dy = path[i, k + 1, 0] - ax, path[i, k + 1, 1] - ay
    length = cum[i, k + 1] - cum[i, k]
    t = ((x - ax) * dx + (y - ay) * dy) / (length * length) if length > 0 else 0.0
    t_lo = (lo - cum[i, k]) / length if length > 0 else 0.0
    t_hi = (hi - cum[i, k]) / length if length > 0 else 1.0
    t = min(max(t, max(t_lo, 0.0)), min(t_hi, 1.0))
    px, py = ax + t * dx, ay + t * dy
    return math.hypot(x - px, y - py), cum[i, k] + t * length


class PathLeader:
    """The expert's answer for any student state, for imitation labels (DAgger relabels the
    student's own states): track the student's progress along the expert's right-hand walk and
    pursue the point ``lookahead`` metres further along it.

    The walk is the one the expert itself walks (``RightHandExpert``'s polylines); the lookahead cuts
    corners and turns the student back out of a dead end about ``lookahead / 2`` before its end, where
    the LiDAR sees its three walls. A target behind the student is always turned to through the left
    (counter-clockwise), as the right-hand rule turns around, so mid-turn states get one label.
    """

    def __init__(
        self,
        walker: RightHandExpert,
        lookahead: float = 0.5,
        window: float = 0.6,
        tie: float = 0.1,
        behind: float = 2.5,
    ):
        self.walker = walker
        self.lookahead = float(lookahead)
        self.window = float(window)
        self.tie = float(tie)
        self.behind = float(behind)  # rad: a bearing beyond this is "behind"
        self.progress = np.zeros(len(walker.s))

    def restart(self, ids: np.ndarray) -> None:
        self.progress[ids] = 0.0

    def track(self, pos: np.ndarray) -> None:
        """Update every student's progress from its footprint centre ``pos`` (n, 2)."""
        w = self.walker
        _track(
            w.path,
            w.cum,
            w.count,
            np.ascontiguousarray(pos, np.float64),
            self.progress,
            0.5 * self.window,
            self.window,
            self.tie,
        )

    def targets(self) -> np.ndarray:
        """(n, 2): the point ``lookahead`` beyond each student's progress on its walk."""
        w = self.walker
        s = self.progress + self.lookahead
        seg = np.zeros(len(s), np.int64)
        out, heading = np.zeros((len(s), 2)), np.zeros(len(s))
        _advance(w.path, w.cum, w.count, s, seg, out, heading)
        return out

    def actions(
        self, pos: np.ndarray, yaw: np.ndarray, max_linear: float, max_angular: float, reverse: bool = False
    ) -> np.ndarray:
        """(n, 2) actions in [-1, 1]: pursuit of ``targets()`` by students at ``pos``, ``yaw``."""
        return pursuit_action(
            pos, yaw, self.targets(), max_linear, max_angular, reverse, slow_distance=self.lookahead, behind=self.behind
        )
