"""Inverse kinematics for the kuka_grasp arm: damped least squares, vectorised over simulations.

Targets are top-down gripper poses: a position of the ``ee`` site and a yaw about the
world z axis, with the fingers pointing straight down.  Each iteration writes the joint
angles of every row into a kinematic-only ``mujoco.batch.Batch`` of the arm (contacts
off), computes the site poses and the Jacobians there for all rows in two C calls, and
takes a damped least-squares step on the 6-D pose error.  The arm has 7 joints for a
6-D task; the spare degree of freedom is pulled towards a rest posture in the
Jacobian's null space, which keeps the elbow up and the solution smooth from step to step.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import mujoco.batch
import numba
import numpy as np

from torchrl_nav.sim.portable_math import cholesky_solve

ARM_JOINTS = 7


def down_rotation(yaw: np.ndarray) -> np.ndarray:
    """(n, 3, 3): the ee site frame with its z axis (the fingers) pointing down, turned by ``yaw``
    about the world z axis.  Yaw 0 is the arm's own frame when it reaches straight out along +x
    and bends down (the site's y axis, the jaw's closing direction, along +y): the start posture
    needs no wrist turn, and the IK never starts half a turn away (where the error vanishes)."""
    c, s = np.cos(yaw), np.sin(yaw)
    z = np.zeros_like(yaw)
    cols = [np.stack([-c, -s, z], -1), np.stack([-s, c, z], -1), np.stack([z, z, z - 1.0], -1)]
    return np.stack(cols, axis=-1)


def jaw_direction(yaw: np.ndarray) -> np.ndarray:
    """(..., 2) the horizontal direction the fingers close along at wrist ``yaw``."""
    return np.stack([-np.sin(yaw), np.cos(yaw)], axis=-1)


def rotation_error(rot: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(n, 3) world-frame rotation vector (small-angle) taking ``rot`` to ``target``."""
    return 0.5 * np.cross(rot, target, axis=1).sum(axis=2)


@numba.njit(cache=True)
def dls_step(jac: np.ndarray, err: np.ndarray, pull: np.ndarray, damping: float, out: np.ndarray) -> None:
    """One damped least-squares step per row into ``out`` (m, 7): ``J^T (J J^T + d^2 I)^-1 e`` for the
    pose error ``e`` (m, 6), plus the posture ``pull`` (m, 7) through the (almost) exact null-space
    projector ``I - J^T (J J^T + 1e-6 d^2 I)^-1 J``, so that it leaves the pose alone (a damped projector
    leaks, and the error would stall at ~1 mm).  Two 6 x 6 Cholesky solves per row, in a fixed order of
    operations (no BLAS or LAPACK, whose kernels differ by CPU)."""
    m, rows, cols = jac.shape
    jjt = np.empty((rows, rows))
    reg = np.empty((rows, rows))
    rhs = np.empty((rows, 2))
    sol = np.empty((rows, 2))
    for i in range(m):
        for r in range(rows):
            for c in range(rows):
                s = 0.0
                for k in range(cols):
                    s += jac[i, r, k] * jac[i, c, k]
                jjt[r, c] = s
                reg[r, c] = s
            jjt[r, r] += damping * damping
            reg[r, r] += damping * damping * 1e-6
        for r in range(rows):
            s = 0.0
            for k in range(cols):
                s += jac[i, r, k] * pull[i, k]
            rhs[r, 0] = err[i, r]
            rhs[r, 1] = s
        cholesky_solve(jjt, rhs[:, :1], sol[:, :1])
        cholesky_solve(reg, rhs[:, 1:], sol[:, 1:])
        for k in range(cols):
            s = pull[i, k]
            for r in range(rows):
                s += jac[i, r, k] * sol[r, 0]
            for r in range(rows):
                s -= jac[i, r, k] * sol[r, 1]
            out[i, k] = s


class ArmIK:
    """Damped least squares IK for the first ``ARM_JOINTS`` joints of ``model``, ``nsim`` rows at a time."""

    def __init__(
        self,
        model: mujoco.MjModel,
        nsim: int,
        site: str = "ee",
        nthread: int = 1,
        damping: float = 0.02,
        iterations: int = 30,
        tolerance: float = 2e-4,
        rest: np.ndarray | None = None,
        null_gain: float = 0.3,
        rot_weight: float = 0.5,
    ):
        kin = model.__copy__()
        kin.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
        self.batch = mujoco.batch.Batch(kin, nsim=int(nsim), nthread=int(nthread))
        self.qpos = self.batch.bind("qpos")
        self.site_xpos = self.batch.bind("site_xpos")
        self.site_xmat = self.batch.bind("site_xmat")
        self.site = model.site(site).id
        self.body = int(model.site_bodyid[self.site])
        self.lo = model.jnt_range[:ARM_JOINTS, 0].copy()
        self.hi = model.jnt_range[:ARM_JOINTS, 1].copy()
        self.damping, self.iterations, self.tolerance = damping, iterations, tolerance
        self.rest = np.zeros(ARM_JOINTS) if rest is None else np.asarray(rest, np.float64)
        self.null_gain, self.rot_weight = null_gain, rot_weight
        self.dof = np.array([model.jnt_dofadr[j] for j in range(ARM_JOINTS)])

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The ee site's world position (m, 3) and rotation (m, 3, 3) for joint angles ``q`` (m, 7)."""
        ids = np.arange(len(q))
        self.qpos[ids, :ARM_JOINTS] = q
        self.batch.forward(ids=ids, stage=int(mujoco.mjtStage.mjSTAGE_POS))
        return self.site_xpos[ids, self.site].copy(), self.site_xmat[ids, self.site].reshape(-1, 3, 3).copy()

    def solve(self, pos: np.ndarray, yaw: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles (m, 7) that put the ee site at ``pos`` (m, 3) pointing down with ``yaw`` (m,),
        starting from ``q`` (m, 7); and the remaining position error (m,) in m."""
        q = np.array(q, np.float64)
        target = down_rotation(np.asarray(yaw, np.float64))
        ids = np.arange(len(q))
        err_pos = np.full(len(q), np.inf)
        dq = np.empty_like(q)
        for _ in range(self.iterations):
            x, rot = self.forward(q)
            e = np.concatenate([pos - x, self.rot_weight * rotation_error(rot, target)], axis=1)
            err_pos = np.linalg.norm(e[:, :3], axis=1)
            if np.abs(e).max() < self.tolerance:
                break
            jacp, jacr = self.batch.jac(self.body, x, ids=ids)
            jac = np.concatenate([jacp[:, :, self.dof], self.rot_weight * jacr[:, :, self.dof]], axis=1)
            dls_step(jac, e, self.null_gain * (self.rest - q), self.damping, dq)
            step = np.abs(dq).max(axis=1, keepdims=True)
            dq *= np.minimum(1.0, 0.3 / np.maximum(step, 1e-12))  # at most 0.3 rad per joint per iteration
            q = np.clip(q + dq, self.lo, self.hi)
        return q, err_pos


class ArmPose(NamedTuple):
    """The arm and the jaw of m sims in the world frame (MuJoCo's conventions)."""

    chain: np.ndarray  # (m, len(ARM_BODIES) + 1, 3) body origins base to flange, then the end effector
    finger_pos: np.ndarray  # (m, 2, 3) finger box centres
    finger_quat: np.ndarray  # (m, 2, 4) their orientations, quaternions wxyz
    finger_half: np.ndarray  # (2, 3) their half-sizes
