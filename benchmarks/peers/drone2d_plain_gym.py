"""drone2d written the usual way, as peers for benchmarks/env_throughput.py.

Two envs over the same MJCF (envs_mjcf/drone2d.xml), the same action -> thrust
mapping as torchrl_nav's Drone2DTask, and a 9-value observation of the same
form, but none of its machinery (no batch, no per-env streams, no frame-by-frame
game scoring):

* ``PlainDrone2DEnv``: a Gymnasium env on one ``mujoco.MjModel``/``MjData``,
  stepped with ``mujoco.mj_step(model, data, nstep=5)``.
* ``TorchRLMujocoDrone2D``: a minimal subclass of TorchRL's own
  ``torchrl.envs.custom.mujoco.MujocoEnv`` (backend ``"mujoco"``, the C
  bindings, one env per process), for ``torchrl.envs.ParallelEnv``.

Rules shared by both: thrust per rotor = 4.905 (1 + a0) +- 4.905 * 0.075 * a1 N
(left +, right -); a balloon is drawn uniformly in [-6.81, 6.81]^2 m at reset;
reward = alive bonus - distance to the balloon; the episode terminates when the
drone is more than 34 m from the origin and is truncated after 240 steps.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

MJCF_PATH = Path(__file__).resolve().parents[2] / "envs_mjcf" / "drone2d.xml"
FRAME_SKIP = 5
HOVER = 4.905  # N per rotor: m g / 2 with m = 1 kg
DIFF = HOVER * 0.075  # N of differential thrust at |a1| = 1
CRASH_DISTANCE = 34.0  # m from the origin
MAX_STEPS = 240
HALF_EXTENT = 6.81  # balloons in [-6.81, 6.81]^2 m; also the obs scale
ALIVE, DIST_COST = 5.0 / 60.0, 5.0 / 60.0 / HALF_EXTENT  # per env step
GYM_ID = "peers/Drone2DPlain-v0"


def thrusts(a0, a1):
    """(left, right) thrust in N from actions in [-1, 1]."""
    common = HOVER * (1.0 + a0)
    return common + DIFF * a1, common - DIFF * a1


def observation(x, z, angle, vx, vz, omega, bx, bz, stack):
    """The 9 values: balloon offset in world and body frame, velocity, sin/cos pitch, pitch rate."""
    ox, oz = (bx - x) / HALF_EXTENT, (bz - z) / HALF_EXTENT
    s, c = stack.sin(angle), stack.cos(angle)
    return [ox, oz, ox * c + oz * s, -ox * s + oz * c, vx / 5.0, vz / 5.0, s, c, omega / 5.0]


class PlainDrone2DEnv(gym.Env):
    """One drone2d simulation on MjModel/MjData, as a Gymnasium env."""

    metadata = {"render_modes": []}

    def __init__(self, mjcf: str | Path = MJCF_PATH):
        self.model = mujoco.MjModel.from_xml_path(str(mjcf))
        self.data = mujoco.MjData(self.model)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (9,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.balloon = np.zeros(2)
        self.steps = 0

    def _obs(self) -> np.ndarray:
        q, v = self.data.qpos, self.data.qvel
        return np.array(
            observation(q[0], q[1], q[2], v[0], v[1], v[2], self.balloon[0], self.balloon[1], np), dtype=np.float32
        )

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)  # the drone at the origin, at rest
        self.balloon = self.np_random.uniform(-HALF_EXTENT, HALF_EXTENT, 2)
        self.data.mocap_pos[0, 0], self.data.mocap_pos[0, 2] = self.balloon
        self.steps = 0
        return self._obs(), {}

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        self.data.ctrl[:] = thrusts(a[0], a[1])
        mujoco.mj_step(self.model, self.data, nstep=FRAME_SKIP)
        self.steps += 1
        x, z = self.data.qpos[0], self.data.qpos[1]
        reward = ALIVE - DIST_COST * float(np.hypot(self.balloon[0] - x, self.balloon[1] - z))
        terminated = bool(np.hypot(x, z) > CRASH_DISTANCE)
        truncated = self.steps >= MAX_STEPS and not terminated
        return self._obs(), reward, terminated, truncated, {}


if GYM_ID not in gym.registry:
    gym.register(GYM_ID, entry_point=f"{__name__}:PlainDrone2DEnv")


# ---- TorchRL's MujocoEnv -------------------------------------------------------
# Imported lazily so that the Gymnasium peer (and its test) do not need torch.


def make_torchrl_mujoco_env(seed: int = 0):
    """One drone2d env as TorchRL's MujocoEnv with the C-bindings backend (a ParallelEnv worker factory)."""
    return _torchrl_mujoco_class()(backend="mujoco", seed=seed, frame_skip=FRAME_SKIP, max_episode_steps=MAX_STEPS)


