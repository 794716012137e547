"""The tabular Q-learning baseline (torchrl_nav/tasks/maze/tabular_q.py): the shortest path on a small
hand-made maze, the exit of its own 27 x 27 maze but not of another one (the paper's point), runs
fixed by their seed, and one-sentence ConfigErrors for bad inputs."""

from __future__ import annotations

import numpy as np
import pytest

from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks.maze.generator import maze_seed
from torchrl_nav.tasks.maze.tabular_q import (
    GridMaze,
    QLearningParams,
    check_params,
    grid_maze,
    run_greedy,
    train_q_table,
)

# two ways round the middle block: over the top 7 moves, along the bottom 11
LOOP = """\
#######
#S...##
#.##.##
#.##..E
#.###.#
#.....#
#######
"""
TOP_ROUTE = [(1, 1), (1, 2), (1, 3), (1, 4), (2, 4), (3, 4), (3, 5), (3, 6)]


@pytest.fixture(scope="module")
def trained_on_a():
    """A 27 x 27 train-set maze (seed 0), its test-set partner (seed 1), a table learnt on the first."""
    maze_a, maze_b = grid_maze(int(maze_seed(0, "train"))), grid_maze(int(maze_seed(0, "test")))
    return maze_a, maze_b, train_q_table(maze_a, QLearningParams(seed=3))


def test_the_grid_and_its_moves():
    maze = GridMaze.from_text(LOOP)
    assert maze.shape == (7, 7) and maze.start == (1, 1) and maze.exit == (3, 6)
    nxt = maze.transitions()
    s = maze.index((1, 1))
    assert nxt[s].tolist() == [s, maze.index((2, 1)), s, maze.index((1, 2))]  # up and left are walls
    assert maze.shortest_path_length() == 7
    assert grid_maze(0).shape == (27, 27)  # 13 x 13 cells


def test_small_maze_is_solved_by_the_shortest_path():
    maze = GridMaze.from_text(LOOP)
    result = train_q_table(maze, QLearningParams(seed=0))
    assert result.converged_at is not None and result.shortest == 7
    run = run_greedy(result.q, maze)
    assert run.reached and run.steps == 7
    assert [tuple(b) for b in run.path] == TOP_ROUTE


def test_its_own_27_by_27_maze_is_exited_by_the_shortest_path(trained_on_a):
    maze_a, _, result = trained_on_a
    assert result.shape == (27, 27) and result.converged_at is not None
    run = run_greedy(result.q, maze_a)
    assert run.reached and run.steps == maze_a.shortest_path_length() == result.shortest
    assert not np.asarray(maze_a.wall)[tuple(run.path.T)].any()  # never through a wall


def test_another_maze_is_not_exited_and_needs_training_from_zero(trained_on_a):
    maze_a, maze_b, result = trained_on_a
    assert maze_b.shape == maze_a.shape and maze_b.exit != maze_a.exit
    run = run_greedy(result.q, maze_b)
    assert not run.reached and run.steps == 4 * 27 * 27  # walks until the cap
    assert run_greedy(result.q, maze_b, max_steps=50).steps == 50
    fresh = train_q_table(maze_b, QLearningParams(seed=3))
    assert fresh.converged_at is not None and fresh.converged_at > 100  # hundreds of episodes again
    assert run_greedy(fresh.q, maze_b).steps == maze_b.shortest_path_length()


def test_a_run_is_fixed_by_its_seed(trained_on_a):
    maze_a, _, result = trained_on_a
    again = train_q_table(maze_a, QLearningParams(seed=3))
    np.testing.assert_array_equal(again.q, result.q)
    assert again.episode_steps == result.episode_steps and again.converged_at == result.converged_at
    other = train_q_table(maze_a, QLearningParams(seed=4))
    assert other.episode_steps != result.episode_steps  # another seed explores otherwise


@pytest.mark.parametrize(
    "key, value",
    [
        ("episodes", 0),
        ("episodes", 2.5),
        ("max_steps", True),
        ("patience", 0),
        ("seed", -1),
        ("alpha", 0.0),
        ("alpha", 1.5),
        ("gamma", -0.1),
        ("epsilon", 2.0),
        ("epsilon", "0.1"),
        ("step_reward", float("nan")),
        ("exit_reward", None),
    ],
)
def test_bad_params_fail_with_one_sentence(key, value):
    with pytest.raises(ConfigError) as err:
        check_params(QLearningParams(**{key: value}))
    message = str(err.value)
    assert message.startswith(f"grid_q.{key}={value!r} is not allowed: ") and "\n" not in message


@pytest.mark.parametrize(
    "build, key",
    [
        (lambda: GridMaze.from_text("#####\n#S x#\n###E#\n"), "grid_q.maze"),
        (lambda: GridMaze.from_text("#####\n#SS #\n###E#\n"), "grid_q.maze"),
        (lambda: GridMaze.from_text("#####\n#S  #\n####\n"), "grid_q.maze"),
        (lambda: GridMaze(np.zeros(5, bool), (0, 0), (0, 1)), "grid_q.maze"),
        (lambda: GridMaze(np.eye(3, dtype=bool), (0, 0), (0, 1)), "grid_q.start"),
        (lambda: GridMaze(np.zeros((3, 3), bool), (0, 0), (3, 1)), "grid_q.exit"),
        (lambda: train_q_table(GridMaze.from_text("#####\n#S#E#\n#####\n")), "grid_q.maze"),
        (lambda: run_greedy(np.zeros((9, 4)), GridMaze.from_text(LOOP)), "grid_q.q"),
        (lambda: run_greedy(np.zeros((49, 4)), GridMaze.from_text(LOOP), max_steps=0), "grid_q.max_steps"),
        (lambda: grid_maze(0, (1, 13)), "grid_q.cells"),
        (lambda: grid_maze(-2), "grid_q.maze_seed"),
    ],
)
def test_bad_mazes_and_tables_fail_with_one_sentence(build, key):
    with pytest.raises(ConfigError) as err:
        build()
    message = str(err.value)
    assert message.startswith(f"{key}=") and " is not allowed: " in message and "\n" not in message
