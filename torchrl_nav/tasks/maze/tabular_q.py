"""Tabular Q-learning on a grid maze: the baseline the maze paper starts from
(docs/papers/maze_imitation.md, "Motivation"): on a 27 x 27 grid maze with the actions up,
down, left, right a Q-table finds the exit, but it is a map of that one maze, so a new maze means
training from zero.

The grid.  A maze's block grid (``Maze.wall`` (H, W), row 0 the north; a generated maze of
13 x 13 cells has 27 x 27 blocks, see torchrl_nav/tasks/maze/generator.py) with one state per block, the
table indexed by (row, column): the same table can be run on any maze of the same size, which is
exactly the paper's test.  A move into a wall or off the grid leaves the agent where it is.

The task.  Episodes start at the maze's start block; every move earns ``step_reward`` (-1), the
move into the exit block earns ``exit_reward`` instead and ends the episode; ``max_steps`` moves
end it too.

The learner.  One-step Q-learning,

    Q[s, a] += alpha * (r + gamma * max_b Q[s', b] - Q[s, a])      (no max term at the exit),

epsilon-greedy with ties broken at random, Q starting at 0: with negative step rewards every
untried action looks best, so the first episodes sweep the maze instead of wandering.  A run is
a pure function of the maze and ``seed``.  It has converged when the greedy walk from the start
(ties: the first action) reaches the exit in the breadth-first-search shortest number of moves,
and keeps doing so after ``patience`` episodes in a row; training stops there.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks.maze.generator import Maze, check_grid, generate_maze

ACTIONS = ("up", "down", "left", "right")
MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))  # (row, column) steps; row 0 is the north
KEY = "grid_q"
RANDOM_BLOCK = 1 << 16  # uniforms drawn from the generator at a time


@dataclass(frozen=True)
class GridMaze:
    """A block grid, ``wall`` (H, W) bool, with a free start block and a free exit block."""

    wall: np.ndarray
    start: tuple[int, int]
    exit: tuple[int, int]

    def __post_init__(self):
        wall = np.asarray(self.wall)
        if wall.ndim != 2 or wall.dtype != bool or min(wall.shape) < 2:
            raise ConfigError(
                f"{KEY}.maze",
                f"an array of shape {wall.shape} ({wall.dtype})",
                "the maze is a 2D bool array of walls, at least 2 x 2",
            )
        for name in ("start", "exit"):
            block = tuple(getattr(self, name))
            inside = len(block) == 2 and all(0 <= v < n for v, n in zip(block, wall.shape, strict=True))
            if not inside or wall[block]:
                raise ConfigError(
                    f"{KEY}.{name}", block, f"it must be a free block of the {wall.shape[0]} x {wall.shape[1]} grid"
                )
        object.__setattr__(self, "start", tuple(int(v) for v in self.start))
        object.__setattr__(self, "exit", tuple(int(v) for v in self.exit))

    @classmethod
    def from_maze(cls, maze: Maze) -> GridMaze:
        return cls(np.asarray(maze.wall, bool), tuple(maze.start), tuple(maze.exit))

    @classmethod
    def from_text(cls, text: str) -> GridMaze:
        """``#`` wall, ``S`` start, ``E`` exit, space or ``.`` free; rows equally long."""
        rows = text.strip("\n").split("\n")
        if not rows or len({len(r) for r in rows}) != 1:
            raise ConfigError(f"{KEY}.maze", text, "rows of #, S, E, space or . all equally long")
        grid = np.array([list(r) for r in rows])
        bad = sorted(set(grid.ravel()) - set("#SE ."))
        if bad:
            raise ConfigError(f"{KEY}.maze", bad[0], "the characters are # (wall), S, E, space or . (free)")
        marks = {}
        for ch in "SE":
            where = np.argwhere(grid == ch)
            if len(where) != 1:
                raise ConfigError(f"{KEY}.maze", f"{len(where)} {ch}", f"exactly one {ch} is allowed")
            marks[ch] = tuple(int(v) for v in where[0])
        return cls(grid == "#", marks["S"], marks["E"])

    @property
    def shape(self) -> tuple[int, int]:
        return tuple(np.asarray(self.wall).shape)

    def index(self, block) -> int:
        return int(block[0]) * self.shape[1] + int(block[1])

    def transitions(self) -> np.ndarray:
        """(H * W, 4): the state each action leads to from each state (blocked: the same state)."""
        h, w = self.shape
        rows, cols = np.divmod(np.arange(h * w), w)
        out = np.empty((h * w, len(MOVES)), np.int64)
        for a, (dr, dc) in enumerate(MOVES):
            r, c = rows + dr, cols + dc
            ok = (r >= 0) & (r < h) & (c >= 0) & (c < w)
            ok[ok] = ~np.asarray(self.wall)[r[ok], c[ok]]
            out[:, a] = np.where(ok, r * w + c, rows * w + cols)
        return out

    def shortest_path_length(self) -> int | None:
        """Moves on a shortest start-to-exit path (breadth-first search); None if the exit is walled off."""
        nxt = self.transitions()
        start, goal = self.index(self.start), self.index(self.exit)
        dist = {start: 0}
        todo = deque([start])
        while todo:
            s = todo.popleft()
            if s == goal:
                return dist[s]
            for t in nxt[s]:
                if int(t) not in dist:
                    dist[int(t)] = dist[s] + 1
                    todo.append(int(t))
        return None