_CLASS = None


def _torchrl_mujoco_class():
    global _CLASS
    if _CLASS is not None:
        return _CLASS
    import torch
    from torchrl.data import Bounded, Composite, Unbounded
    from torchrl.envs.custom.mujoco import MujocoEnv

    class TorchRLMujocoDrone2D(MujocoEnv):
        """drone2d as the minimal MujocoEnv subclass its docs describe: reward, done, obs, ctrl map."""

        XML_PATH = str(MJCF_PATH)
        FRAME_SKIP = FRAME_SKIP
        RESET_NOISE_SCALE = 0.0  # start at the origin, at rest, as the other envs do

        @classmethod
        def _patch_xml(cls, xml: str) -> str:
            return xml  # keep the model as it is (the default adds a floor, a camera and a light)

        def _make_specs(self) -> None:
            super()._make_specs()
            # the agent acts in [-1, 1]^2; _prepare_ctrl maps that to thrusts in N
            self.action_spec = Bounded(
                low=-1.0, high=1.0, shape=(self.num_envs, 2), dtype=self.dtype, device=self.device
            )

        def _make_obs_spec(self) -> Composite:
            return Composite(
                observation=Unbounded(shape=(self.num_envs, 9), dtype=self.dtype, device=self.device),
                shape=(self.num_envs,),
                device=self.device,
            )

        def _draw_balloon(self, n: int) -> torch.Tensor:
            return (torch.rand(n, 2, generator=self.rng, device=self.device) * 2.0 - 1.0) * HALF_EXTENT

        def _on_reset_all(self, tensordict=None) -> None:
            self.balloon = self._draw_balloon(self.num_envs)

        def _on_reset_mask(self, mask, tensordict=None) -> None:
            self.balloon = torch.where(mask.reshape(-1, 1), self._draw_balloon(self.num_envs), self.balloon)

        def _prepare_ctrl(self, action: torch.Tensor) -> torch.Tensor:
            a = action.clamp(-1.0, 1.0)
            left, right = thrusts(a[:, 0], a[:, 1])
            return torch.stack([left, right], dim=-1)

        def _make_obs(self, state) -> torch.Tensor:
            q, v = state["qpos"].to(self.dtype), state["qvel"].to(self.dtype)
            b = self.balloon.to(self.dtype)
            return torch.stack(
                observation(q[:, 0], q[:, 1], q[:, 2], v[:, 0], v[:, 1], v[:, 2], b[:, 0], b[:, 1], torch), dim=-1
            )

        def _compute_reward(self, state, action, next_state) -> torch.Tensor:
            q = next_state["qpos"].to(self.dtype)
            dist = torch.hypot(self.balloon[:, 0] - q[:, 0], self.balloon[:, 1] - q[:, 1])
            return (ALIVE - DIST_COST * dist).unsqueeze(-1)

        def _compute_done(self, state, next_state) -> torch.Tensor:
            q = next_state["qpos"]
            return (torch.hypot(q[:, 0], q[:, 1]) > CRASH_DISTANCE).unsqueeze(-1)

    _CLASS = TorchRLMujocoDrone2D
    return _CLASS


def make_torchrl_gymenv():
    """The fallback peer: torchrl.envs.GymEnv over PlainDrone2DEnv (a ParallelEnv worker factory)."""
    from torchrl.envs import GymEnv

    return GymEnv(GYM_ID)
