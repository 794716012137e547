"""Same seed, same numbers on another CPU: the rollout and network hashes, and short PPO and SAC runs,
under the kernel choices another x86-64 machine would make.

A CPU is simulated by what picks the kernels: OpenBLAS's core type (numpy's BLAS and LAPACK), NumPy's
own SIMD dispatch, ATen's CPU capability, MKL's code path and oneDNN's instruction set.  Each variant
runs in a fresh process (all of them are read when a library loads) and must reproduce the hashes
recorded in tests/test_rollout_hashes.py and the metrics of the same run with none of them set.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_rollout_hashes import AGENT_HASHES, HASHES

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("portable_numbers")]

ROOT = Path(__file__).resolve().parents[1]
KERNEL_VARIABLES = ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "ATEN_CPU_CAPABILITY", "MKL_CBWR")
KERNEL_VARIABLES += ("ONEDNN_MAX_CPU_ISA", "TORCHRL_NAV_KERNELS", "GALLIUM_OVERRIDE_CPU_CAPS", "GLIBC_TUNABLES")
# below x86-64-v3: glibc's libm without its FMA variants, llvmpipe without AVX (docs/testing.md)
NO_FMA_LIBM = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F,-AVX_Fast_Unaligned_Load"}
SSE_RENDERER = {"GALLIUM_OVERRIDE_CPU_CAPS": "sse4.1"}
# another CPU's picks (the values this one would not make by itself)
VARIANTS = {
    "openblas-prescott": {"OPENBLAS_CORETYPE": "Prescott"},  # SSE3, no FMA
    "openblas-haswell": {"OPENBLAS_CORETYPE": "Haswell"},  # AVX2 + FMA
    "openblas-zen-numpy-v2": {"OPENBLAS_CORETYPE": "Zen", "NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL"},
    "llvmpipe-without-avx512": {"GALLIUM_OVERRIDE_CPU_CAPS": "avx"},  # the renderer of an AVX2 CPU
    # what a user or another CPU's defaults would set for torch: the portable mode must override it
    "aten-avx2-mkl-avx2": {"ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "AVX2", "ONEDNN_MAX_CPU_ISA": "AVX2"},
    "aten-avx512-mkl-avx512": {
        "ATEN_CPU_CAPABILITY": "avx512",
        "MKL_CBWR": "AVX512",
        "ONEDNN_MAX_CPU_ISA": "AVX512_CORE",
    },
    "aten-default-mkl-compatible-prescott": {
        "ATEN_CPU_CAPABILITY": "default",
        "MKL_CBWR": "COMPATIBLE",
        "OPENBLAS_CORETYPE": "Prescott",
    },
}
RUNS = {
    "ppo": ["algo=ppo", "algo.frames_per_batch=1024", "algo.minibatch_size=256", "total_frames=2048"],
    "sac": [
        "algo=sac",
        "algo.frames_per_batch=256",
        "algo.warmup_frames=256",
        "algo.utd_ratio=0.25",
        "algo.buffer_size=2048",
        "total_frames=512",
    ],
}
TWO_BATCHES = ["env.num_envs=32", "progress=false", "logger=none", "eval.episodes=4", "eval.record_envs=0"]
TWO_BATCHES += ["eval.interval=1", "checkpoint.interval=1000", "+eval.env.game_seconds=10"]


def cpu_has_avx2() -> bool:
    flags = Path("/proc/cpuinfo").read_text().split()
    return "avx2" in flags and "fma" in flags


def environment(variant: dict[str, str]) -> dict[str, str]:
    """This process's environment without any kernel choice of its own, plus ``variant``'s."""
    env = {k: v for k, v in os.environ.items() if k not in KERNEL_VARIABLES}
    return env | {"MUJOCO_GL": env.get("MUJOCO_GL", "egl")} | variant


def hashes_in(variant: dict[str, str]) -> dict[str, str]:
    script = ROOT / "tests" / "test_rollout_hashes.py"
    out = subprocess.run(
        [sys.executable, str(script)], env=environment(variant), cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def metrics_of(run_dir: Path) -> list[dict]:
    with open(run_dir / "metrics.csv") as f:
        return [{k: v for k, v in row.items() if not k.startswith(("perf/", "time/"))} for row in csv.DictReader(f)]


def train_in(variant: dict[str, str], algo: str, run_dir: Path) -> tuple[list[dict], dict]:
    cmd = [sys.executable, "launch/train.py", *RUNS[algo], *TWO_BATCHES, f"run_dir={run_dir}", "seed=5"]
    out = subprocess.run(cmd, env=environment(variant), cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    kernels = json.loads((run_dir / "run.json").read_text())[-1]["kernels"]
    return metrics_of(run_dir), kernels


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_hashes_on_another_cpu(variant):
    assert hashes_in(VARIANTS[variant]) == HASHES | AGENT_HASHES


@pytest.fixture(scope="module")
def reference_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("reference")
    return {algo: train_in({}, algo, root / algo) for algo in RUNS}


@pytest.mark.parametrize("variant", ["aten-avx512-mkl-avx512", "aten-default-mkl-compatible-prescott"])
@pytest.mark.parametrize("algo", sorted(RUNS))
def test_two_batch_run_on_another_cpu(algo, variant, reference_runs, tmp_path):
    rows, kernels = train_in(VARIANTS[variant], algo, tmp_path / "run")
    reference, reference_kernels = reference_runs[algo]
    assert len(reference) >= 2 and rows == reference
    assert kernels == reference_kernels
    if cpu_has_avx2():  # the portable kernels need AVX2 (a CPU without it records portable: false)
        assert kernels["portable"] and kernels["aten_cpu_capability"] == "AVX2" and kernels["mkl_cbwr"] == "AVX2"


@pytest.mark.parametrize("algo", sorted(RUNS))
def test_strict_mode_on_another_cpu(algo, tmp_path):
    """TORCHRL_NAV_KERNELS=strict pins the kernels every x86-64 CPU has, whatever is set outside."""
    strict = {"TORCHRL_NAV_KERNELS": "strict"}
    reference, reference_kernels = train_in(strict, algo, tmp_path / "reference")
    rows, kernels = train_in(strict | VARIANTS["aten-avx2-mkl-avx2"], algo, tmp_path / "run")
    assert len(reference) >= 2 and rows == reference and kernels == reference_kernels
    assert kernels["portable"] and kernels["aten_cpu_capability"] == "DEFAULT" and kernels["mkl_cbwr"] == "COMPATIBLE"


def test_native_mode_is_recorded_as_not_portable(tmp_path):
    """TORCHRL_NAV_KERNELS=native keeps the CPU's own kernels, and run.json says the run is not portable."""
    _, kernels = train_in({"TORCHRL_NAV_KERNELS": "native"}, "ppo", tmp_path / "run")
    assert kernels["mode"] == "native" and not kernels["portable"] and kernels["onednn"]


