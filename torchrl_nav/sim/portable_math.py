"""Small linear algebra whose result bits do not depend on the CPU.

NumPy sends ``@``, ``dot``, ``tensordot``, a vector's ``linalg.norm`` and every ``linalg`` solver to
BLAS or LAPACK, and OpenBLAS picks its kernels by CPU (FMA or not, the unrolling, the blocking):
the same product differs in its last bits from one machine to another, and a simulation that
feeds on it (an IK step, a mesh's principal axes) plays other episodes for the same seed.  Here
each sum runs in a fixed order, without fused multiply-adds: elementwise NumPy ufuncs (exact
IEEE operations) reduced over a short axis, or numba loops (LLVM contracts nothing unless asked).
The matrices are small (at most 7 x 7), where BLAS buys no speed anyway.
"""

from __future__ import annotations

import numba
import numpy as np


def matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` for stacked small matrices (..., n, k) x (..., k, m), summed in index order."""
    return (a[..., :, :, None] * b[..., None, :, :]).sum(axis=-2)


def matvec(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``a @ v`` for stacked small matrices (..., n, k) and vectors (..., k)."""
    return (a * v[..., None, :]).sum(axis=-1)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The inner product over the last axis."""
    return (a * b).sum(axis=-1)


def norm(v: np.ndarray) -> np.ndarray:
    """The Euclidean norm over the last axis (``np.linalg.norm`` of a 1-D array is a BLAS dot)."""
    return np.sqrt((v * v).sum(axis=-1))


@numba.njit(cache=True)
def cholesky_solve(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """Solve ``a x = b`` for a symmetric positive definite ``a`` (n, n) and ``b`` (n, r) into ``out``
    (n, r): an unpivoted Cholesky factorisation, then forward and back substitution."""
    n = a.shape[0]
    low = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = a[i, j]
            for k in range(j):
                s -= low[i, k] * low[j, k]
            if i == j:
                low[i, i] = np.sqrt(s) if s > 0.0 else 1e-300
            else:
                low[i, j] = s / low[j, j]
    for c in range(b.shape[1]):
        for i in range(n):
            s = b[i, c]
            for k in range(i):
                s -= low[i, k] * out[k, c]
            out[i, c] = s / low[i, i]
        for i in range(n - 1, -1, -1):
            s = out[i, c]
            for k in range(i + 1, n):
                s -= low[k, i] * out[k, c]
            out[i, c] = s / low[i, i]


@numba.njit(cache=True)
def eigh3(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and eigenvectors (columns) of a symmetric 3 x 3 matrix: cyclic Jacobi
    rotations in a fixed order until the off-diagonal vanishes (a few sweeps in float64)."""
    a = m.copy()
    v = np.eye(3)
    for _sweep in range(50):
        off = a[0, 1] * a[0, 1] + a[0, 2] * a[0, 2] + a[1, 2] * a[1, 2]
        scale = a[0, 0] * a[0, 0] + a[1, 1] * a[1, 1] + a[2, 2] * a[2, 2]
        if off <= 1e-30 * scale or off == 0.0:
            break
        for p in range(2):
            for q in range(p + 1, 3):
                if a[p, q] == 0.0:
                    continue
                theta = (a[q, q] - a[p, p]) / (2.0 * a[p, q])
                t = 1.0 / (abs(theta) + np.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(3):  # a <- a J (columns p, q)
                    akp, akq = a[k, p], a[k, q]
                    a[k, p] = c * akp - s * akq
                    a[k, q] = s * akp + c * akq
                for k in range(3):  # a <- J^T a (rows p, q)
                    apk, aqk = a[p, k], a[q, k]
                    a[p, k] = c * apk - s * aqk
                    a[q, k] = s * apk + c * aqk
                for k in range(3):
                    vkp, vkq = v[k, p], v[k, q]
                    v[k, p] = c * vkp - s * vkq
                    v[k, q] = s * vkp + c * vkq
    vals = np.array([a[0, 0], a[1, 1], a[2, 2]])
    order = np.argsort(vals, kind="mergesort")
    return vals[order], v[:, order]
