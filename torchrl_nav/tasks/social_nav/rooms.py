"""Rooms for social_nav: the layout (random or from a YAML file) and its MuJoCo model.

A room is a walled rectangle, optional interior walls, and obstacle slots (boxes or
cylinders).  The model holds every slot once, as a mocap body, so a new episode only
moves bodies (no recompiling); the same goes for the people and the goal marker.

A layout file lets users bring their own scene, no code needed::

    room: [6.0, 4.0]                     # inner width (x) and depth (y), m
    walls: [[0.0, -2.0, 0.0, 0.5]]       # interior walls: x0, y0, x1, y1 (m)
    obstacles:                           # fixed obstacles
      - {shape: box, size: [0.3, 0.2], pos: [1.5, 1.0], yaw: 0.4}   # size = half extents
      - {shape: cylinder, radius: 0.25, pos: [-1.5, -1.0]}
    start: [-2.5, -1.5, 0.0]             # optional: x, y, heading (rad); random if absent
    goal: [2.5, 1.5]                     # optional; random if absent
    people:                              # optional: each walks its route in a loop
      - {route: [[-2, 1.5], [2, 1.5]], speed: 0.8}

A scenario family (scenarios/social_nav/) draws its case per episode from ranges, so N episodes are N
cases: ``start`` as {x: [lo, hi], y: [lo, hi], heading: [lo, hi]} and ``goal`` as {x: [lo, hi], y: [lo, hi]}
(regions free of obstacles); a person's ``speed: [lo, hi]``, ``jitter`` (m: each waypoint moves within
+-jitter), ``start_along: [lo, hi]`` (where on its first leg it starts, 0 = the first waypoint) and
``group: [lo, hi]`` (that many people walking side by side, 0.6 m apart); and ``random_people: {count: [lo,
hi], speed: [lo, hi]}`` for people who walk between random waypoints, as in the random rooms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
import yaml

from torchrl_nav.errors import ConfigError
from torchrl_nav.paths import REPO_ROOT
from torchrl_nav.sim.geometry2d import Shapes
from torchrl_nav.user_files import check_size

# geom groups: the LiDAR sees groups 0 (walls, obstacles) and 2 (people), not the robot (1)
# or the goal marker (3)
LIDAR_GROUPS = np.array([1, 0, 1, 0, 0, 0], np.uint8)
PERSON_HEIGHT = 1.7
REPO = REPO_ROOT
PARK = 100.0  # inactive people wait this far away, beyond any LiDAR's range
# people walk at about 1.3 m/s and run at 3-4 (Weidmann's fit; the suite's fastest walk 1.5): beyond a sprint
# is a typing error, and a social-force step at that speed jumps through walls
MAX_PERSON_SPEED = 4.0  # m/s
# a room the planners' distance grid and the LiDAR's range still cover (the suite's largest is 12 m)
MAX_ROOM = 100.0  # m


@dataclass
class Obstacle:
    shape: str  # box | cylinder
    half: tuple = (0.0, 0.0)  # a box's half extents (m)
    radius: float = 0.0  # a cylinder's radius (m)
    pos: tuple | None = None  # fixed position, or None: random per episode
    yaw: float = 0.0


GROUP_SPACING = 0.6  # m between people walking side by side


@dataclass
class Route:
    """People walking a route in a loop; each range is drawn per episode."""

    points: np.ndarray  # (k, 2) waypoints
    speed: tuple = (0.8, 0.8)  # m/s
    jitter: float = 0.0  # m: each waypoint moved uniformly within +-jitter in x and y
    start_along: tuple = (0.0, 0.0)  # fraction of the first leg walked at the start
    group: tuple = (1, 1)  # people side by side

    @property
    def fixed(self) -> bool:
        return (
            self.speed[0] == self.speed[1]
            and self.jitter == 0
            and self.start_along[0] == self.start_along[1]
            and (self.group[0] == self.group[1])
        )


@dataclass
class RoomLayout:
    size: tuple = (6.0, 6.0)
    walls: list = field(default_factory=list)  # interior walls (x0, y0, x1, y1)
    obstacles: list = field(default_factory=list)  # Obstacle
    start: tuple | None = None
    goal: tuple | None = None
    routes: list = field(default_factory=list)  # Route
    start_region: tuple | None = None  # ((x lo, hi), (y lo, hi), (heading lo, hi)) drawn per episode
    goal_region: tuple | None = None  # ((x lo, hi), (y lo, hi))
    random_people: tuple | None = None  # ((count lo, hi), (speed lo, hi))

    @property
    def fixed_obstacles(self) -> bool:
        return all(o.pos is not None for o in self.obstacles)

    @property
    def people_slots(self) -> int:
        """Person slots the layout can fill at most."""
        return sum(r.group[1] for r in self.routes) + (self.random_people[0][1] if self.random_people else 0)

    @property
    def fixed_case(self) -> bool:
        """Nothing is drawn per episode: every episode is the same case."""
        return (
            self.start is not None
            and self.goal is not None
            and self.fixed_obstacles
            and all(r.fixed for r in self.routes)
            and self.random_people is None
        )


def parse_obstacle(entry: dict, key: str, need_pos: bool) -> Obstacle:
    if not isinstance(entry, dict) or entry.get("shape") not in ("box", "cylinder"):
        raise ConfigError(
            key, entry, "each obstacle is a mapping with shape: box (size: [hx, hy]) or shape: cylinder (radius: r)"
        )
    allowed = {"shape", "size", "radius", "pos", "yaw"}
    if set(entry) - allowed:
        raise ConfigError(key, sorted(set(entry) - allowed)[0], f"obstacle keys are {', '.join(sorted(allowed))}")
    try:
        if entry["shape"] == "box":
            hx, hy = (float(v) for v in entry["size"])
            ok = hx > 0 and hy > 0
            obstacle = Obstacle("box", half=(hx, hy))
        else:
            obstacle = Obstacle("cylinder", radius=float(entry["radius"]))
            ok = obstacle.radius > 0
        if "pos" in entry:
            obstacle.pos = tuple(float(v) for v in entry["pos"])
            ok = ok and len(obstacle.pos) == 2
        obstacle.yaw = float(entry.get("yaw", 0.0))
        numbers = [*obstacle.half, obstacle.radius, *(obstacle.pos or ()), obstacle.yaw]
        ok = ok and all(math.isfinite(v) for v in numbers)
    except (KeyError, TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError(
            key,
            entry,
            "a box needs size: [hx, hy] > 0, a cylinder radius: r > 0, pos (if given) is [x, y], all finite",
        )
    if need_pos and obstacle.pos is None:
        raise ConfigError(key, entry, "obstacles in a layout file need pos: [x, y]")
    return obstacle


def _point(value, n: int, key: str) -> tuple:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        out = ()
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise ConfigError(key, value, f"expected a list of {n} finite numbers")
    return out


def _range(value, key: str, low: float, integer: bool = False, high: float = math.inf) -> tuple:
    """A number or [lo, hi] -> (lo, hi), both finite, in [``low``, ``high``]."""
    pair = value if isinstance(value, (list, tuple)) else [value, value]
    try:
        lo, hi = (int(v) if integer else float(v) for v in pair)
        ok = low <= lo <= hi <= high and math.isfinite(hi) and math.isfinite(lo)
        ok = ok and (not integer or all(float(v) == int(v) for v in pair))
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        kind = "an integer" if integer else "a number"
        top = f" <= {high:g}" if math.isfinite(high) else ""
        raise ConfigError(key, value, f"expected {kind} or [lo, hi] with {low:g} <= lo <= hi{top}, finite")
    return lo, hi


def _region(value, axes: tuple[str, ...], key: str) -> tuple:
    if set(value) - set(axes) or not {"x", "y"} <= set(value):
        raise ConfigError(key, value, f"a region is a mapping of {', '.join(axes)} to [lo, hi] (x and y required)")
    return tuple(_range(value.get(a, 0.0), f"{key}.{a}", -math.inf) for a in axes)


def _route(person, key: str) -> Route:
    allowed = {"route", "speed", "jitter", "start_along", "group"}
    if not isinstance(person, dict) or set(person) - allowed:
        raise ConfigError(key, person, f"a person is a mapping of {', '.join(sorted(allowed))}")
    points = np.asarray([_point(p, 2, f"{key}.route") for p in person.get("route", [])])
    if len(points) < 2:
        raise ConfigError(key, person, "a person needs a route of >= 2 points and a speed > 0")
    speed = _range(person.get("speed", 0.8), f"{key}.speed", 1e-9, high=MAX_PERSON_SPEED)
    jitter = _range(person.get("jitter", 0.0), f"{key}.jitter", 0.0)
    along = _range(person.get("start_along", 0.0), f"{key}.start_along", 0.0)
    if along[1] > 1:
        raise ConfigError(f"{key}.start_along", person["start_along"], "expected fractions of the first leg in [0, 1]")
    group = _range(person.get("group", 1), f"{key}.group", 1, integer=True)
    if jitter[0] != jitter[1]:
        raise ConfigError(f"{key}.jitter", person["jitter"], "expected one number of metres")
    return Route(points, speed, jitter[0], along, group)


def load_layout(path: str | Path) -> RoomLayout:
    """Read a layout file; every problem is one sentence naming the file and the entry."""
    key = "env.layout_file"
    path = Path(path)
    if not path.is_absolute() and not path.exists():
        path = REPO / path  # scenarios/... from anywhere
    if not path.is_file():
        raise ConfigError(key, str(path), "expected an existing YAML layout file")
    check_size(path, key, "layout")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ConfigError(key, str(path), "the file must be UTF-8 text (a YAML layout); this one is binary") from None
    except yaml.YAMLError as err:
        raise ConfigError(key, str(path), f"the file must be valid YAML ({str(err).splitlines()[0]})") from None
    allowed = {"room", "walls", "obstacles", "start", "goal", "people", "random_people"}
    if not isinstance(data, dict) or "room" not in data:
        raise ConfigError(key, str(path), "a layout is a mapping with at least room: [width, depth]")
    if set(data) - allowed:
        raise ConfigError(
            f"{key}:{sorted(set(data) - allowed)[0]}", str(path), f"layout keys are {', '.join(sorted(allowed))}"
        )
    layout = RoomLayout(size=_point(data["room"], 2, f"{path}:room"))
    if min(layout.size) <= 0 or max(layout.size) > MAX_ROOM:
        raise ConfigError(f"{path}:room", data["room"], f"width and depth must be > 0 and at most {MAX_ROOM:g} m")
    layout.walls = [_point(w, 4, f"{path}:walls[{i}]") for i, w in enumerate(data.get("walls") or [])]
    layout.obstacles = [
        parse_obstacle(o, f"{path}:obstacles[{i}]", need_pos=True) for i, o in enumerate(data.get("obstacles") or [])
    ]
    if isinstance(data.get("start"), dict):
        layout.start_region = _region(data["start"], ("x", "y", "heading"), f"{path}:start")
    elif data.get("start") is not None:
        layout.start = _point(data["start"], 3, f"{path}:start")
    if isinstance(data.get("goal"), dict):
        layout.goal_region = _region(data["goal"], ("x", "y"), f"{path}:goal")
    elif data.get("goal") is not None:
        layout.goal = _point(data["goal"], 2, f"{path}:goal")
    layout.routes = [_route(person, f"{path}:people[{i}]") for i, person in enumerate(data.get("people") or [])]
    if data.get("random_people") is not None:
        crowd = data["random_people"]
        if not isinstance(crowd, dict) or set(crowd) != {"count", "speed"}:
            raise ConfigError(f"{path}:random_people", crowd, "expected {count: [lo, hi], speed: [lo, hi]}")
        layout.random_people = (
            _range(crowd["count"], f"{path}:random_people.count", 0, integer=True),
            _range(crowd["speed"], f"{path}:random_people.speed", 1e-9, high=MAX_PERSON_SPEED),
        )
    half = np.asarray(layout.size) / 2
    inside = f"it must lie inside the room (|x| < {half[0]:g}, |y| < {half[1]:g})"
    for i, wall in enumerate(layout.walls):
        if (np.abs(np.reshape(wall, (2, 2))) > half).any():
            raise ConfigError(f"{path}:walls[{i}]", list(wall), f"{inside[:-1]}, its ends on the edge at most)")
    for name, p in (("start", layout.start), ("goal", layout.goal)):
        if p is not None and (np.abs(p[:2]) >= half).any():
            raise ConfigError(f"{path}:{name}", list(p), inside)
    for name, region in (("start", layout.start_region), ("goal", layout.goal_region)):
        if region is not None and any(max(abs(lo), abs(hi)) >= h for (lo, hi), h in zip(region[:2], half, strict=True)):
            raise ConfigError(f"{path}:{name}", data[name], inside)
    for i, o in enumerate(layout.obstacles):
        if (np.abs(o.pos) + obstacle_reach(o) > half).any():
            raise ConfigError(
                key,
                str(path),
                f"its obstacles[{i}] at {list(o.pos)} must lie wholly inside the room "
                f"(|x| < {half[0]:g}, |y| < {half[1]:g}, its reach {obstacle_reach(o):.2f} m included)",
            )
    for i, r in enumerate(layout.routes):
        route = r.points
        outside = np.flatnonzero((np.abs(route) >= half).any(axis=1))
        if len(outside):
            raise ConfigError(
                key,
                str(path),
                f"its people[{i}].route[{outside[0]}] at {route[outside[0]].tolist()} "
                f"must lie inside the room (|x| < {half[0]:g}, |y| < {half[1]:g})",
            )
    return layout


def obstacle_reach(o: Obstacle) -> float:
    """The radius of an obstacle's bounding circle (m)."""
    return float(np.hypot(*o.half)) if o.shape == "box" else o.radius


