"""The NumPy-level batched task core shared by the TorchRL and Gymnasium envs.

A task is N MuJoCo simulations in one ``mujoco.batch.Batch`` plus vectorised
NumPy for observations, rewards and termination.  ``MujocoTask`` owns what every
task needs (model loading, the batch, per-env random streams, masked resets,
time limits, episode statistics, divergence recovery); a subclass fills in the
hooks ``_reset_sims``, ``_simulate`` and ``_observe``.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import mujoco.batch
import numpy as np
import torch

from torchrl_nav.envs.snapshot import load_runtime_state, runtime_state
from torchrl_nav.envs.streams import EnvStreams
from torchrl_nav.envs.task_kernels import clip_actions, diverged_rows
from torchrl_nav.errors import ConfigError
from torchrl_nav.numerics import NumericalFault
from torchrl_nav.paths import MJCF_DIR
from torchrl_nav.schema import dataclass_keys


def load_mjcf(path: str | Path, key: str = "env.mjcf") -> mujoco.MjModel:
    """Compile an MJCF file, with a one-sentence error for a missing or malformed file."""
    path = Path(path)
    if not path.is_absolute() and not path.exists():
        path = MJCF_DIR / path
    if not path.is_file():
        raise ConfigError(key, str(path), "expected an existing MJCF .xml file (the models ship in envs_mjcf/)")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:  # mujoco reports parse and compile errors as ValueError
        first_line = str(err).strip().splitlines()[0] if str(err).strip() else "unknown error"
        raise ConfigError(key, str(path), f"the file must be valid MJCF, MuJoCo said: {first_line}") from None


@dataclass
class StepResult:
    obs: np.ndarray  # (n, obs_dim) float32
    reward: np.ndarray  # (n,) float64
    terminated: np.ndarray  # (n,) bool
    truncated: np.ndarray  # (n,) bool
    info: dict[str, np.ndarray]  # name -> (n,) array; "a/b" names nest as ("info", "a", "b")


class MujocoTask:
    """N simulations of one task, stepped together.

    Subclasses set ``obs_dim``, ``action_dim``, ``discrete_actions`` (an
    ``(K, action_dim)`` array of continuous actions, or ``None``),
    ``info_keys`` (with their types) and implement the hooks.  Actions reaching ``step`` are
    ``(n, action_dim)`` floats in [-1, 1], or ``(n,)`` indices into
    ``discrete_actions`` when ``action_mode == "discrete"``.
    """

    name = "task"
    params_cls: type = object  # the task's parameter dataclass (the env config's keys, their types and limits)
    p: Any  # this task's instance of params_cls
    obs_dim: int
    obs_shape: tuple[int, ...] | None = None  # one sim's observation when it is not (obs_dim,): an image (C, H, W)
    obs_dtype: type = np.float32  # np.uint8 for camera images
    action_dim: int
    discrete_actions: np.ndarray | None = None
    info_keys: dict[str, type] = {}  # name -> float | int | bool, reported by every step
    core_info_keys = {"sim_reset": bool, "episode_return": float, "episode_length": int}
    max_steps: int
    frame_skip: int = 1  # physics substeps per env step
    forward_on_reset = True  # False when observations read only qpos/qvel (saves a C call per reset)
    # True: a reset puts a sim in the state row MuJoCo's own reset gave it at the first full reset,
    # so partial resets copy that row instead of calling Batch.reset (a thread-pool dispatch that
    # cost ~0.1-0.2 ms a step with a few sims to reset); False where per-episode model edits could
    # change what mj_resetData writes (qpos0, mocap body poses, eq_active0)
    static_reset_state = True
    stage_params: tuple[str, ...] = ()  # parameters a curriculum may change between episodes
    # parameters that change what the observation means (not its size): a policy is played only with its own
    observation_params: tuple[str, ...] = ()
    has_expert = False  # True: ``expert_action()`` labels every state (imitation learning reads it)

    def __init__(
        self,
        model: mujoco.MjModel,
        num_envs: int,
        seed: int = 0,
        nthread: int = 0,
        env_offset: int = 0,
        action_mode: str = "continuous",
        env_ids: np.ndarray | None = None,
    ):
        if int(num_envs) < 1:
            raise ConfigError("env.num_envs", num_envs, "it must be an integer >= 1")
        if action_mode not in ("continuous", "discrete"):
            raise ConfigError("env.action_mode", action_mode, "choose continuous or discrete")
        if action_mode == "discrete" and self.discrete_actions is None:
            raise ConfigError("env.action_mode", action_mode, f"task {self.name} has no discrete action set")
        self.model = model
        self.num_envs = int(num_envs)
        self.action_mode = action_mode
        self.batch = mujoco.batch.Batch(model, nsim=self.num_envs, nthread=int(nthread))
        self.qpos = self.batch.bind("qpos")
        self.qvel = self.batch.bind("qvel")
        self.ctrl = self.batch.bind("ctrl")
        self.sim_time = self.batch.bind("time")
        self._sim_errors = np.zeros(self.num_envs, bool)
        self._rollout_buffers: dict[str, np.ndarray] = {}
        self.env_offset = env_offset
        self.env_ids = env_ids  # the streams' global env ids (default: env_offset + row)
        self.streams = EnvStreams(seed, self.num_envs, env_offset, env_ids)
        self.steps = np.zeros(self.num_envs, np.int64)
        self.episodes = np.zeros(self.num_envs, np.int64)  # episodes started per env (keys per-episode draws)
        self.episode_return = np.zeros(self.num_envs)
        self.sim_resets = 0
        self._all = np.arange(self.num_envs)
        self._reset_rows: np.ndarray | None = None  # each sim's state row right after MuJoCo's reset

    # ---- hooks -----------------------------------------------------------
    def _reset_sims(self, ids: np.ndarray) -> None:
        """Write a fresh episode's state for sims ``ids`` (after a MuJoCo reset)."""
        raise NotImplementedError

    def _simulate(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
        """Apply ``action`` and advance physics; return (reward, terminated, info)."""
        raise NotImplementedError

    def _observe(self) -> np.ndarray:
        raise NotImplementedError

    def policy_features(self):
        """A torch module the policy's networks apply to the observation first (observation -> wider
        features), or None. The observation itself is unchanged (planners and deployment read it as it is)."""
        return None

    def expert_action(self) -> np.ndarray:
        """(n, action_dim) continuous actions in [-1, 1]: what the task's expert would do in each
        sim's current state (tasks with ``has_expert``)."""
        raise NotImplementedError(f"task {self.name} has no expert")

    # ---- core ------------------------------------------------------------
    def set_params(self, updates: dict) -> None:
        """Change episode-level parameters (``stage_params``); each sim picks them up at its next reset. Each
        value is checked by the same declaration as the env config's key, then ``check_params`` checks the
        relations between them."""
        declared = dataclass_keys(type(self.p))
        for key, value in updates.items():
            if key not in self.stage_params:
                raise ConfigError(
                    f"env.{key}",
                    value,
                    f"a curriculum may change {', '.join(self.stage_params) or 'nothing'} of {self.name}",
                )
            declared[key].check(f"env.{key}", value)
        for key, value in updates.items():
            setattr(self.p, key, copy.deepcopy(value))
        self.check_params(self.p)

    def check_params(self, p) -> None:
        """What the declared field types and ``limits`` (checked before a task is built, and by ``set_params``)
        cannot say (relations between fields, files, derived
        settings): raise ``ConfigError`` naming the key.  Tasks call it while they are built, and
        ``set_params`` calls it again after a curriculum stage changes parameters."""

    def seed(self, seed: int) -> None:
        self.streams = EnvStreams(seed, self.num_envs, self.env_offset, self.env_ids)
        self.episodes[:] = 0

    def reset(self, ids: np.ndarray | None = None) -> np.ndarray:
        """Reset sims ``ids`` (all if None) and return the whole batch's observation."""
        ids = self._all if ids is None else np.asarray(ids, np.int64)
        if len(ids):
            self._reset_state_rows(ids)
            self.steps[ids] = 0
            self.episodes[ids] += 1
            self.episode_return[ids] = 0.0
            self._reset_sims(ids)
            if self.forward_on_reset:
                self.batch.forward(ids=ids)
        return self._observe_after_reset(ids)

    def _reset_state_rows(self, ids: np.ndarray) -> None:
        """MuJoCo's reset of sims ``ids`` (no stages computed: the task writes the episode's state next)."""
        if self._reset_rows is not None and len(ids) < self.num_envs:
            self.batch.state[ids] = self._reset_rows[ids]
            return
        self.batch.reset(ids=ids, stage=mujoco.mjtStage.mjSTAGE_NONE.value)
        if self.static_reset_state and len(ids) == self.num_envs:
            self._reset_rows = self.batch.state.copy()

    @property
    def observation_shape(self) -> tuple[int, ...]:
        """One sim's observation: (obs_dim,), or the ``obs_shape`` a task declares (an image: C, H, W)."""
        return tuple(self.obs_shape) if self.obs_shape is not None else (self.obs_dim,)

    def _observe_after_reset(self, ids: np.ndarray) -> np.ndarray:
        """The batch's observation after resetting ``ids`` (tasks may recompute just those rows)."""
        return self._observe()

    def to_action(self, action: np.ndarray) -> np.ndarray:
        """Continuous (n, action_dim) action in [-1, 1] from either action mode; a wrong shape,
        a NaN or an out-of-set index stops with one sentence."""
        action = np.asarray(action)
        if self.action_mode == "discrete":
            table = self.action_set()
            k = len(table)
            if action.shape != (self.num_envs,) or not ((action >= 0) & (action < k)).all():
                raise ValueError(
                    f"{self.name}: discrete actions must be {self.num_envs} integers in [0, {k}), "
                    f"got shape {action.shape}"
                )
            return table[action.astype(np.int64)]
        if action.shape != (self.num_envs, self.action_dim):
            raise ValueError(
                f"{self.name}: actions must have shape ({self.num_envs}, {self.action_dim}) "
                f"(num_envs, action_dim), got {action.shape}"
            )
        clipped = np.empty((self.num_envs, self.action_dim))
        if clip_actions(action, clipped) >= 0:
            rows = np.flatnonzero(~np.isfinite(action).all(axis=1))
            raise ValueError(
                f"{self.name}: actions must be finite numbers in [-1, 1]; env rows {rows[:5].tolist()} hold NaN or inf"
            )
        return clipped

    def step(self, action: np.ndarray) -> StepResult:
        reward, terminated, info = self._simulate(self.to_action(action))
        diverged = self._diverged()
        self.steps += 1
        truncated = (self.steps >= self.max_steps) & ~terminated
        if diverged.any():
            # a blown-up sim ends its episode alone; the others are untouched
            self.sim_resets += int(diverged.sum())
            reward = np.where(diverged, 0.0, reward)
            terminated = terminated & ~diverged
            truncated = truncated | diverged
        self.episode_return += reward
        info["sim_reset"] = diverged
        info["episode_return"] = self.episode_return.copy()
        info["episode_length"] = self.steps.copy()
        obs = self._observe()
        if diverged.any():
            obs[diverged] = 0.0
        bad = ~np.isfinite(obs).all(axis=1)
        if bad.any():  # a task bug, not a blown-up sim (those are reset above): stop before a policy sees it
            raise NumericalFault(
                f"the observation of {self.name} env rows {np.flatnonzero(bad)[:5].tolist()} holds a NaN or inf"
            )
        return StepResult(obs.astype(np.float32, copy=False), reward, terminated, truncated, info)

    def _diverged(self) -> np.ndarray:
        """Sims that blew up during this step.

        MuJoCo resets an unstable sim by itself (warning "simulation is
        unstable") and carries on from the initial state; its clock then lags
        the clock the step count implies, which is how we notice it.
        """
        bad = np.empty(self.num_envs, bool)
        dt = float(self.model.opt.timestep)
        diverged_rows(
            self.steps, self.sim_time, self.qpos, self.qvel, self._sim_errors, self.frame_skip, dt, 0.5 * dt, bad
        )
        return bad

    def physics_step(self, nstep: int) -> None:
        """Advance all sims ``nstep`` substeps in one C call (a failing sim is flagged, not raised)."""
        try:
            self.batch.step(nstep=nstep)
        except mujoco.batch.SimulationError as err:
            self._sim_errors[np.asarray(err.ids, np.int64)] = True

    def physics_rollout(self, nstep: int, field: str = "qpos") -> np.ndarray:
        """Advance all sims ``nstep`` substeps in one C call; return ``field`` after each, (n, nstep, ...)."""
        buf = self._rollout_buffers.get(field)
        if buf is None or buf.shape[1] != nstep:
            buf = self._rollout_buffers[field] = np.zeros((self.num_envs, nstep, *self.batch.bind(field).shape[1:]))
        try:
            self.batch.rollout(nstep, record=(field,), out={field: buf})
        except mujoco.batch.SimulationError as err:
            self._sim_errors[np.asarray(err.ids, np.int64)] = True
        return buf

    def discrete_as_continuous(self, trained=None) -> np.ndarray:
        """(K, action_dim): the continuous actions of this task that do what each discrete action of a
        task with parameters ``trained`` (default: this task's) does, so a discrete-action agent can
        play in a continuous-action batch, e.g. a tournament."""
        return self.action_set()

    def action_set(self) -> np.ndarray:
        """(K, action_dim): the continuous action each discrete action index stands for."""
        if self.discrete_actions is None:
            raise ConfigError("env.action_mode", "discrete", f"task {self.name} has no discrete action set")
        return self.discrete_actions

    # ---- what an exported policy's policy.json says (launch/export.py) ----------------------------
    def policy_interface(self) -> dict:
        """The observation one sim gives and what an action does, for a robot computer without this code:
        shape and dtype, the named fields in order (``observation_fields``), the action's bounds (or, in
        discrete mode, the continuous action each index stands for), what it commands (``command_layout``),
        the control period, and the settings ``torchrl_nav.deploy``'s adapter for this task reads."""
        discrete = self.action_mode == "discrete"
        action: dict = {
            "kind": "discrete" if discrete else "continuous",
            "dim": self.action_dim,
            "low": -1.0,
            "high": 1.0,
            "clip": "the env clips every action to [low, high] before it acts",
            **self.command_layout(),
        }
        if discrete:
            action["table"] = self.action_set().tolist()
            action["index"] = "the model outputs a one-hot vector; its argmax indexes the table's rows"
        return {
            "observation": {
                "shape": list(self.observation_shape),
                "dtype": np.dtype(self.obs_dtype).name,
                "fields": self.observation_fields(),
                "camera": self.camera_input(),
            },
            "action": action,
            "control_period_s": self.frame_skip * float(self.model.opt.timestep),
            "adapter": self.adapter_params(),
        }

    def observation_fields(self) -> list[dict]:
        """One sim's observation as named fields in order: name, size, unit and the scaling applied."""
        return [{"name": "observation", "size": self.obs_dim}]

    def command_layout(self) -> dict:
        """What a continuous action in [-1, 1] commands (keys merged into policy.json's action)."""
        return {}

    def camera_input(self) -> dict | None:
        """For an image task: the camera frame an exported model takes instead of the observation (shape,
        whether it is turned to gray, the luma weights); tasks with ``camera_frames()`` say it."""
        return None

    def adapter_params(self) -> dict:
        """The settings torchrl_nav.deploy's adapter for this task needs (empty: no adapter)."""
        return {}

    # ---- evaluation ------------------------------------------------------
    eval_params: dict = {}  # parameter overrides for evaluation episodes (e.g. drone2d's 100-s game)
    fixed_case: str = ""  # what makes every episode the same case (a text maze, a CSV path), or "" when they vary
    headline_metric = "return"  # the eval metric the learning curve and the progress bar show

    def episode_metrics(self, info: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Per-episode values from the info of each episode's last step."""
        out = {"return": info["episode_return"], "length": info["episode_length"]}
        if "success" in info:
            out["success"] = info["success"].astype(np.float64)
        return out

    def log_scene(self, recorder, rows: np.ndarray, agents: list[str] | None = None) -> None:
        """Log the current scene of sims ``rows`` to a Rerun scene recorder (tasks override)."""

    @classmethod
    def scene_blueprint(cls):
        """The Rerun blueprint (views and layout) of this task's scene, or None."""
        return None

    # ---- checkpointing ---------------------------------------------------
    def state_dict(self) -> dict:
        """The random streams and every runtime array (``snapshot.runtime_state``): a resumed run
        continues each episode in flight from the same physics and task state."""
        return {
            "streams": self.streams.state_dict(),
            "sim_resets": self.sim_resets,
            "episodes": torch.from_numpy(self.episodes.copy()),
            "runtime": runtime_state(self),
        }

    def load_state_dict(self, state: dict) -> None:
        self.streams.load_state_dict(state["streams"])
        self.sim_resets = int(state["sim_resets"])
        self.episodes[:] = torch.as_tensor(state["episodes"]).numpy()
        if "runtime" in state:  # checkpoints before 2026-12-18 hold none: their episodes restart
            load_runtime_state(self, state["runtime"])
