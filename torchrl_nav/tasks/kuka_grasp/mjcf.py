"""The kuka_grasp MuJoCo model: the arm's MJCF plus five object slots whose shape changes per episode.

Per-episode objects without recompiling.  The model holds every mesh of the object split
as an asset and five slot bodies (free joints) of ``PARTS`` geoms each.  An episode gives
each slot of each simulation a shape by writing that shape's compiled geom fields (type,
mesh id, size, pose, bounds, colour, collision bits) and inertia into the simulation's
own copy of those model fields (``Batch.expand``), then ``Batch.set_const``.  So every
simulation can hold any 5 of the 900 training shapes, at the physics cost of 5 objects.

How the fields are made right:
* ``set_const`` (after the inertia changes) recomputes bounding spheres and boxes from geom
  sizes, which is wrong for meshes: the geom fields are written again after it.
* ``ShapeLibrary`` compiles every shape once (one body each) and re-expresses its geoms
  in the body's principal inertial frame; slot bodies have that frame as body frame, so
  a slot's free-joint position is the object's centre of mass and its inertia is diagonal
  whatever shape it holds (the fields MuJoCo derives from that at compile time hold).
* A shape with fewer parts than ``PARTS`` leaves the rest of its slot's geoms inert:
  tiny, transparent, in a hidden group, colliding with nothing.
* Midphase collision (per-body bounding-volume trees, compiled for the initial shapes) is
  off; MuJoCo then tests the geom pairs of two bodies all against all, with the per-geom
  bounds we write.  Bodies have at most 3 geoms, so this costs nothing.
A test compares a slot-swapped simulation with one compiled directly with those shapes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from torchrl_nav.sim.portable_math import matmul, matvec
from torchrl_nav.tasks.kuka_grasp.objects import (
    FRICTION,
    MASS,
    ObjectShape,
    part_volume,
)

SLOTS = 5  # objects per episode (paper)
PARTS = 3  # geoms per slot: the most parts a shape has
OBJECT_GROUP = 2  # geom group of the objects (static scene 0, arm 1)
HIDDEN_GROUP = 5  # inert slot geoms live here (never rendered)
INERT_SIZE = 1e-4  # m, an inert geom's size

_GEOM_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "mesh": mujoco.mjtGeom.mjGEOM_MESH,
}
# the per-geom model fields a slot takes from its shape (all per-simulation, via Batch.expand)
GEOM_FIELDS = (
    "geom_type",
    "geom_dataid",
    "geom_size",
    "geom_pos",
    "geom_quat",
    "geom_rbound",
    "geom_aabb",
    "geom_contype",
    "geom_conaffinity",
    "geom_rgba",
    "geom_group",
)


def _mesh_name(shape: ObjectShape, part: int) -> str:
    return f"shape{shape.index}_{part}"


def _add_meshes(spec: mujoco.MjSpec, shapes: list[ObjectShape]) -> None:
    for shape in shapes:
        for j, part in enumerate(shape.parts):
            if part.kind == "mesh":
                spec.add_mesh(name=_mesh_name(shape, j), uservert=part.vertices.reshape(-1).tolist())


def _add_parts(body, shape: ObjectShape) -> None:
    volumes = [1.0 if p.kind == "mesh" else part_volume(p) for p in shape.parts]
    for j, (part, vol) in enumerate(zip(shape.parts, volumes, strict=True)):
        extra = (
            {"meshname": _mesh_name(shape, j)}
            if part.kind == "mesh"
            else {"size": list(part.size) + [0.0] * (3 - len(part.size))}
        )
        body.add_geom(
            type=_GEOM_TYPES[part.kind],
            pos=list(part.pos),
            quat=list(part.quat),
            mass=MASS * vol / sum(volumes),
            **extra,
        )


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


@dataclass
class ShapeLibrary:
    """Compiled, slot-ready fields of every shape of a split: ``geom[field]`` is (num_shapes, PARTS, ...)."""

    shapes: list[ObjectShape]
    geom: dict[str, np.ndarray]
    inertia: np.ndarray  # (num_shapes, 3) principal moments, kg m^2
    half_height: np.ndarray  # (num_shapes,) m, the largest |z| of the shape in its slot frame
    radius: np.ndarray  # (num_shapes,) m, bounding radius about the centre of mass

    @classmethod
    def build(cls, shapes: list[ObjectShape]) -> ShapeLibrary:
        spec = mujoco.MjSpec()
        _add_meshes(spec, shapes)
        for k, shape in enumerate(shapes):
            _add_parts(spec.worldbody.add_body(name=f"shape{k}", pos=[k * 0.2, 0.0, 0.0]), shape)
        m = spec.compile()
        n = len(shapes)
        geom = {
            "geom_type": np.full((n, PARTS), int(mujoco.mjtGeom.mjGEOM_SPHERE), np.int32),
            "geom_dataid": np.full((n, PARTS), -1, np.int32),
            "geom_size": np.zeros((n, PARTS, 3)) + [INERT_SIZE, 0.0, 0.0],
            "geom_pos": np.zeros((n, PARTS, 3)),
            "geom_quat": np.zeros((n, PARTS, 4)) + [1.0, 0.0, 0.0, 0.0],
            "geom_rbound": np.full((n, PARTS), INERT_SIZE),
            "geom_aabb": np.zeros((n, PARTS, 6)) + [0, 0, 0, INERT_SIZE, INERT_SIZE, INERT_SIZE],
            "geom_contype": np.zeros((n, PARTS), np.int32),
            "geom_conaffinity": np.zeros((n, PARTS), np.int32),
            "geom_rgba": np.zeros((n, PARTS, 4)),
            "geom_group": np.full((n, PARTS), HIDDEN_GROUP, np.int32),
        }
        inertia, half_height, radius = np.zeros((n, 3)), np.zeros(n), np.zeros(n)
        for k, shape in enumerate(shapes):
            b = m.body(f"shape{k}").id
            ipos, iquat = m.body_ipos[b].copy(), m.body_iquat[b].copy()
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, iquat)
            rot = rot.reshape(3, 3)
            inv = np.array([iquat[0], -iquat[1], -iquat[2], -iquat[3]])
            inertia[k] = m.body_inertia[b]
            extent = []
            for j in range(m.body_geomnum[b]):
                g = m.body_geomadr[b] + j
                pos = matvec(rot.T, m.geom_pos[g] - ipos)  # the geom in the principal inertial frame
                quat = _quat_mul(inv, m.geom_quat[g])
                geom["geom_type"][k, j] = m.geom_type[g]
                geom["geom_dataid"][k, j] = m.geom_dataid[g]
                geom["geom_size"][k, j] = m.geom_size[g]
                geom["geom_pos"][k, j] = pos
                geom["geom_quat"][k, j] = quat
                geom["geom_rbound"][k, j] = m.geom_rbound[g]
                geom["geom_aabb"][k, j] = m.geom_aabb[g]
                geom["geom_contype"][k, j] = 1
                geom["geom_conaffinity"][k, j] = 1
                geom["geom_rgba"][k, j] = shape.rgba
                geom["geom_group"][k, j] = OBJECT_GROUP
                extent.append(_extent_points(m, g, pos, quat))
            pts = np.concatenate(extent)
            half_height[k] = np.abs(pts[:, 2]).max()
            radius[k] = np.linalg.norm(pts, axis=1).max()
        return cls(shapes, geom, inertia, half_height, radius)


def _extent_points(m: mujoco.MjModel, g: int, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """The corners of geom ``g``'s bounding box, in the slot frame (a safe bound of its extent)."""
    c, h = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
    corners = c + h * np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat)
    return matmul(corners, rot.reshape(3, 3).T) + pos


