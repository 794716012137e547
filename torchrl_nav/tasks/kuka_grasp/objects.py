"""Procedurally generated grasping objects for kuka_grasp, and their train/test split.

Shape ``i`` of a family is a pure function of (family seed, i): half of the shapes are
convex hulls of 8-16 random points (MuJoCo mesh geoms; MuJoCo computes the hull), half
are compounds of 2-3 overlapping primitives (boxes, capsules, cylinders, spheres).
Every shape fits the gripper: its bounding radius is at most ``MAX_RADIUS`` (the jaw
opens to 0.09 m), and no hull is thinner than ``MIN_EXTENT`` in any direction.
As in PyBullet's KukaDiverseObjectEnv, objects weigh 0.1 kg and have friction 1.0.

The split is fixed by index: shapes ``0 .. num_shapes - test_shapes - 1`` are for
training and the last ``test_shapes`` for testing, so a test shape is never trained on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from torchrl_nav.sim.portable_math import eigh3, matmul, norm

MASS = 0.1  # kg per object (paper)
FRICTION = 1.0  # sliding friction (paper)
MAX_RADIUS = 0.045  # m, bounding radius about the object's centre
MIN_EXTENT = 0.02  # m, the least thickness of a hull (compounds' parts are at least 0.016 m thick)
PRIMITIVES = ("box", "capsule", "cylinder", "sphere")


@dataclass(frozen=True)
class Part:
    """One geom of an object, in the object's frame: a primitive (MuJoCo size semantics) or a mesh."""

    kind: str  # box | capsule | cylinder | sphere | mesh
    size: tuple  # MuJoCo geom size (half extents, radius, half length); () for a mesh
    pos: tuple = (0.0, 0.0, 0.0)
    quat: tuple = (1.0, 0.0, 0.0, 0.0)
    vertices: np.ndarray | None = None  # (k, 3) for a mesh (MuJoCo takes their convex hull)


@dataclass(frozen=True)
class ObjectShape:
    index: int
    family: str  # hull | compound
    parts: tuple[Part, ...]
    rgba: tuple  # (bounds in the simulated frame: kuka_scene.ShapeLibrary)


def split_indices(split: str, num_shapes: int = 1000, test_shapes: int = 100) -> np.ndarray:
    """The shape indices of ``split`` (train | test): disjoint by construction."""
    first_test = num_shapes - test_shapes
    return np.arange(first_test) if split == "train" else np.arange(first_test, num_shapes)


