"""Mazes for the maze task: a seeded generator, a plain-text format, and their MuJoCo walls.

Blocks.  Every maze is a grid of blocks, ``wall`` (H, W) bool, row 0 the northern (+y) row and
column 0 the western (-x) one, centred on the world origin; each row and column has its own size
in metres.  The right-hand expert (torchrl_nav/tasks/maze/right_hand.py) walks these blocks, the
exit is a free block of the outer ring, and the student starts at a block's centre.

Generated mazes have R x C cells of ``corridor`` m, separated by walls ``thickness`` m thick:
blocks (2R + 1) x (2C + 1), odd rows and columns ``corridor`` wide (cells), even ones ``thickness``
wide (walls; the blocks where wall lines cross are posts).  A generator run is a pure function
of the maze's seed and the parameters:
  1. a perfect maze (one path between any two cells) by a randomised depth-first search;
  2. ``loops``: that fraction of the interior walls still standing is removed at random, which
     adds loops and shortens dead ends (0: perfect; 1: an open field);
  3. the exit: one edge of the outer wall, at random, is removed;
  4. the start: a cell at least ``start_distance`` x the largest passage distance from the exit
     cell (0: anywhere), with a random heading for the expert; the right-hand walk from there is
     run and kept only if it reaches the exit (with loops, a start whose right hand touches a wall
     island would circle it forever), so every generated maze is one the expert exits.
Train and test sets.  Train mazes have even seeds, test mazes odd ones (``maze_seed(k, set)`` =
2 k + {0 train, 1 test}), so the two sets never share a seed; the task draws k per (run seed,
env, episode).  Any maze can be rebuilt from its seed alone (``generate_maze``).

Text mazes (``env.maze_file``): one character per block, each a square ``cell_size`` m on a side
(the task's default: the corridor width)::

    #########
    #S    # #
    # ### # #
    #   #   E
    #########

``#`` wall, ``S`` start, ``E`` exit, `` `` or ``.`` free.  Rows are equally long, the outer ring
is wall except the exit (not a corner), the start is inside, and the right-hand walk from S must
reach E.  Every problem is one sentence naming ``env.maze_file``.  ``Maze.to_text`` writes any
maze in this format (a generated maze's thin walls then become full blocks).

MuJoCo walls.  Compiling a model per episode would be far too slow for a batched env, so a
generated configuration compiles ONE model with a fixed budget of wall slots: one static box geom
of the world body per cell edge of the largest grid allowed (``max_cells``), whose position the task
gives per-simulation values (``Batch.expand("geom_pos")``); as mocap bodies, 60 slots made every
physics step 2.2x as slow (8.8 against 4.0 ms for 256 sims), for kinematics of bodies that never
move between resets.  Each slot is a box ``corridor + 2 thickness`` long
and ``thickness`` thick (an edge plus the posts at both ends, so corners close exactly; horizontal
slots lie along x, vertical ones along y).  Every maze of R x C cells is a subset of the edges of
its grid: a new episode moves the slots of its walls into place and parks the others 100 m away,
beyond any LiDAR range.  A post with no wall left around it (loops) disappears with them, and the
block grid says so too, so the expert, the collision checks and the LiDAR see the same walls.  A
text maze is the same every episode: its walls are static boxes (runs of ``#`` merged per row).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numba
import numpy as np

from torchrl_nav.envs.streams import EnvStreams
from torchrl_nav.errors import ConfigError
from torchrl_nav.paths import REPO_ROOT
from torchrl_nav.tasks.maze.right_hand import max_path_blocks, right_hand_path, walk
from torchrl_nav.user_files import check_size

REPO = REPO_ROOT
PARK = 100.0  # parked wall slots wait this far away
LIDAR_GROUPS = np.array([1, 0, 0, 0, 0, 0], np.uint8)  # the LiDAR sees walls (group 0) only
PARKED_GROUP = 4  # a parked slot's group: hidden from the LiDAR, so a ray does not even test it
FREE_CHARS = " ."
TEXT_KEY = "env.maze_file"
SETS = ("train", "test")
OUTWARD = {0: (0.0, 1.0), 1: (0.0, -1.0), 2: (-1.0, 0.0), 3: (1.0, 0.0)}  # ring side -> direction


def maze_seed(k: np.ndarray, maze_set: str) -> np.ndarray:
    """The seeds of the train (even) or test (odd) set: 2 k + {0, 1}."""
    return 2 * np.asarray(k, np.int64) + SETS.index(maze_set)


def uniforms_needed(rows: int, cols: int) -> int:
    """Uniform draws one generator run may use (depth-first search, loops, exit, start tries)."""
    return 3 * rows * cols + 2 * (rows + cols) + 48


# ---- the generator (compiled) ------------------------------------------------------------


@numba.njit(cache=True)
def _carve(u, rows, cols, h_wall, v_wall):
    """A perfect maze by randomised depth-first search; returns the draws used.
    h_wall (rows + 1, cols): the wall on the north side of cell row r (r = rows: the south edge);
    v_wall (rows, cols + 1): the wall on the west side of cell column c (c = cols: the east edge)."""
    h_wall[:] = True
    v_wall[:] = True
    visited = np.zeros((rows, cols), np.bool_)
    stack = np.empty(rows * cols, np.int64)
    options = np.empty(4, np.int64)
    first = min(int(u[0] * rows * cols), rows * cols - 1)
    k = 1
    visited[first // cols, first % cols] = True
    stack[0] = first
    top = 1
    while top > 0:
        cell = stack[top - 1]
        r, c = cell // cols, cell % cols
        m = 0
        if c + 1 < cols and not visited[r, c + 1]:
            options[m] = 0
            m += 1
        if r > 0 and not visited[r - 1, c]:
            options[m] = 1
            m += 1
        if c > 0 and not visited[r, c - 1]:
            options[m] = 2
            m += 1
        if r + 1 < rows and not visited[r + 1, c]:
            options[m] = 3
            m += 1
        if m == 0:
            top -= 1
            continue
        d = options[min(int(u[k] * m), m - 1)]
        k += 1
        if d == 0:
            v_wall[r, c + 1] = False
            c += 1
        elif d == 1:
            h_wall[r, c] = False
            r -= 1
        elif d == 2:
            v_wall[r, c] = False
            c -= 1
        else:
            h_wall[r + 1, c] = False
            r += 1
        visited[r, c] = True
        stack[top] = r * cols + c
        top += 1
    return k


@numba.njit(cache=True)
def _open_loops(u, k, rows, cols, loops, h_wall, v_wall):
    """Remove round(loops x standing interior walls) of them at random; returns the draws used so far."""
    total = (rows - 1) * cols + rows * (cols - 1)
    kind = np.empty(total, np.int64)
    rr = np.empty(total, np.int64)
    cc = np.empty(total, np.int64)
    n = 0
    for r in range(1, rows):
        for c in range(cols):
            if h_wall[r, c]:
                kind[n], rr[n], cc[n] = 0, r, c
                n += 1
    for r in range(rows):
        for c in range(1, cols):
            if v_wall[r, c]:
                kind[n], rr[n], cc[n] = 1, r, c
                n += 1
    count = min(int(loops * n + 0.5), n)
    for j in range(count):  # a partial Fisher-Yates shuffle picks them
        pick = j + min(int(u[k] * (n - j)), n - j - 1)
        k += 1
        kind[j], kind[pick] = kind[pick], kind[j]
        rr[j], rr[pick] = rr[pick], rr[j]
        cc[j], cc[pick] = cc[pick], cc[j]
        if kind[j] == 0:
            h_wall[rr[j], cc[j]] = False
        else:
            v_wall[rr[j], cc[j]] = False
    return k


@numba.njit(cache=True)
def _edge_blocks(h_wall, v_wall, rows, cols, block):
    """The block grid (2 rows + 1, 2 cols + 1) of an edge maze: cells free, edges as they are,
    a post a wall when any of the (up to) four edges meeting there is."""
    block[:] = False
    for r in range(rows + 1):
        for c in range(cols):
            block[2 * r, 2 * c + 1] = h_wall[r, c]
    for r in range(rows):
        for c in range(cols + 1):
            block[2 * r + 1, 2 * c] = v_wall[r, c]
    for r in range(rows + 1):
        for c in range(cols + 1):
            post = False
            if c > 0 and h_wall[r, c - 1]:
                post = True
            if c < cols and h_wall[r, c]:
                post = True
            if r > 0 and v_wall[r - 1, c]:
                post = True
            if r < rows and v_wall[r, c]:
                post = True
            block[2 * r, 2 * c] = post


@numba.njit(cache=True)
def _passage_distance(h_wall, v_wall, rows, cols, er, ec):
    """Cells' passage distances (in cells) from cell (er, ec); -1 where unreachable."""
    dist = np.full((rows, cols), -1, np.int64)
    queue = np.empty(rows * cols, np.int64)
    dist[er, ec] = 0
    queue[0] = er * cols + ec
    head, tail = 0, 1
    while head < tail:
        cell = queue[head]
        head += 1
        r, c = cell // cols, cell % cols
        for d in range(4):
            if d == 0:
                ok, nr, nc = c + 1 < cols and not v_wall[r, c + 1], r, c + 1
            elif d == 1:
                ok, nr, nc = r > 0 and not h_wall[r, c], r - 1, c
            elif d == 2:
                ok, nr, nc = c > 0 and not v_wall[r, c], r, c - 1
            else:
                ok, nr, nc = r + 1 < rows and not h_wall[r + 1, c], r + 1, c
            if ok and dist[nr, nc] < 0:
                dist[nr, nc] = dist[r, c] + 1
                queue[tail] = nr * cols + nc
                tail += 1
    return dist


