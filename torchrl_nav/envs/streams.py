"""Per-env random streams that are vectorised and checkpointable.

Each env of a batch owns independent streams keyed by (run seed, global env id,
stream name).  A draw is a pure function of that key and a per-env counter
(SplitMix64), so a batch of envs can sample in one NumPy call, results do not
depend on num_envs or on how envs are split across workers, and the whole RNG
state is a small integer array that goes into checkpoints.
"""

from __future__ import annotations

import zlib
from typing import Any

import numba
import numpy as np
import torch

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)


def _mix(x: Any) -> Any:
    """SplitMix64 finaliser on uint64 arrays (wrapping arithmetic)."""
    if np.ndim(x) == 0:  # NumPy warns about wrapping on scalars only; the errstate costs a few us
        with np.errstate(over="ignore"):
            return _mix(np.asarray(x).reshape(1))[0]
    x = x + _GOLDEN
    x = (x ^ (x >> np.uint64(30))) * _M1
    x = (x ^ (x >> np.uint64(27))) * _M2
    return x ^ (x >> np.uint64(31))


_S11, _S27, _S30, _S31 = np.uint64(11), np.uint64(27), np.uint64(30), np.uint64(31)
_TO_UNIT = 1.0 / (1 << 53)


@numba.njit(cache=True)
def _mix_one(x):
    """_mix for one uint64 inside compiled code (uint64 arithmetic wraps there too)."""
    x = x + _GOLDEN
    x = (x ^ (x >> _S30)) * _M1
    x = (x ^ (x >> _S27)) * _M2
    return x ^ (x >> _S31)


@numba.njit(cache=True)
def draw_uniform(key, counters, row, out):
    """``len(out)`` uniforms of one env's stream into ``out``, advancing its counter: the same
    numbers ``EnvStreams.uniform`` gives that env (for kernels that draw as they go)."""
    start = counters[row]
    for j in range(out.shape[0]):
        bits = _mix_one(key ^ _mix_one(start + np.uint64(j)))
        out[j] = (bits >> _S11) * _TO_UNIT
    counters[row] = start + np.uint64(out.shape[0])


class EnvStreams:
    """Independent uniform streams for envs ``env_offset .. env_offset + n`` (or ``env_ids``).

    Giving several rows the same env id makes them see the same draws: a
    tournament uses that to play every agent on the same balloon sequence.

    ``uniform(name, ids, k)`` returns ``(len(ids), k)`` floats in [0, 1) from
    stream ``name`` of each listed env and advances only those envs' counters.
    """

    def __init__(self, seed: int, num_envs: int, env_offset: int = 0, env_ids: np.ndarray | None = None):
        self.seed = int(seed)
        if env_ids is None:
            env_ids = np.arange(env_offset, env_offset + num_envs)
        self.env_ids = np.asarray(env_ids, dtype=np.uint64)
        self.counters: dict[str, np.ndarray] = {}
        self._keys: dict[str, np.ndarray] = {}

    def _key(self, name: str, ids: np.ndarray) -> np.ndarray:
        keys = self._keys.get(name)
        if keys is None:
            salt = np.uint64(zlib.crc32(name.encode()))
            base = _mix(np.uint64(self.seed & 0xFFFFFFFFFFFFFFFF) ^ (salt << np.uint64(32)))
            keys = self._keys[name] = _mix(base ^ _mix(self.env_ids))
        return keys[ids]

    def kernel_state(self, name: str, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(keys of envs ``ids``, the stream's counters by env): what ``draw_uniform`` needs to draw
        from stream ``name`` inside compiled code (it advances the counters in place)."""
        ids = np.asarray(ids, dtype=np.int64)
        counter = self.counters.setdefault(name, np.zeros(len(self.env_ids), np.uint64))
        return np.ascontiguousarray(self._key(name, ids)), counter

    def uniform(self, name: str, ids: np.ndarray, k: int = 1) -> np.ndarray:
        ids = np.asarray(ids, dtype=np.int64)
        counter = self.counters.setdefault(name, np.zeros(len(self.env_ids), np.uint64))
        start = counter[ids]
        draws = start[:, None] + np.arange(k, dtype=np.uint64)[None, :]
        bits = _mix(self._key(name, ids)[:, None] ^ _mix(draws))
        counter[ids] = start + np.uint64(k)
        # top 53 bits -> float64 in [0, 1)
        return (bits >> np.uint64(11)).astype(np.float64) * (1.0 / (1 << 53))

    def restart(self, name: str, ids: np.ndarray, block: np.ndarray) -> None:
        """Jump envs ``ids`` of stream ``name`` to the start of block ``block``.

        Keying a stream by (env, episode) this way makes episode k of env i see
        the same draws whatever happened in earlier episodes (e.g. the balloon
        sequence of a game does not depend on how well the agent played before).
        """
        counter = self.counters.setdefault(name, np.zeros(len(self.env_ids), np.uint64))
        counter[np.asarray(ids, np.int64)] = np.asarray(block, np.uint64) << np.uint64(32)

    def state_dict(self) -> dict:
        # counters travel as int64 tensors (same bits) so torch.load(weights_only=True) reads them
        return {
            "seed": self.seed,
            "counters": {k: torch.from_numpy(v.view(np.int64).copy()) for k, v in self.counters.items()},
        }

    def load_state_dict(self, state: dict) -> None:
        self.seed = int(state["seed"])
        self._keys = {}
        self.counters = {k: torch.as_tensor(v).numpy().view(np.uint64).copy() for k, v in state["counters"].items()}
