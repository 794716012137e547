"""Every task as a single-env Gymnasium env over the same MJCF and task code.

``gymnasium.make("torchrl_nav/Drone2D-v0")`` gives a plain NumPy env (a
``MujocoTask`` with one simulation), so Stable-Baselines3 users can train on our
tasks and the peer benchmarks run the very same model and rules.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from torchrl_nav.envs.builder import make_task
from torchrl_nav.envs.task import MujocoTask


class TaskGymEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, task_name: str = "drone2d", action_mode: str = "continuous", nthread: int = 1, **params: Any):
        self.task: MujocoTask = make_task({"name": task_name, **params}, 1, 0, action_mode=action_mode, nthread=nthread)
        t = self.task
        if np.dtype(t.obs_dtype) == np.uint8:  # an image (C, H, W)
            self.observation_space = gym.spaces.Box(0, 255, t.observation_shape, np.uint8)
        else:
            self.observation_space = gym.spaces.Box(-np.inf, np.inf, (t.obs_dim,), np.float32)
        if action_mode == "discrete":
            self.action_space = gym.spaces.Discrete(len(t.action_set()))
        else:
            self.action_space = gym.spaces.Box(-1.0, 1.0, (t.action_dim,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.task.seed(seed)
        return self.task.reset()[0], {}

    def step(self, action):
        action = np.asarray(action)[None] if self.task.action_mode == "continuous" else np.asarray([action])
        r = self.task.step(action)
        info = {k: v[0] for k, v in r.info.items()}
        return r.obs[0], float(r.reward[0]), bool(r.terminated[0]), bool(r.truncated[0]), info
