"""CPU-independent numbers, piece by piece: the fixed-order linear algebra the simulations use, the IK step
built on it, the portable initial weights, and the learner's kernel mode."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from torch import nn

from torchrl_nav import kernels
from torchrl_nav.app import check_kernel_mode
from torchrl_nav.models.portable_init import fill_uniform, portable_init
from torchrl_nav.sim.portable_math import cholesky_solve, dot, eigh3, matmul, matvec, norm
from torchrl_nav.tasks.kuka_grasp.grasp_oracle import _rotations, thinnest_yaw
from torchrl_nav.tasks.kuka_grasp.ik import dls_step

RNG = np.random.default_rng(0)


def test_small_products_equal_numpy_to_rounding():
    a, b, v = RNG.normal(size=(5, 4, 3)), RNG.normal(size=(5, 3, 6)), RNG.normal(size=(5, 3))
    assert np.allclose(matmul(a, b), a @ b, rtol=1e-14, atol=1e-14)
    assert np.allclose(matvec(a, v), (a @ v[..., None])[..., 0], rtol=1e-14, atol=1e-14)
    assert np.allclose(dot(v, v), np.einsum("ij,ij->i", v, v)) and np.allclose(norm(v), np.linalg.norm(v, axis=1))


def test_small_products_sum_in_index_order():
    """The order is the written one: ((a0 b0 + a1 b1) + a2 b2), whatever the CPU (BLAS may fuse or reorder)."""
    a, b = RNG.normal(size=(200, 3)), RNG.normal(size=(200, 3))
    expected = [(x[0] * y[0] + x[1] * y[1]) + x[2] * y[2] for x, y in zip(a.tolist(), b.tolist(), strict=True)]
    assert dot(a, b).tolist() == expected


def test_cholesky_solve_solves_symmetric_positive_definite_systems():
    for n in (1, 3, 6):
        m = RNG.normal(size=(n, n))
        a, b = m @ m.T + 0.1 * np.eye(n), RNG.normal(size=(n, 2))
        out = np.empty_like(b)
        cholesky_solve(a, b, out)
        assert np.allclose(a @ out, b, atol=1e-10)


def test_eigh3_matches_lapack_up_to_sign():
    for _ in range(50):
        m = RNG.normal(size=(3, 3))
        m = m + m.T
        vals, vecs = eigh3(m)
        ref_vals, ref_vecs = np.linalg.eigh(m)
        assert np.allclose(vals, ref_vals, atol=1e-10)
        assert np.allclose(np.abs((vecs * ref_vecs).sum(axis=0)), 1.0, atol=1e-8)
    vals, vecs = eigh3(np.diag([3.0, 1.0, 2.0]))
    assert vals.tolist() == [1.0, 2.0, 3.0] and np.array_equal(np.abs(vecs[:, 0]), [0.0, 1.0, 0.0])


def test_dls_step_is_the_damped_least_squares_step():
    """The same step as the textbook formula written with LAPACK, to rounding."""
    m, damping = 8, 0.02
    jac, err, pull = RNG.normal(size=(m, 6, 7)), RNG.normal(size=(m, 6)), RNG.normal(size=(m, 7))
    out = np.empty((m, 7))
    dls_step(jac, err, pull, damping, out)
    jt = jac.transpose(0, 2, 1)
    jjt = jac @ jt
    task = (jt @ np.linalg.inv(jjt + np.eye(6) * damping**2) @ err[:, :, None])[:, :, 0]
    null = np.eye(7) - jt @ np.linalg.solve(jjt + np.eye(6) * damping**2 * 1e-6, jac)
    assert np.allclose(out, task + (null @ pull[:, :, None])[:, :, 0], atol=1e-8)


def test_thinnest_yaw_closes_the_jaw_across_the_thinnest_axis():
    """The closed form equals the eigenvector of the least horizontal spread (folded to [-pi/2, pi/2))."""
    quat = RNG.normal(size=(100, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    inertia = RNG.uniform(0.1, 1.0, size=(100, 3))
    yaw = thinnest_yaw(quat, inertia)
    spread = 0.5 * inertia.sum(-1, keepdims=True) - inertia
    rot = _rotations(quat)
    world = rot @ (spread[..., :, None] * np.swapaxes(rot, -1, -2))
    u = np.linalg.eigh(world[..., :2, :2])[1][..., :, 0]
    jaw = np.stack([-np.sin(yaw), np.cos(yaw)], -1)
    assert np.allclose(np.abs((jaw * u).sum(-1)), 1.0, atol=1e-9)
    assert np.all((yaw >= -math.pi / 2) & (yaw < math.pi / 2))


def test_portable_uniform_is_torch_bits_scaled_in_float64():
    torch.manual_seed(4)
    bits = torch.rand(64, 3)
    torch.manual_seed(4)
    w = fill_uniform(torch.empty(64, 3), -0.25, 0.75)
    assert torch.equal(w, (bits.double() * 1.0 - 0.25).float())


def test_networks_built_portably_keep_torchs_bounds_and_refuse_other_draws():
    torch.manual_seed(0)
    with portable_init():
        layer = nn.Linear(20, 64)
        conv = nn.Conv2d(3, 8, 5)
        xavier = nn.init.xavier_uniform_(torch.empty(30, 10))
        direct = torch.empty(1000).uniform_(2.0, 3.0)
        with pytest.raises(NotImplementedError, match="no CPU-independent form"):
            nn.init.orthogonal_(torch.empty(4, 4))
        with pytest.raises(NotImplementedError, match="normal_ has no CPU-independent form"):
            torch.empty(4).normal_()
    bound = 1 / math.sqrt(20)  # nn.Linear's Kaiming-uniform (a = sqrt 5) and its bias
    assert layer.weight.abs().max() <= bound and layer.weight.abs().max() > 0.9 * bound
    assert layer.bias.abs().max() <= bound and conv.weight.abs().max() <= 1 / math.sqrt(75)
    assert xavier.abs().max() <= math.sqrt(6 / 40) and direct.min() >= 2.0 and direct.max() < 3.0
    assert layer.weight.requires_grad  # still a parameter, filled in place


def test_the_learner_runs_on_the_pinned_kernels_here():
    """The test process imported torchrl_nav before torch (conftest), as every entry point does."""
    record = kernels.kernel_record()
    assert record["mode"] == "portable" and record["mkl_cbwr"] == "AVX2"
    if "avx2" in open("/proc/cpuinfo").read().split():
        kernels.configure_torch()
        assert kernels.kernel_record()["portable"] and torch.backends.cpu.get_cpu_capability() == "AVX2"


def test_an_unknown_kernel_mode_is_refused_in_one_line(monkeypatch, capsys):
    monkeypatch.setenv(kernels.MODE_VARIABLE, "fastest")
    with pytest.raises(SystemExit) as stop:
        check_kernel_mode()
    assert stop.value.code == 2
    assert capsys.readouterr().err.strip() == (
        "error: TORCHRL_NAV_KERNELS='fastest' is not allowed: choose one of portable, strict, native "
        "(environment variable)."
    )


def test_ray_workers_get_the_kernel_choice(monkeypatch):
    monkeypatch.setenv(kernels.MODE_VARIABLE, "strict")
    assert kernels.worker_environment() == {
        "TORCHRL_NAV_KERNELS": "strict",
        "ATEN_CPU_CAPABILITY": "default",
        "MKL_CBWR": "COMPATIBLE",
    }