def inside_obstacle(layout: RoomLayout, point, clearance: float) -> int | None:
    """The index of the first fixed obstacle that ``point`` lies in or within ``clearance`` of, or None."""
    for i, o in enumerate(layout.obstacles):
        if o.pos is None:
            continue
        d = np.asarray(point[:2], float) - np.asarray(o.pos, float)
        if o.shape == "cylinder":
            gap = float(np.hypot(*d)) - o.radius
        else:  # distance to the box in its own frame
            c, s = np.cos(o.yaw), np.sin(o.yaw)
            local = np.abs([c * d[0] + s * d[1], -s * d[0] + c * d[1]]) - np.asarray(o.half)
            gap = float(np.hypot(*np.maximum(local, 0.0))) + min(float(local.max()), 0.0)
        if gap < clearance:
            return i
    return None


def region_grid(region: tuple, steps: int = 5) -> list[tuple[float, float]]:
    """A grid of points over a start or goal region's (x, y) box (to check it is free of obstacles)."""
    (x0, x1), (y0, y1) = region[:2]
    return [(float(x), float(y)) for x in np.linspace(x0, x1, steps) for y in np.linspace(y0, y1, steps)]


def wall_boxes(layout: RoomLayout, thickness: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres (W, 2), yaws (W,) and half extents (W, 2) of the outer and interior walls."""
    w, d = layout.size
    t = thickness
    centers = [(0, d / 2 + t / 2), (0, -d / 2 - t / 2), (w / 2 + t / 2, 0), (-w / 2 - t / 2, 0)]
    halves = [(w / 2 + t, t / 2), (w / 2 + t, t / 2), (t / 2, d / 2 + t), (t / 2, d / 2 + t)]
    yaws = [0.0] * 4
    for x0, y0, x1, y1 in layout.walls:
        centers.append(((x0 + x1) / 2, (y0 + y1) / 2))
        halves.append((np.hypot(x1 - x0, y1 - y0) / 2 + t / 2, t / 2))
        yaws.append(float(np.arctan2(y1 - y0, x1 - x0)))
    return np.asarray(centers, float), np.asarray(yaws, float), np.asarray(halves, float)


def room_shapes(layout: RoomLayout, thickness: float, num_envs: int) -> Shapes:
    """Walls then obstacle slots, as one Shapes per env (obstacles placed at their fixed poses
    or parked at the origin until the first reset draws them)."""
    wc, wy, wh = wall_boxes(layout, thickness)
    obs = layout.obstacles
    oc = np.asarray([o.pos or (0.0, 0.0) for o in obs], float).reshape(-1, 2)
    oy = np.asarray([o.yaw for o in obs], float)
    center = np.concatenate([wc, oc])
    return Shapes(
        center=np.repeat(center[None], num_envs, 0),
        yaw=np.repeat(np.concatenate([wy, oy])[None], num_envs, 0),
        half=np.concatenate([wh, np.asarray([o.half for o in obs], float).reshape(-1, 2)]),
        radius=np.concatenate([np.zeros(len(wc)), np.asarray([o.radius for o in obs], float)]),
        is_box=np.concatenate([np.ones(len(wc), bool), np.asarray([o.shape == "box" for o in obs], bool)]),
    )


def build_room_model(
    robot_mjcf: Path,
    layout: RoomLayout,
    max_people: int,
    thickness: float,
    obstacle_height: float,
    person_radius: float,
    goal_radius: float,
) -> mujoco.MjModel:
    """The robot's MJCF plus floor, walls, obstacle slots, people and the goal marker."""
    spec = mujoco.MjSpec.from_file(str(robot_mjcf))
    world = spec.worldbody
    w, d = layout.size
    world.add_light(pos=[0, 0, 6], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[w / 2 + 1, d / 2 + 1, 0.1],
        rgba=[0.85, 0.85, 0.8, 1],
        group=3,
        contype=0,
        conaffinity=0,
    )
    box, cyl = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER
    wc, wy, wh = wall_boxes(layout, thickness)
    for i, (c, yaw, h) in enumerate(zip(wc, wy, wh, strict=True)):
        world.add_geom(
            name=f"wall{i}",
            type=box,
            size=[h[0], h[1], 0.25],
            pos=[c[0], c[1], 0.25],
            quat=[np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)],
            rgba=[0.6, 0.6, 0.65, 1],
            group=0,
            contype=0,
            conaffinity=0,
        )
    hz = obstacle_height / 2
    for i, o in enumerate(layout.obstacles):
        body = world.add_body(name=f"obstacle{i}", mocap=True, pos=[0, 0, hz])
        size = [o.half[0], o.half[1], hz] if o.shape == "box" else [o.radius, hz, 0]
        body.add_geom(
            type=box if o.shape == "box" else cyl,
            size=size,
            rgba=[0.55, 0.4, 0.25, 1],
            group=0,
            contype=0,
            conaffinity=0,
        )
    for i in range(max_people):
        body = world.add_body(name=f"person{i}", mocap=True, pos=[PARK + 2 * i, PARK, PERSON_HEIGHT / 2])
        body.add_geom(
            type=cyl,
            size=[person_radius, PERSON_HEIGHT / 2, 0],
            rgba=[0.2, 0.45, 0.85, 1],
            group=2,
            contype=0,
            conaffinity=0,
        )
    goal = world.add_body(name="goal", mocap=True, pos=[0, 0, 0.01])
    goal.add_geom(type=cyl, size=[goal_radius, 0.01, 0], rgba=[0.9, 0.1, 0.1, 0.6], group=3, contype=0, conaffinity=0)
    return spec.compile()
