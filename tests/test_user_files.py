"""The files users bring have limits: a size cap checked before a file is parsed, and physical bounds on
what it describes (finite numbers, people and targets at speeds people and targets move, walls in the room)."""

from __future__ import annotations

import pytest
import yaml

from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks.maze import generator
from torchrl_nav.tasks.social_nav import rooms
from torchrl_nav.tasks.target_follow.paths import load_waypoints
from torchrl_nav.user_files import MAX_BYTES

ROOM = "room: [6.0, 4.0]\nstart: [-2.0, 0.0, 0.0]\ngoal: [2.0, 0.0]\n"


def layout(tmp_path, text: str):
    path = tmp_path / "room.yaml"
    path.write_text(text)
    return path


def test_an_oversized_file_is_refused_before_it_is_parsed(tmp_path, monkeypatch):
    def never(*_):
        raise AssertionError("parsed")

    monkeypatch.setattr(yaml, "safe_load", never)
    big = layout(tmp_path, ROOM + "# " + "x" * MAX_BYTES["layout"] + "\n")
    with pytest.raises(ConfigError, match=r"^env.layout_file=.* a layout file may be at most 1 MB"):
        rooms.load_layout(big)
    maze = tmp_path / "maze.txt"
    maze.write_text("+--+\n" * (MAX_BYTES["maze"] // 4))
    with pytest.raises(ConfigError, match=r"^env.maze_file=.* a maze file may be at most 1 MB"):
        generator.load_maze_file(maze, 1.0)
    csv = tmp_path / "path.csv"
    csv.write_text("t,x,y\n" + "".join(f"{i},0,0\n" for i in range(1_200_000)))
    with pytest.raises(ConfigError, match=r"^env.path_file=.* a path file may be at most 10 MB"):
        load_waypoints(csv)


@pytest.mark.parametrize(
    "extra, fragment",
    [
        ("obstacles:\n  - {shape: box, size: [0.2, 0.2], pos: [0.0, 1.0], yaw: .nan}\n", "all finite"),
        ("obstacles:\n  - {shape: cylinder, radius: .inf, pos: [0.0, 1.0]}\n", "all finite"),
        ("people:\n  - {route: [[-1.0, 1.0], [1.0, 1.0]], speed: 1.0e6}\n", "<= 4"),
        ("random_people: {count: 2, speed: [0.5, 100.0]}\n", "<= 4"),
        ("walls:\n  - [-1.0, 0.0, 9.0, 0.0]\n", "inside the room"),
        ("", "at most 100 m"),  # with the room below: 1e9 m wide
        ("people:\n  - {route: [[-1.0, .nan], [1.0, 1.0]]}\n", "finite numbers"),
    ],
)
def test_implausible_layouts_are_refused(tmp_path, extra, fragment):
    room = ROOM if extra else ROOM.replace("[6.0, 4.0]", "[1.0e9, 4.0]")
    with pytest.raises(ConfigError) as err:
        rooms.load_layout(layout(tmp_path, room + extra))
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_an_infinite_start_heading_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="finite numbers"):
        rooms.load_layout(layout(tmp_path, "room: [6.0, 4.0]\nstart: [-2.0, 0.0, .inf]\ngoal: [2.0, 0.0]\n"))


@pytest.mark.parametrize(
    "rows, fragment",
    [
        ("0,0,0\n1e-9,1000,0\n", "at most 10 m/s"),  # 1e12 m/s
        ("-5,0,0\n1,1,0\n", "the first waypoint's t must be >= 0"),
        ("0,0,0\n2,1,0\n3,30,0\n", "rows 3-4 move the target at 29 m/s"),
    ],
)
def test_implausible_target_paths_are_refused(tmp_path, rows, fragment):
    path = tmp_path / "path.csv"
    path.write_text("t,x,y\n" + rows)
    with pytest.raises(ConfigError, match=fragment):
        load_waypoints(path)


def test_plausible_files_still_load(tmp_path):
    room = rooms.load_layout(
        layout(
            tmp_path, ROOM + "walls:\n  - [-3.0, 2.0, 3.0, 2.0]\npeople:\n  - {route: [[-1, 1], [1, 1]], speed: 1.4}\n"
        )
    )
    assert room.walls == [(-3.0, 2.0, 3.0, 2.0)] and room.routes[0].speed == (1.4, 1.4)
    path = tmp_path / "path.csv"
    path.write_text("t,x,y\n0,0,0\n1,1.5,0\n")
    assert load_waypoints(path).points.shape == (2, 2)
