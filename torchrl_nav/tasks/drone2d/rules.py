"""drone2d's per-frame game rules as compiled kernels (numba), one pass over envs.

A step holds the action for 5 frames and the game scores every frame; with 256
envs, NumPy would spend most of that time dispatching tiny (n, 5) array
operations.  The rules themselves (what a hit and a crash are, each reward term)
are documented in drone2d.py; this module only evaluates them.
"""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True)
def balloon_distance(px, pz, balloon, in_game, start, hit_radius, dist, hit_at):
    """For each env i with start[i] >= 0: its distance to its balloon at frames start[i]..
    (written into dist) up to and including the first frame of an in-game drone within
    hit_radius (hit_at[i]; -1 if none).  Frames after a hit belong to the next balloon,
    so they are left for the next call."""
    n, frames = px.shape
    for i in range(n):
        hit_at[i] = -1
        if start[i] < 0:
            continue
        bx, bz = balloon[i, 0], balloon[i, 1]
        for f in range(start[i], frames):
            d = math.hypot(bx - px[i, f], bz - pz[i, f])
            dist[i, f] = d
            if in_game[i] and d < hit_radius:
                hit_at[i] = f
                break


@numba.njit(cache=True)
def frame_totals(dist, in_game, crash_distance, crashed, alive_frames, distance_sum):
    """Per env: crashed (an in-game frame farther than crash_distance), the frames that
    count (in game, up to and including the crash frame) and their summed distance."""
    n, frames = dist.shape
    for i in range(n):
        crashed[i] = False
        alive_frames[i] = 0
        distance_sum[i] = 0.0
        if not in_game[i]:
            continue
        for f in range(frames):
            alive_frames[i] += 1
            distance_sum[i] += dist[i, f]
            if dist[i, f] > crash_distance:
                crashed[i] = True
                break


@numba.njit(cache=True)
def observe(qpos, qvel, balloon, scale, out):
    """The 9-value observation of every env (see drone2d.py) into out (n, 9) float32."""
    for i in range(qpos.shape[0]):
        ox, oz = balloon[i, 0] - qpos[i, 0], balloon[i, 1] - qpos[i, 1]
        s, c = math.sin(qpos[i, 2]), math.cos(qpos[i, 2])
        out[i, 0] = ox / scale
        out[i, 1] = oz / scale
        out[i, 2] = (ox * c + oz * s) / scale
        out[i, 3] = (-ox * s + oz * c) / scale
        out[i, 4] = qvel[i, 0] / 5.0
        out[i, 5] = qvel[i, 1] / 5.0
        out[i, 6] = s
        out[i, 7] = c
        out[i, 8] = qvel[i, 2] / 5.0