def _random_quat(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return q / norm(q)


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _surface_points(kind: str, size: np.ndarray, pos: np.ndarray, quat: np.ndarray, k: int = 64) -> np.ndarray:
    """Points on a primitive's surface (enough to bound it), in the object's frame."""
    u = np.random.default_rng(0).normal(size=(k, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if kind == "box":
        local = np.sign(u) * size[:3]  # the corners (and repeats)
    elif kind == "sphere":
        local = u * size[0]
    else:  # capsule / cylinder: radius size[0], half length size[1] along z
        r = np.hypot(u[:, 0], u[:, 1])[:, None] + 1e-9
        local = np.concatenate([u[:, :2] / r * size[0], np.sign(u[:, 2:]) * size[1]], axis=1)
        if kind == "capsule":  # the tips of the end caps
            local = np.concatenate([local, [[0.0, 0.0, size[1] + size[0]], [0.0, 0.0, -size[1] - size[0]]]])
    return matmul(local, _quat_to_mat(quat).T) + pos


def _thicken(pts: np.ndarray, width: float) -> np.ndarray:
    """Stretch a point cloud along its thinnest principal axis until it is ``width`` thick there
    (a thin chip both slips out of a jaw and, falling fast, tunnels through the floor)."""
    centered = pts - pts.mean(axis=0)
    axes = eigh3(matmul(centered.T, centered))[1]  # columns: principal axes, least spread first
    thin = axes[:, 0]
    along = (centered * thin).sum(axis=1)
    extent = along.max() - along.min()
    if extent >= width:
        return centered
    return centered + np.outer(along * (width / max(extent, 1e-9) - 1.0), thin)


def _hull(rng: np.random.Generator) -> tuple[list[Part], np.ndarray]:
    npts = int(rng.integers(8, 17))
    axes = rng.uniform([0.015, 0.015, 0.012], [0.035, 0.035, 0.03])
    u = rng.normal(size=(npts, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    pts = u * rng.uniform(0.7, 1.0, size=(npts, 1)) * axes
    pts = _thicken(matmul(pts, _quat_to_mat(_random_quat(rng)).T), MIN_EXTENT)
    return [Part("mesh", (), vertices=pts)], pts


def _primitive(rng: np.random.Generator, kind: str) -> np.ndarray:
    if kind == "box":
        return rng.uniform(0.008, 0.025, size=3)
    if kind == "sphere":
        return np.array([rng.uniform(0.012, 0.025), 0.0, 0.0])
    return np.array([rng.uniform(0.008, 0.018), rng.uniform(0.01, 0.03), 0.0])  # capsule, cylinder


def _compound(rng: np.random.Generator) -> tuple[list[Part], np.ndarray]:
    nparts = int(rng.integers(2, 4))
    kinds = rng.choice(PRIMITIVES, size=nparts)
    sizes = [_primitive(rng, k) for k in kinds]
    pos = [np.zeros(3)]
    for k in range(1, nparts):
        # each part overlaps an earlier one, so the compound is one piece
        anchor = pos[int(rng.integers(0, k))]
        d = rng.normal(size=3)
        pos.append(anchor + d / norm(d) * rng.uniform(0.01, 0.025))
    pos = np.array(pos) - np.mean(pos, axis=0)
    quats = [_random_quat(rng) for _ in range(nparts)]
    parts = [
        Part(str(k), tuple(float(v) for v in s), tuple(p), tuple(q))
        for k, s, p, q in zip(kinds, sizes, pos, quats, strict=True)
    ]
    pts = np.concatenate(
        [_surface_points(str(k), s, p, q) for k, s, p, q in zip(kinds, sizes, pos, quats, strict=True)]
    )
    return parts, pts


def _scaled(parts: list[Part], factor: float) -> list[Part]:
    out = []
    for p in parts:
        if p.kind == "mesh":
            out.append(Part("mesh", (), vertices=p.vertices * factor))
        else:
            out.append(Part(p.kind, tuple(v * factor for v in p.size), tuple(np.asarray(p.pos) * factor), p.quat))
    return out


def make_shape(index: int, family_seed: int = 0) -> ObjectShape:
    """Shape ``index`` of family ``family_seed``: the same numbers on every machine."""
    rng = np.random.default_rng([int(family_seed), int(index)])
    family = "hull" if rng.random() < 0.5 else "compound"
    parts, pts = _hull(rng) if family == "hull" else _compound(rng)
    radius = float(np.linalg.norm(pts, axis=1).max())
    if radius > MAX_RADIUS:  # shrink to fit the jaw
        parts = _scaled(parts, MAX_RADIUS / radius)
    hue = rng.random()
    rgb = np.clip(np.abs((hue * 6 + np.array([0.0, 4.0, 2.0])) % 6 - 3) - 1, 0, 1) * 0.75 + 0.15
    return ObjectShape(int(index), family, tuple(parts), (*map(float, rgb), 1.0))


def part_volume(part: Part) -> float:
    """Volume of a primitive (m^3), to share an object's mass among its parts."""
    s = part.size
    if part.kind == "box":
        return 8 * s[0] * s[1] * s[2]
    if part.kind == "sphere":
        return 4 / 3 * np.pi * s[0] ** 3
    if part.kind == "cylinder":
        return np.pi * s[0] ** 2 * 2 * s[1]
    if part.kind == "capsule":
        return np.pi * s[0] ** 2 * 2 * s[1] + 4 / 3 * np.pi * s[0] ** 3
    raise ValueError(part.kind)
