"""Tabular Q-learning on 27 x 27 grid mazes: the maze paper's motivating baseline, measured.

    python -m benchmarks.maze_tabular_q [--pairs 5] [--learner-seeds 5] [--cells 13 13] [--out benchmarks/results]

The paper (docs/papers/maze_imitation.md) says a Q-table solves its own grid maze and is
useless on another: a new maze means training from zero.  Maze pair k is A = the train-set maze
of seed maze_seed(k, "train") = 2k and B = the test-set maze of seed 2k + 1, both 13 x 13 cells
(27 x 27 blocks; torchrl_nav/tasks/maze/generator.py).  For each pair and learner seed
(torchrl_nav/tasks/maze/tabular_q.py):

1. train a table on A from zero until converged (its greedy walk is the BFS shortest path for
   10 episodes in a row) and count the episodes;
2. run it greedily on A (moves against the BFS shortest path) and on B (moves until the cap of
   4 x 27 x 27 = 2916 when it never gets out);
3. train a fresh table on B from zero: the episodes the new maze costs.

Writes ``maze_tabular_q.json`` / ``.md``; takes a few seconds.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from benchmarks.harness import machine_info

REPO = Path(__file__).resolve().parents[1]

# torchrl_nav is imported where it is used: importing it pulls in torchrl (seconds), and markdown()
# is also imported by benchmarks/readme_results.py, which only renders saved results


def one_pair(k: int, cells: tuple[int, int], learner_seeds: int) -> dict:
    """Every learner seed on pair k: A's table on A and on B, and a table learnt on B from zero."""
    from torchrl_nav.tasks.maze.generator import maze_seed
    from torchrl_nav.tasks.maze.tabular_q import QLearningParams, grid_maze, run_greedy, train_q_table

    seed_a, seed_b = int(maze_seed(k, "train")), int(maze_seed(k, "test"))
    maze_a, maze_b = grid_maze(seed_a, cells), grid_maze(seed_b, cells)
    runs = []
    for s in range(learner_seeds):
        on_a = train_q_table(maze_a, QLearningParams(seed=s))
        own, other = run_greedy(on_a.q, maze_a), run_greedy(on_a.q, maze_b)
        fresh_b = train_q_table(maze_b, QLearningParams(seed=s))
        runs.append(
            {
                "learner_seed": s,
                "episodes_to_converge_a": on_a.converged_at,
                "steps_trained_a": on_a.total_steps,
                "greedy_a_reached": own.reached,
                "greedy_a_moves": own.steps,
                "a_table_on_b_reached": other.reached,
                "a_table_on_b_moves": other.steps,
                "a_table_on_b_blocks_visited": int(len(np.unique(other.path, axis=0))),
                "episodes_to_converge_b_from_zero": fresh_b.converged_at,
                "steps_trained_b": fresh_b.total_steps,
            }
        )
    return {
        "pair": k,
        "maze_a_seed": seed_a,
        "maze_b_seed": seed_b,
        "grid": list(maze_a.shape),
        "shortest_a": maze_a.shortest_path_length(),
        "shortest_b": maze_b.shortest_path_length(),
        "greedy_cap": 4 * maze_b.shape[0] * maze_b.shape[1],
        "runs": runs,
    }


def _spread(values) -> str:
    """mean (min-max) of the runs' values; 'never' when some run did not converge."""
    if any(v is None for v in values):
        return "never"
    return f"{np.mean(values):.0f} ({min(values)}-{max(values)})"


def markdown(pairs: list[dict], learner_seeds: int, seconds: float) -> list[str]:
    grid = pairs[0]["grid"]
    lines = [
        f"# Tabular Q-learning on {grid[0]} x {grid[1]} grid mazes: its table is tied to one maze",
        "",
        f"{len(pairs)} maze pairs (A: train-set seed, B: test-set seed), {learner_seeds} learner seeds each; "
        f"episodes: mean (min-max) over learner seeds; {seconds:.1f} s in all.",
        "",
        "| pair | A, B seeds | BFS A | episodes on A | greedy on A (moves) | A's table on B | BFS B | "
        "episodes on B from zero |",
        "|---|---|---:|---:|---:|---|---:|---:|",
    ]
    for p in pairs:
        runs = p["runs"]
        own = "/".join(sorted({str(r["greedy_a_moves"]) if r["greedy_a_reached"] else "no exit" for r in runs}))
        out = sum(r["a_table_on_b_reached"] for r in runs)
        other = (
            f"{out}/{len(runs)} exit"
            if out
            else f"no exit: {max(r['a_table_on_b_moves'] for r in runs)} moves (the cap) within "
            f"{max(r['a_table_on_b_blocks_visited'] for r in runs)} block(s)"
        )
        lines.append(
            f"| {p['pair']} | {p['maze_a_seed']}, {p['maze_b_seed']} | {p['shortest_a']} | "
            f"{_spread([r['episodes_to_converge_a'] for r in runs])} | {own} | {other} | {p['shortest_b']} | "
            f"{_spread([r['episodes_to_converge_b_from_zero'] for r in runs])} |"
        )
    lines += [
        "",
        "Learner: one-step Q-learning, alpha 0.5, gamma 0.99, epsilon 0.1, -1 a move, +10 into the exit, "
        "Q from 0 (torchrl_nav/tasks/maze/tabular_q.py); converged = the greedy walk is the BFS shortest path "
        "for 10 episodes in a row (the count is the first of them). A's table on B: the greedy walk from B's "
        "start until the exit or the cap.",
    ]
    return lines


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--learner-seeds", type=int, default=5)
    ap.add_argument("--cells", type=int, nargs=2, default=[13, 13])
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    args = ap.parse_args(argv)
    from torchrl_nav.tasks.maze.tabular_q import QLearningParams

    t = time.perf_counter()
    pairs = [one_pair(k, tuple(args.cells), args.learner_seeds) for k in range(args.pairs)]
    seconds = time.perf_counter() - t
    result = {
        "machine": machine_info(),
        "config": vars(args),
        "params": vars(QLearningParams()),
        "seconds": seconds,
        "pairs": pairs,
    }
    lines = markdown(pairs, args.learner_seeds, seconds)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for suffix, text in ((".json", json.dumps(result, indent=2)), (".md", "\n".join(lines) + "\n")):
        (out / f"maze_tabular_q{suffix}").write_text(text)
    print("\n".join(lines))
    return result


if __name__ == "__main__":
    main()