def grid_maze(seed: int, cells=(13, 13)) -> GridMaze:
    """The block grid of the generated maze of ``seed`` (13 x 13 cells: 27 x 27 blocks)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"{KEY}.maze_seed", seed, "it must be an integer >= 0")
    cols, rows = check_grid(list(cells) if isinstance(cells, tuple) else cells, f"{KEY}.cells")
    return GridMaze.from_maze(generate_maze(int(seed), (cols, rows)))


@dataclass
class QLearningParams:
    episodes: int = 3000  # the most training episodes (training stops once converged)
    max_steps: int = 5000  # moves per episode before it is cut off
    alpha: float = 0.5  # learning rate
    gamma: float = 0.99  # discount
    epsilon: float = 0.1  # exploration: the chance of a random action
    step_reward: float = -1.0  # per move
    exit_reward: float = 10.0  # for the move into the exit
    patience: int = 10  # converged: the greedy walk is shortest this many episodes in a row
    seed: int = 0


def check_params(p: QLearningParams) -> QLearningParams:
    """Every problem is one ConfigError naming ``grid_q.<key>``, its value and what is allowed."""
    for key in ("episodes", "max_steps", "patience", "seed"):
        value = getattr(p, key)
        low = 0 if key == "seed" else 1
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ConfigError(f"{KEY}.{key}", value, f"it must be an integer >= {low}")
    ranges = {"alpha": (0.0, 1.0, False), "gamma": (0.0, 1.0, True), "epsilon": (0.0, 1.0, True)}
    for key, (low, high, low_ok) in ranges.items():
        value = getattr(p, key)
        ok = _number(value) and (low <= value if low_ok else low < value) and value <= high
        if not ok:
            raise ConfigError(
                f"{KEY}.{key}", value, f"it must be a number in {'[' if low_ok else '('}{low:g}, {high:g}]"
            )
    for key in ("step_reward", "exit_reward"):
        if not _number(getattr(p, key)):
            raise ConfigError(f"{KEY}.{key}", getattr(p, key), "it must be a finite number")
    return p


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


@dataclass
class QResult:
    q: np.ndarray  # (H * W, 4) the table, rows by state (row * W + column)
    shape: tuple[int, int]  # the grid it was learnt on
    episodes: int  # episodes run
    converged_at: int | None  # the first episode of the final shortest-path streak (1-based)
    total_steps: int  # moves over all episodes
    shortest: int | None  # the BFS shortest path's moves
    episode_steps: list[int] = field(default_factory=list)


def _uniforms(rng: np.random.Generator):
    while True:  # drawn in blocks: one generator call per step would dominate the run time
        yield from rng.random(RANDOM_BLOCK).tolist()


def _greedy_is_shortest(q: list, nxt: list, start: int, goal: int, shortest: int) -> bool:
    s, moves = start, 0
    while s != goal:
        if moves >= shortest:
            return False
        row = q[s]
        s = nxt[s][row.index(max(row))]
        moves += 1
    return moves == shortest


def train_q_table(maze: GridMaze, params: QLearningParams | None = None) -> QResult:
    """Q-learning from zero on ``maze`` (see the module docstring) until converged or out of episodes."""
    p = check_params(params or QLearningParams())
    nxt = maze.transitions().tolist()
    start, goal = maze.index(maze.start), maze.index(maze.exit)
    shortest = maze.shortest_path_length()
    if shortest is None:
        raise ConfigError(f"{KEY}.maze", f"exit {maze.exit}", f"it must be reachable from the start {maze.start}")
    q = [[0.0] * len(MOVES) for _ in range(len(nxt))]  # lists: per-step numpy indexing is ~10x slower here
    u = _uniforms(np.random.default_rng(p.seed))
    alpha, gamma, eps, r_step, r_exit = p.alpha, p.gamma, p.epsilon, p.step_reward, p.exit_reward
    steps, streak, converged_at = [], 0, None
    for episode in range(1, p.episodes + 1):
        s, n = start, 0
        while n < p.max_steps:
            row = q[s]
            if next(u) < eps:
                a = int(next(u) * 4)
            else:
                best = max(row)
                ties = [k for k in range(4) if row[k] == best]
                a = ties[int(next(u) * len(ties))] if len(ties) > 1 else ties[0]
            t = nxt[s][a]
            target = r_exit if t == goal else r_step + gamma * max(q[t])
            row[a] += alpha * (target - row[a])
            s, n = t, n + 1
            if t == goal:
                break
        steps.append(n)
        if _greedy_is_shortest(q, nxt, start, goal, shortest):
            streak += 1
            if streak >= p.patience:
                converged_at = episode - p.patience + 1
                break
        else:
            streak = 0
    return QResult(np.array(q), maze.shape, len(steps), converged_at, int(sum(steps)), shortest, steps)


@dataclass
class GreedyRun:
    reached: bool
    steps: int  # moves made (the cap when the exit was not reached)
    path: np.ndarray  # (steps + 1, 2) blocks visited, start first


def run_greedy(q: np.ndarray, maze: GridMaze, max_steps: int | None = None) -> GreedyRun:
    """Follow a table's best action (ties: the first) from ``maze``'s start until the exit or
    ``max_steps`` moves (default 4 x H x W: more than any walk that does not loop needs)."""
    h, w = maze.shape
    q = np.asarray(q, np.float64)
    if q.shape != (h * w, len(MOVES)):
        raise ConfigError(
            f"{KEY}.q",
            f"a table of shape {q.shape}",
            f"a table for this {h} x {w} maze has shape "
            f"({h * w}, {len(MOVES)}); a table only runs on mazes of the size it was learnt on",
        )
    cap = 4 * h * w if max_steps is None else max_steps
    if isinstance(cap, bool) or not isinstance(cap, int) or cap < 1:
        raise ConfigError(f"{KEY}.max_steps", max_steps, "it must be an integer >= 1")
    policy = maze.transitions()[np.arange(h * w), q.argmax(axis=1)]  # the state each greedy move leads to
    s, goal = maze.index(maze.start), maze.index(maze.exit)
    visited = [s]
    while s != goal and len(visited) <= cap:
        s = int(policy[s])
        visited.append(s)
    path = np.stack(np.divmod(np.asarray(visited), w), axis=1)
    return GreedyRun(s == goal, len(visited) - 1, path)
