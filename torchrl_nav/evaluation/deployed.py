"""An exported policy driven in its env the way a robot would drive it: torchrl_nav.deploy's adapter builds
each observation from the sim's sensors (the raw scan, odometry, the goal or target, tracked people), never
from the task's observation vector, and onnxruntime decides.  ``evaluate`` scores it as any policy, so its
success can be set beside the TorchRL actor's on the same cases."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from torchrl_nav.deploy import ADAPTERS, Policy
from torchrl_nav.errors import ConfigError


class DeployedPolicy(TensorDictModuleBase):
    def __init__(self, folder: str | Path, env):
        super().__init__()
        self.policy = Policy.load(folder)
        if self.policy.task not in ADAPTERS:
            raise ConfigError("policy", str(folder), f"a deploy adapter exists for {', '.join(ADAPTERS)}")
        self.task = env.task
        # one adapter per sim: an adapter may remember the last step (maze's change of velocity)
        self.adapters = [ADAPTERS[self.policy.task](self.policy) for _ in range(self.task.num_envs)]
        self.in_keys, self.out_keys = ["observation"], ["action"]

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        sensors = self.task.robot_sensors()
        rows = []
        for i, (adapter, sensed) in enumerate(zip(self.adapters, sensors, strict=True)):
            if self.task.steps[i] == 0 and hasattr(adapter, "reset"):
                adapter.reset()
            rows.append(adapter.observation(**sensed))
        action = self.policy.act(np.stack(rows))
        if self.policy.discrete:  # the env takes the one-hot vector the TorchRL actor writes
            action = np.eye(len(self.policy.action["table"]), dtype=np.int64)[action]
        td.set("action", torch.as_tensor(action))
        return td