def rollout_in(variant: dict[str, str], case: str, out: Path) -> dict:
    script = ROOT / "tests" / "test_rollout_hashes.py"
    cmd = [sys.executable, str(script), "--dump", case, str(out)]
    done = subprocess.run(cmd, env=environment(variant), cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    with np.load(out) as tensors:
        return dict(tensors)


def test_an_sse_renderer_moves_at_most_a_gray_level_in_a_few_pixels(tmp_path):
    """llvmpipe without AVX (a CPU below x86-64-v3) rasterises a few pixels one level off; nothing else moves."""
    ours = rollout_in({}, "kuka_grasp", tmp_path / "ours.npz")
    sse = rollout_in(SSE_RENDERER, "kuka_grasp", tmp_path / "sse.npz")
    for key, value in ours.items():
        if value.dtype != np.uint8:
            assert np.array_equal(value, sse[key]), key
    images = [k for k, v in ours.items() if v.dtype == np.uint8]
    diff = np.concatenate([np.abs(ours[k].astype(int) - sse[k].astype(int)).ravel() for k in images])
    assert images and diff.max() <= 1 and (diff > 0).mean() <= 1e-5


@pytest.mark.parametrize("case", ["drone2d-discrete", "kuka_grasp", "social_nav", "maze-follow"])
def test_libm_without_fma_moves_the_last_bits_only(case, tmp_path):
    """glibc's sin/cos/exp without FMA round a few results the other way; over 48 steps that stays below
    1e-6 (kuka's contacts amplify it most), and the rest of the tasks do not move at all."""
    ours = rollout_in({}, case, tmp_path / "ours.npz")
    other = rollout_in(NO_FMA_LIBM, case, tmp_path / "other.npz")
    for key, value in ours.items():
        if case in ("drone2d-discrete", "kuka_grasp") and value.dtype.kind == "f":
            assert np.allclose(value, other[key], rtol=0, atol=1e-6), key
        elif case in ("social_nav", "maze-follow") or value.dtype.kind != "f":
            assert np.array_equal(value, other[key]), key
