"""A task's runtime state as flat arrays, for checkpoints that resume exactly.

A task keeps its per-env state (targets, people, balloons, walls, step and episode counters,
the last scan) in NumPy arrays on itself and on the parts it owns (the crowd, the LiDAR, an
expert), and its physics in the batch's integration state. ``runtime_state`` finds all of
them by walking the task's attributes, so a new task or a new array needs no checkpoint code;
``load_runtime_state`` writes the saved values back in place (views into the batch stay views).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

# attributes that are not per-run state: the model and batch (physics is saved as batch.state),
# the parameters (the config restores them) and the random streams (saved on their own)
SKIP = frozenset({"model", "batch", "p", "streams", "_rollout_buffers"})
SCALARS = (bool, int, float, np.integer, np.floating)


def _owned(value) -> bool:
    return type(value).__module__.startswith("torchrl_nav") and (hasattr(value, "__dict__") or _is_record(value))


def _is_record(obj) -> bool:
    return isinstance(obj, tuple) and hasattr(obj, "_asdict")  # a NamedTuple


def _members(obj) -> dict:
    return obj._asdict() if _is_record(obj) else vars(obj)


def _walk(obj, prefix: str, seen: set, arrays: dict, scalars: dict) -> None:
    if id(obj) in seen:
        return
    seen.add(id(obj))
    for name, value in _members(obj).items():
        if name in SKIP:
            continue
        key = f"{prefix}{name}"
        if isinstance(value, np.ndarray):
            if value.flags.writeable and value.dtype != object:
                arrays[key] = value
        elif isinstance(value, SCALARS) and not _is_record(obj):
            scalars[key] = (obj, name)
        elif isinstance(value, dict):
            for k, v in value.items():
                if isinstance(k, str) and isinstance(v, np.ndarray) and v.flags.writeable and v.dtype != object:
                    arrays[f"{key}[{k}]"] = v
        elif _owned(value):
            _walk(value, f"{key}.", seen, arrays, scalars)


def _find(task) -> tuple[dict, dict]:
    arrays: dict[str, np.ndarray] = {}
    scalars: dict[str, Any] = {}
    _walk(task, "", set(), arrays, scalars)
    return arrays, scalars


def runtime_state(task) -> dict[str, torch.Tensor]:
    """Copies of every runtime array and number of ``task``, and its sims' integration state."""
    arrays, scalars = _find(task)
    out = {f"array/{k}": torch.from_numpy(np.array(v, copy=True)) for k, v in arrays.items()}
    for key, (obj, name) in scalars.items():
        value = getattr(obj, name)
        exact = isinstance(value, (float, np.floating))  # float64: a float32 tensor would round it
        out[f"scalar/{key}"] = torch.tensor(
            float(value) if exact else int(value), dtype=torch.float64 if exact else torch.int64
        )
    out["physics"] = torch.from_numpy(np.array(task.batch.state, copy=True))
    return out


def load_runtime_state(task, state: dict[str, torch.Tensor]) -> None:
    """Write ``state`` (from ``runtime_state`` of a task built the same way) back into ``task``."""
    arrays, scalars = _find(task)
    physics = state["physics"].numpy()
    if physics.shape != task.batch.state.shape:
        raise ValueError(
            f"the saved physics state has shape {tuple(physics.shape)}, this task's {tuple(task.batch.state.shape)}"
        )
    task.batch.state[...] = physics
    for key, value in state.items():
        kind, _, name = key.partition("/")
        if kind == "array" and name in arrays:
            target = arrays[name]
            if target.shape != tuple(value.shape):
                raise ValueError(f"the saved {name} has shape {tuple(value.shape)}, this task's {target.shape}")
            target[...] = value.numpy()
        elif kind == "scalar" and name in scalars:
            obj, attr = scalars[name]
            old = getattr(obj, attr)
            setattr(obj, attr, type(old)(value.item()))