@numba.njit(cache=True)
def _generate(u, rows, cols, loops, start_distance, h_wall, v_wall, block, start, heading, exit_block, path, count):
    """One maze per row of u (m, K): walls, block grid, start block and heading, exit block, and the
    right-hand walk (its length in ``count``; negative if no start was found, which cannot happen)."""
    for i in range(u.shape[0]):
        ui = u[i]
        k = _carve(ui, rows, cols, h_wall[i], v_wall[i])
        k = _open_loops(ui, k, rows, cols, loops, h_wall[i], v_wall[i])
        e = min(int(ui[k] * 2 * (rows + cols)), 2 * (rows + cols) - 1)
        k += 1
        if e < cols:
            h_wall[i, 0, e] = False
            er, ec, exr, exc = 0, e, 0, 2 * e + 1
        elif e < 2 * cols:
            e -= cols
            h_wall[i, rows, e] = False
            er, ec, exr, exc = rows - 1, e, 2 * rows, 2 * e + 1
        elif e < 2 * cols + rows:
            e -= 2 * cols
            v_wall[i, e, 0] = False
            er, ec, exr, exc = e, 0, 2 * e + 1, 0
        else:
            e -= 2 * cols + rows
            v_wall[i, e, cols] = False
            er, ec, exr, exc = e, cols - 1, 2 * e + 1, 2 * cols
        exit_block[i, 0], exit_block[i, 1] = exr, exc
        _edge_blocks(h_wall[i], v_wall[i], rows, cols, block[i])
        dist = _passage_distance(h_wall[i], v_wall[i], rows, cols, er, ec)
        threshold = start_distance * dist.max()
        candidates = np.empty(rows * cols, np.int64)
        nc = 0
        for cell in range(rows * cols):
            if dist[cell // cols, cell % cols] >= threshold - 1e-9:
                candidates[nc] = cell
                nc += 1
        count[i] = -1
        # random (cell, heading) tries, then every candidate and heading in turn, then every cell
        for t in range(16 + 4 * nc + 4 * rows * cols):
            if t < 16:
                cell = candidates[min(int(ui[k] * nc), nc - 1)]
                d = min(int(ui[k + 1] * 4), 3)
                k += 2
            elif t < 16 + 4 * nc:
                cell, d = candidates[(t - 16) // 4], (t - 16) % 4
            else:
                cell, d = (t - 16 - 4 * nc) // 4, (t - 16 - 4 * nc) % 4
            sr, sc = 2 * (cell // cols) + 1, 2 * (cell % cols) + 1
            n = walk(block[i], sr, sc, d, exr, exc, path[i])
            if n > 0:
                start[i, 0], start[i, 1] = sr, sc
                heading[i] = d
                count[i] = n
                break


@dataclass
class EdgeMazes:
    """A batch of generated mazes of one grid size, as arrays (see ``_generate``)."""

    rows: int
    cols: int
    seeds: np.ndarray  # (m,)
    h_wall: np.ndarray  # (m, rows + 1, cols)
    v_wall: np.ndarray  # (m, rows, cols + 1)
    block: np.ndarray  # (m, 2 rows + 1, 2 cols + 1)
    start: np.ndarray  # (m, 2) block
    heading: np.ndarray  # (m,) the expert's starting heading (0 E, 1 N, 2 W, 3 S)
    exit: np.ndarray  # (m, 2) block
    path: np.ndarray  # (m, L, 2) the right-hand walk's blocks
    count: np.ndarray  # (m,) its length


def check_grid(cells, key: str = "env.cells") -> tuple[int, int]:
    """[columns, rows] of a grid, both integers >= 2."""
    ok = (
        isinstance(cells, (list, tuple))
        and len(cells) == 2
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= 2 for v in cells)
    )
    if not ok:
        raise ConfigError(key, cells, "expected [columns, rows], integers >= 2")
    return int(cells[0]), int(cells[1])


def generate_mazes(seeds, cells, loops: float = 0.0, start_distance: float = 0.5) -> EdgeMazes:
    """The mazes of ``seeds`` with ``cells`` = [columns, rows]; each is a pure function of its seed."""
    cols, rows = check_grid(cells)
    if not 0.0 <= loops <= 1.0:
        raise ConfigError("env.loops", loops, "it must be a fraction in [0, 1]")
    if not 0.0 <= start_distance <= 1.0:
        raise ConfigError("env.start_distance", start_distance, "it must be a fraction in [0, 1]")
    seeds = np.atleast_1d(np.asarray(seeds, np.int64))
    m = len(seeds)
    streams = EnvStreams(0, m, env_ids=seeds.astype(np.uint64))
    u = streams.uniform("maze", np.arange(m), uniforms_needed(rows, cols))
    h, w = 2 * rows + 1, 2 * cols + 1
    out = EdgeMazes(
        rows,
        cols,
        seeds,
        np.zeros((m, rows + 1, cols), np.bool_),
        np.zeros((m, rows, cols + 1), np.bool_),
        np.zeros((m, h, w), np.bool_),
        np.zeros((m, 2), np.int64),
        np.zeros(m, np.int64),
        np.zeros((m, 2), np.int64),
        np.zeros((m, max_path_blocks(h, w), 2), np.int64),
        np.zeros(m, np.int64),
    )
    _generate(
        u,
        rows,
        cols,
        float(loops),
        float(start_distance),
        out.h_wall,
        out.v_wall,
        out.block,
        out.start,
        out.heading,
        out.exit,
        out.path,
        out.count,
    )
    if (out.count <= 0).any():  # a walk from the cell next to the exit always gets out; kept as a guard
        bad = int(seeds[np.argmax(out.count <= 0)])
        raise ConfigError(
            "env.cells", list(cells), f"maze seed {bad} has no start from which the right-hand rule reaches the exit"
        )
    return out


# ---- one maze -------------------------------------------------------------------------------


@dataclass
class Maze:
    wall: np.ndarray  # (H, W) bool blocks, row 0 north
    row_size: np.ndarray  # (H,) m
    col_size: np.ndarray  # (W,) m
    start: tuple  # block (row, column)
    heading: int  # the expert's starting heading (0 E, 1 N, 2 W, 3 S)
    exit: tuple  # block on the outer ring
    path: np.ndarray  # (k, 2) the right-hand walk's blocks, start to exit
    corridor: float  # corridor width (m)
    pitch: float  # m from one cell's centre to the next
    seed: int = -1  # generated mazes: their seed

    @property
    def size(self) -> tuple[float, float]:
        """Outer width (x) and depth (y) in metres."""
        return float(self.col_size.sum()), float(self.row_size.sum())

    def centers(self) -> tuple[np.ndarray, np.ndarray]:
        """x of each column (W,) and y of each row (H,): block centres, the maze centred on the origin."""
        return block_centers(self.row_size, self.col_size)

    def points(self, blocks: np.ndarray) -> np.ndarray:
        """World centres (k, 2) of blocks (k, 2) = (row, column)."""
        xs, ys = self.centers()
        blocks = np.asarray(blocks, np.int64)
        return np.stack([xs[blocks[:, 1]], ys[blocks[:, 0]]], axis=1)

    def wall_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres (B, 2) and half extents (B, 2) of the wall blocks, runs along a row merged."""
        xs, ys = self.centers()
        left = np.concatenate([[0.0], np.cumsum(self.col_size)]) - self.size[0] / 2
        centers, halves = [], []
        for r, row in enumerate(self.wall):
            c = 0
            while c < len(row):
                if not row[c]:
                    c += 1
                    continue
                end = c
                while end + 1 < len(row) and row[end + 1]:
                    end += 1
                x0, x1 = left[c], left[end + 1]
                centers.append(((x0 + x1) / 2, ys[r]))
                halves.append(((x1 - x0) / 2, self.row_size[r] / 2))
                c = end + 1
        return np.asarray(centers, float).reshape(-1, 2), np.asarray(halves, float).reshape(-1, 2)

    def to_text(self) -> str:
        """The maze in the text format (one character per block)."""
        rows = [["#" if w else " " for w in row] for row in self.wall]
        rows[self.start[0]][self.start[1]] = "S"
        rows[self.exit[0]][self.exit[1]] = "E"
        return "\n".join("".join(r) for r in rows) + "\n"


def block_centers(row_size: np.ndarray, col_size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Block centres: x per column (W,), y per row (H,), row 0 at the top, centred on the origin."""
    xs = np.cumsum(col_size) - col_size / 2 - col_size.sum() / 2
    ys = row_size.sum() / 2 - (np.cumsum(row_size) - row_size / 2)
    return xs, ys


def edge_sizes(rows: int, cols: int, corridor: float, thickness: float) -> tuple[np.ndarray, np.ndarray]:
    """Row and column sizes of a generated maze's blocks: walls at even indices, cells at odd ones."""

    def sizes(k):
        out = np.full(2 * k + 1, float(thickness))
        out[1::2] = corridor
        return out

    return sizes(rows), sizes(cols)


def generate_maze(
    seed: int,
    cells=(5, 5),
    corridor: float = 1.0,
    thickness: float = 0.1,
    loops: float = 0.0,
    start_distance: float = 0.5,
) -> Maze:
    """The generated maze of one seed, as a ``Maze``."""
    batch = generate_mazes([seed], list(cells), loops, start_distance)
    rows, cols = edge_sizes(batch.rows, batch.cols, corridor, thickness)
    return Maze(
        batch.block[0].copy(),
        rows,
        cols,
        tuple(int(v) for v in batch.start[0]),
        int(batch.heading[0]),
        tuple(int(v) for v in batch.exit[0]),
        batch.path[0, : batch.count[0]].copy(),
        float(corridor),
        float(corridor + thickness),
        int(seed),
    )


def ring_side(block, shape) -> int:
    """Which side of the outer ring a block is on: 0 north, 1 south, 2 west, 3 east (-1: inside)."""
    r, c = block
    h, w = shape
    if r == 0:
        return 0
    if r == h - 1:
        return 1
    if c == 0:
        return 2
    if c == w - 1:
        return 3
    return -1


# ---- text mazes -----------------------------------------------------------------------------


def _text_error(path: str, allowed: str) -> ConfigError:
    return ConfigError(TEXT_KEY, path, allowed)


def parse_maze_text(text: str, cell_size: float, source: str = "<text>") -> Maze:
    """A text maze (see the module docstring); every problem is one sentence naming env.maze_file."""
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    while lines and not lines[-1].strip():
        lines.pop()
    while lines and not lines[0].strip():
        lines.pop(0)
    if not lines:
        raise _text_error(
            source, "the file is empty; draw the maze with # (wall), S (start), E (exit), space or . (free)"
        )
    for i, line in enumerate(lines):
        for j, ch in enumerate(line):
            if ch not in "#SE" + FREE_CHARS:
                raise _text_error(
                    source,
                    f"line {i + 1}, column {j + 1} holds {ch!r}; use # (wall), S (start), E (exit), space or . (free)",
                )
    width = len(lines[0])
    for i, line in enumerate(lines):
        if len(line) != width:
            raise _text_error(
                source,
                f"line {i + 1} has {len(line)} characters and line 1 has {width}; every "
                f"row must be equally long (ragged rows)",
            )
    if len(lines) < 3 or width < 3:
        raise _text_error(source, f"the maze is {width} x {len(lines)} characters; it needs at least 3 x 3")
    grid = np.array([list(line) for line in lines])
    for ch, name in (("S", "start"), ("E", "exit")):
        count = int((grid == ch).sum())
        if count != 1:
            found = "no" if count == 0 else str(count)
            raise _text_error(
                source,
                f"it has {found} {ch} ({name}) characters; a maze has exactly one "
                f"{ch} ({'inside the outer wall' if ch == 'S' else 'a gap in the outer wall'})",
            )
    start = tuple(int(v) for v in np.argwhere(grid == "S")[0])
    exit_block = tuple(int(v) for v in np.argwhere(grid == "E")[0])
    h, w = grid.shape
    if ring_side(start, grid.shape) >= 0:
        raise _text_error(
            source, f"S (line {start[0] + 1}, column {start[1] + 1}) is on the outer wall; the start must be inside"
        )
    corner = exit_block[0] in (0, h - 1) and exit_block[1] in (0, w - 1)
    if ring_side(exit_block, grid.shape) < 0 or corner:
        raise _text_error(
            source,
            f"E (line {exit_block[0] + 1}, column {exit_block[1] + 1}) must be a gap in the "
            f"outer wall (the first or last line or column, not a corner)",
        )
    ring = np.zeros(grid.shape, bool)
    ring[[0, -1], :] = True
    ring[:, [0, -1]] = True
    open_ring = np.argwhere(ring & (grid != "#") & (grid != "E"))
    if len(open_ring):
        r, c = (int(v) for v in open_ring[0])
        raise _text_error(
            source, f"line {r + 1}, column {c + 1} is on the outer wall and must be # (only the exit E opens it)"
        )
    wall = grid == "#"
    if not _reachable(wall, start, exit_block):
        raise _text_error(source, "E cannot be reached from S (walls separate them)")
    heading, path = _text_start(wall, start, exit_block)
    if path is None:
        raise _text_error(
            source,
            "the right-hand rule from S never reaches E (S's nearest wall is an island not "
            "connected to the outer wall); move S next to a wall that joins the outer wall",
        )
    size = np.full(h, float(cell_size)), np.full(w, float(cell_size))
    return Maze(wall, size[0], size[1], start, heading, exit_block, path, float(cell_size), float(cell_size))


def _reachable(wall: np.ndarray, start, goal) -> bool:
    seen = np.zeros(wall.shape, bool)
    todo = [tuple(start)]
    seen[todo[0]] = True
    while todo:
        r, c = todo.pop()
        if (r, c) == tuple(goal):
            return True
        for dr, dc in ((0, 1), (-1, 0), (0, -1), (1, 0)):
            rr, cc = r + dr, c + dc
            if 0 <= rr < wall.shape[0] and 0 <= cc < wall.shape[1] and not wall[rr, cc] and not seen[rr, cc]:
                seen[rr, cc] = True
                todo.append((rr, cc))
    return False


def _text_start(wall: np.ndarray, start, exit_block):
    """The expert's starting heading in a text maze: the first of E, N, W, S whose walk exits, trying first
    the headings with a wall at the right hand and the way ahead free; (heading, path) or (None, None)."""

    def blocked(r, c):
        return not (0 <= r < wall.shape[0] and 0 <= c < wall.shape[1]) or wall[r, c]

    drow, dcol = (0, -1, 0, 1), (1, 0, -1, 0)
    r, c = start

    def rank(d):
        rd = (d + 3) % 4
        return (0 if blocked(r + drow[rd], c + dcol[rd]) else 1) + (0 if not blocked(r + drow[d], c + dcol[d]) else 2)

    for d in sorted(range(4), key=rank):
        path, exited = right_hand_path(wall, start, d, exit_block)
        if exited:
            return d, path
    return None, None


def resolve_path(path: str | Path) -> Path:
    path = Path(path)
    if not path.is_absolute() and not path.exists():
        path = REPO / path  # scenarios/... from anywhere
    return path


def load_maze_file(path: str | Path, cell_size: float) -> Maze:
    """Read a text maze; a missing or malformed file stops with one sentence naming env.maze_file."""
    full = resolve_path(path)
    if not full.is_file():
        raise _text_error(str(path), "expected an existing text maze file (e.g. scenarios/mazes/small.txt)")
    check_size(full, "env.maze_file", "maze")
    try:
        text = full.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise _text_error(str(path), f"the file must be readable text ({type(err).__name__})") from None
    return parse_maze_text(text, cell_size, str(path))


# ---- the MuJoCo model ------------------------------------------------------------------------


def edge_slot_halves(max_rows: int, max_cols: int, corridor: float, thickness: float) -> tuple[np.ndarray, int]:
    """Half extents (S, 2) of the wall slots of a (max_rows x max_cols)-cell grid: first the
    (max_rows + 1) x max_cols horizontal edges (along x), then the max_rows x (max_cols + 1) vertical
    ones (along y); and the number of horizontal slots."""
    length = corridor + 2 * thickness
    num_h = (max_rows + 1) * max_cols
    num_v = max_rows * (max_cols + 1)
    halves = np.concatenate(
        [np.tile([[length / 2, thickness / 2]], (num_h, 1)), np.tile([[thickness / 2, length / 2]], (num_v, 1))]
    )
    return halves, num_h


@dataclass(frozen=True)
class EdgeGrid:
    """The geometry every generated maze of one grid shares: block sizes and centres, and where
    each wall slot of the grid stands (horizontal edges (rows + 1, cols, 2), vertical (rows, cols + 1, 2))."""

    row_size: np.ndarray
    col_size: np.ndarray
    xs: np.ndarray
    ys: np.ndarray
    h_here: np.ndarray
    v_here: np.ndarray


@functools.lru_cache(maxsize=16)
def edge_grid(rows: int, cols: int, corridor: float, thickness: float) -> EdgeGrid:
    """Computed once per grid shape: every episode reset of a batched maze env reads it."""
    row_size, col_size = edge_sizes(rows, cols, corridor, thickness)
    xs, ys = block_centers(row_size, col_size)
    h_here = np.stack(np.meshgrid(xs[1::2], ys[0::2]), axis=-1)
    v_here = np.stack(np.meshgrid(xs[0::2], ys[1::2]), axis=-1)
    for a in (row_size, col_size, xs, ys, h_here, v_here):
        a.flags.writeable = False  # shared by every caller
    return EdgeGrid(row_size, col_size, xs, ys, h_here, v_here)


def edge_slot_centers(mazes: EdgeMazes, max_rows: int, max_cols: int, corridor: float, thickness: float) -> np.ndarray:
    """(m, S, 2) centre of every wall slot for each maze of the batch: its walls in place, the rest parked."""
    m, rows, cols = len(mazes.seeds), mazes.rows, mazes.cols
    grid = edge_grid(rows, cols, float(corridor), float(thickness))
    h_center = np.full((m, max_rows + 1, max_cols, 2), PARK)
    v_center = np.full((m, max_rows, max_cols + 1, 2), PARK)
    h_here, v_here = grid.h_here[None], grid.v_here[None]
    h_center[:, : rows + 1, :cols] = np.where(mazes.h_wall[..., None], h_here, PARK)
    v_center[:, :rows, : cols + 1] = np.where(mazes.v_wall[..., None], v_here, PARK)
    return np.concatenate([h_center.reshape(m, -1, 2), v_center.reshape(m, -1, 2)], axis=1)


def build_maze_model(
    robot_mjcf: Path,
    wall_halves: np.ndarray,
    wall_height: float,
    static_centers: np.ndarray | None = None,
    extent: float = 10.0,
    marker_radius: float = 0.08,
) -> mujoco.MjModel:
    """The robot's MJCF plus a floor, the walls and two markers (the expert, the exit; the LiDAR sees
    neither). Every wall is a static box of the world body named ``wall<i>``: at ``static_centers``,
    or without them a slot parked 100 m away until the task moves it (per-simulation geom_pos)."""
    spec = mujoco.MjSpec.from_file(str(robot_mjcf))
    world = spec.worldbody
    world.add_light(pos=[0, 0, 8], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[extent, extent, 0.1],
        rgba=[0.85, 0.85, 0.8, 1],
        group=3,
        contype=0,
        conaffinity=0,
    )
    box, cyl = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER
    hz = wall_height / 2
    for i, (hx, hy) in enumerate(wall_halves):
        cx, cy = (PARK, PARK) if static_centers is None else static_centers[i]
        world.add_geom(
            name=f"wall{i}",
            type=box,
            size=[hx, hy, hz],
            pos=[cx, cy, hz],
            rgba=[0.6, 0.6, 0.65, 1],
            group=0,
            contype=0,
            conaffinity=0,
        )
    expert = world.add_body(name="expert", mocap=True, pos=[0, 0, 0.05])
    expert.add_geom(
        type=cyl, size=[marker_radius, 0.05, 0], rgba=[0.1, 0.7, 0.2, 0.8], group=3, contype=0, conaffinity=0
    )
    exit_marker = world.add_body(name="exit", mocap=True, pos=[PARK, PARK, 0.005])
    exit_marker.add_geom(
        type=cyl, size=[marker_radius * 2, 0.005, 0], rgba=[0.9, 0.1, 0.1, 0.6], group=3, contype=0, conaffinity=0
    )
    return spec.compile()


__all__ = [
    "Maze",
    "EdgeMazes",
    "generate_maze",
    "generate_mazes",
    "parse_maze_text",
    "load_maze_file",
    "build_maze_model",
    "maze_seed",
    "edge_slot_centers",
    "edge_slot_halves",
    "block_centers",
    "edge_sizes",
    "edge_grid",
    "ring_side",
    "LIDAR_GROUPS",
    "PARK",
    "PARKED_GROUP",
    "SETS",
]