def build_grasp_model(arm_mjcf: str | Path, library: ShapeLibrary, slots: int = SLOTS) -> mujoco.MjModel:
    """The arm's scene, every mesh of ``library``, and ``slots`` object bodies holding its first shapes."""
    spec = mujoco.MjSpec.from_file(str(arm_mjcf))
    _add_meshes(spec, library.shapes)
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_MIDPHASE  # see the module docstring
    for s in range(slots):
        # parked apart under the table until an episode drops it into the tray
        # (ipos and iquat must be given: MjSpec otherwise takes the body's pos as ipos)
        body = spec.worldbody.add_body(
            name=f"object{s}",
            pos=[0.3 + 0.1 * s, 0.0, -0.3],
            explicitinertial=True,
            mass=MASS,
            inertia=[1e-5, 1e-5, 1e-5],
            ipos=[0.0, 0.0, 0.0],
            iquat=[1.0, 0.0, 0.0, 0.0],
        )
        body.add_freejoint(name=f"object{s}")
        for j in range(PARTS):
            body.add_geom(
                name=f"object{s}_{j}",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[0.01, 0, 0],
                friction=[FRICTION, 0.005, 0.0001],
                condim=3,
                group=OBJECT_GROUP,
            )
    m = spec.compile()
    mesh_ids = [
        m.mesh(_mesh_name(sh, j)).id for sh in library.shapes for j, p in enumerate(sh.parts) if p.kind == "mesh"
    ]
    if mesh_ids != list(range(len(mesh_ids))):  # the library's mesh ids must be the model's
        raise RuntimeError("kuka_scene: the model's mesh order differs from the shape library's")
    return m


def slot_geoms(m: mujoco.MjModel, slots: int = SLOTS) -> np.ndarray:
    """(slots, PARTS) geom ids of the slots' geoms."""
    return np.array([[m.geom(f"object{s}_{j}").id for j in range(PARTS)] for s in range(slots)])


def slot_bodies(m: mujoco.MjModel, slots: int = SLOTS) -> np.ndarray:
    return np.array([m.body(f"object{s}").id for s in range(slots)])


def write_shapes(
    batch,
    fields: dict[str, np.ndarray],
    inertia: np.ndarray,
    library: ShapeLibrary,
    geoms: np.ndarray,
    bodies: np.ndarray,
    rows: np.ndarray,
    shapes: np.ndarray,
) -> None:
    """Give slot s of simulation rows[i] the shape shapes[i, s]: write the expanded fields of ``batch``
    (``fields``: GEOM_FIELDS -> expanded array, ``inertia``: the expanded body_inertia), then
    ``set_const`` for the constants derived from the inertia.  set_const also recomputes the
    geoms' bounding spheres and boxes from their sizes (wrongly for a mesh, which it leaves at
    the compiled slot's), so the geom fields are written again after it."""

    def write():
        for name, value in fields.items():
            value[rows[:, None, None], geoms[None]] = library.geom[name][shapes]

    write()
    inertia[rows[:, None], bodies[None]] = library.inertia[shapes]
    batch.set_const(ids=rows)
    write()
