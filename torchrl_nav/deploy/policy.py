"""An exported policy on a robot computer: ``policy.json`` and its ONNX model, run by onnxruntime.

NumPy and onnxruntime only (``pip install .[deploy]``): nothing under torchrl_nav/deploy imports torch,
torchrl, tensordict, hydra or mujoco, so it runs where none of them is installed.

    policy = Policy.load("exports/social_nav")
    action = policy.act(observation)       # clipped to the action's bounds, as the env did in training
    v, w = policy.command(action)          # what the action commands, in SI units (policy.json's mapping)
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np


class Policy:
    """One exported deterministic policy: ``act`` maps an observation (or a batch of them) to actions."""

    def __init__(self, spec: dict, session):
        self.spec = spec
        self.session = session
        self.input_name = session.get_inputs()[0].name
        self.input_shape = tuple(spec["inputs"][0]["shape"])
        self.input_dtype = np.dtype(spec["inputs"][0]["dtype"])
        self.action = spec["action"]

    @classmethod
    def load(cls, folder: str | Path, threads: int = 1) -> Policy:
        """Read ``folder``/policy.json and its model, verifying the model's checksum first (a damaged or
        replaced file is refused, never run).  ``threads``: onnxruntime's intra-op threads (one decision of
        these small networks is fastest on one)."""
        import onnxruntime

        folder = Path(folder)
        spec = json.loads((folder / "policy.json").read_text())
        if spec.get("format") != "onnx":
            raise ValueError(
                f"{folder}: format {spec.get('format')!r}; torchrl_nav.deploy runs ONNX exports "
                "(a TorchScript export runs with torch.jit.load or libtorch)"
            )
        model = (folder / spec["model"]).read_bytes()
        digest = hashlib.sha256(model).hexdigest()
        if digest != spec["model_sha256"]:
            raise ValueError(f"{folder / spec['model']}: its checksum is not policy.json's (damaged or replaced)")
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        return cls(spec, onnxruntime.InferenceSession(model, options, providers=["CPUExecutionProvider"]))

    @property
    def task(self) -> str:
        return self.spec["task"]

    @property
    def control_period_s(self) -> float:
        return float(self.spec["control_period_s"])

    @property
    def discrete(self) -> bool:
        return self.action["kind"] == "discrete"

    def raw(self, observation) -> np.ndarray:
        """The model's output as it is (continuous: before clipping; discrete: one-hot), one row per
        observation when given a batch."""
        obs = np.asarray(observation, dtype=self.input_dtype)
        if obs.shape == self.input_shape:
            return self.session.run(None, {self.input_name: obs})[0]
        if obs.shape[1:] == self.input_shape:  # a batch: the graph takes one step, as a robot calls it
            return np.stack([self.session.run(None, {self.input_name: row})[0] for row in obs])
        raise ValueError(f"observation of shape {obs.shape}: expected {self.input_shape} or (n, *{self.input_shape})")

    def act(self, observation) -> np.ndarray:
        """The action the env would have executed: clipped to [low, high] (continuous), or the index into
        policy.json's action table (discrete)."""
        out = self.raw(observation)
        if self.discrete:
            return out.argmax(-1)
        return np.clip(out, self.action["low"], self.action["high"]).astype(np.float32)

    def continuous(self, action) -> np.ndarray:
        """A discrete index as the continuous action it stands for; a continuous action clipped."""
        if self.discrete:
            return np.asarray(self.action["table"], np.float64)[np.asarray(action, np.int64)]
        return np.clip(np.asarray(action, np.float64), self.action["low"], self.action["high"])

    def command(self, action) -> np.ndarray:
        """What ``action`` commands, in SI units: (v m/s, w rad/s) for a wheeled robot, (left, right) thrust
        in N for the drone, (dx m, dy m, d_angle rad) of the arm's end effector."""
        a, spec = self.continuous(action), self.action
        kind = spec.get("command")
        if kind == "unicycle":
            v = a[..., 0] if spec["reverse"] else (a[..., 0] + 1.0) / 2.0
            return np.stack([v * spec["max_linear"], a[..., 1] * spec["max_angular"]], -1)
        if kind == "thrusts":
            common = spec["hover_force_N"] * (1.0 + a[..., :1])
            return common + spec["diff_force_N"] * a[..., 1:] * np.asarray(spec["sides"])
        if kind == "end_effector_step":
            scale = np.asarray(spec["scale"])
            return a * scale
        raise ValueError(f"policy.json's action has no command mapping ({kind!r})")


def adapter_settings(policy: Policy, task: str) -> dict:
    """policy.json's settings for ``task``'s adapter, or one sentence on why this policy has none."""
    params = policy.spec.get("adapter", {})
    if params.get("task") != task:
        raise ValueError(
            f"a {task} adapter needs a {task} policy whose policy.json has adapter settings; this one is a "
            f"{policy.task} policy{' without them (its observation is not egocentric)' if policy.task == task else ''}"
        )
    return params
