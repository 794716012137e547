"""The core's per-step checks as compiled kernels (numba): one pass over envs instead of a
handful of tiny NumPy operations, which at 256 envs cost more than the arithmetic."""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True)
def clip_actions(action, out):
    """out = action clipped to [-1, 1] (float64); returns the first row holding a NaN or inf, or -1."""
    bad = -1
    for i in range(action.shape[0]):
        for j in range(action.shape[1]):
            a = action[i, j]
            if not math.isfinite(a):
                if bad < 0:
                    bad = i
                a = 0.0
            out[i, j] = min(max(a, -1.0), 1.0)
    return bad


@numba.njit(cache=True)
def diverged_rows(steps, sim_time, qpos, qvel, sim_errors, frame_skip, timestep, tolerance, out):
    """Per env: its clock lags the one its step count implies (MuJoCo reset it), its state is not
    finite, or the batch flagged it; clears the flags."""
    for i in range(steps.shape[0]):
        bad = abs(sim_time[i] - ((steps[i] + 1) * frame_skip) * timestep) > tolerance or sim_errors[i]
        for j in range(qpos.shape[1]):
            if not math.isfinite(qpos[i, j]):
                bad = True
        for j in range(qvel.shape[1]):
            if not math.isfinite(qvel[i, j]):
                bad = True
        out[i] = bad
        sim_errors[i] = False
