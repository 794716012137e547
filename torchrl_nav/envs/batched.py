"""BatchedMujocoEnv: a TorchRL EnvBase over a batched MuJoCo task.

batch_size = [num_envs].  One ``_step`` advances every simulation through the
task (physics and rays in C, task math vectorised in NumPy); ``_reset`` honours
the ``_reset`` mask and resets only the finished sims.  Every info value the
task reports appears under ``("info", ...)`` so loggers and the evaluator read
reward terms and events instead of recomputing them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, OneHot, Unbounded
from torchrl.envs import EnvBase

from torchrl_nav.envs.task import MujocoTask

_TORCH_DTYPES = {float: torch.float32, int: torch.int64, bool: torch.bool}
_NUMPY_DTYPES = {float: np.float32, int: np.int64, bool: np.bool_}


def _nest(flat: dict[str, Any]) -> dict:
    """{"reward/alive": x} -> {"reward": {"alive": x}}."""
    out: dict = {}
    for key, value in flat.items():
        *parents, leaf = key.split("/")
        node = out
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return out


class BatchedMujocoEnv(EnvBase):
    """N simulations of one task in one process, as one TorchRL env."""

    def __init__(self, task: MujocoTask, device: str | torch.device = "cpu"):
        super().__init__(device=device, batch_size=torch.Size([task.num_envs]))
        self.task = task
        n = task.num_envs
        self.observation_spec = Composite(observation=self._observation_leaf(task), shape=(n,), device=device)
        if task.has_expert:  # the expert's label of each state, beside the observation (imitation)
            self.observation_spec["expert_action"] = Bounded(
                low=-1.0, high=1.0, shape=(n, task.action_dim), dtype=torch.float32, device=device
            )
        if task.action_mode == "discrete":
            k = len(task.action_set())
            self.action_spec = OneHot(n=k, shape=(n, k), dtype=torch.long, device=device)
        else:
            self.action_spec = Bounded(
                low=-1.0, high=1.0, shape=(n, task.action_dim), dtype=torch.float32, device=device
            )
        reward = Unbounded(shape=(n, 1), dtype=torch.float32, device=device)
        self.full_done_spec = Composite(
            done=Categorical(2, shape=(n, 1), dtype=torch.bool, device=device),
            terminated=Categorical(2, shape=(n, 1), dtype=torch.bool, device=device),
            truncated=Categorical(2, shape=(n, 1), dtype=torch.bool, device=device),
            shape=(n,),
            device=device,
        )
        # info describes a transition, like the reward: it rides in the reward spec so it appears
        # under "next" only, and TorchRL's partial-reset merge does not touch it
        self._info_spec = self._make_info_spec()
        self.full_reward_spec = Composite(reward=reward, info=self._info_spec, shape=(n,), device=device)

    def _observation_leaf(self, task: MujocoTask):
        """A flat float32 vector (n, obs_dim) unless the task declares ``obs_shape`` (e.g. an image
        (C, H, W)) and ``obs_dtype``; uint8 observations are bounded to [0, 255]."""
        shape = (task.num_envs, *task.observation_shape)
        if np.dtype(task.obs_dtype) == np.uint8:
            return Bounded(low=0, high=255, shape=shape, dtype=torch.uint8, device=self.device)
        return Unbounded(shape=shape, dtype=torch.float32, device=self.device)

    def _make_info_spec(self) -> Composite:
        """One scalar per env for every info key the task declares, plus the core's own."""
        n = self.task.num_envs
        declared = {**self.task.info_keys, **MujocoTask.core_info_keys}
        keys = {k: _TORCH_DTYPES[kind] for k, kind in declared.items()}
        self._info_numpy_dtypes = {k: _NUMPY_DTYPES[kind] for k, kind in declared.items()}
        spec = Composite(shape=(n,), device=self.device)
        for key, dtype in keys.items():
            spec[tuple(key.split("/"))] = Unbounded(shape=(n,), dtype=dtype, device=self.device)
        return spec

    def _info_entries(self, info: dict[str, np.ndarray]) -> dict:
        # one copy per key in the spec's dtype (a task may hand out views of its own buffers);
        # per key this is cheaper than stacking the keys and slicing columns
        return _nest(
            {
                k: torch.from_numpy(np.array(info[k], dtype=dtype)).to(self.device)
                for k, dtype in self._info_numpy_dtypes.items()
            }
        )

    # ---- EnvBase ---------------------------------------------------------
    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        ids = None
        if tensordict is not None and "_reset" in tensordict.keys():
            ids = np.flatnonzero(tensordict["_reset"].reshape(-1).cpu().numpy())
        return TensorDict(self._reset_entries(ids), batch_size=self.batch_size, device=self.device)

    def _reset_entries(self, ids: np.ndarray | None) -> dict[str, torch.Tensor]:
        """Reset sims ``ids`` (all if None): the whole batch's observation and cleared done flags."""
        n = self.task.num_envs
        entries = {"observation": torch.as_tensor(self.task.reset(ids), device=self.device)}
        # fresh done flags (TorchRL may keep these tensors as the new root's): handing them over
        # is cheaper than letting TorchRL complete the missing keys
        entries.update(
            {k: torch.zeros((n, 1), dtype=torch.bool, device=self.device) for k in ("done", "terminated", "truncated")}
        )
        return self._with_expert(entries)

    def _with_expert(self, entries: dict) -> dict:
        if self.task.has_expert:
            entries["expert_action"] = torch.as_tensor(
                self.task.expert_action(), dtype=torch.float32, device=self.device
            )
        return entries

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict["action"]
        if self.task.action_mode == "discrete":
            action = action.argmax(-1)
        result = self.task.step(action.detach().cpu().numpy())
        terminated = torch.from_numpy(result.terminated).to(self.device).unsqueeze(-1)
        truncated = torch.from_numpy(result.truncated).to(self.device).unsqueeze(-1)
        reward = torch.from_numpy(np.asarray(result.reward, np.float32)).to(self.device).unsqueeze(-1)
        return TensorDict(
            self._with_expert(
                {
                    "observation": torch.as_tensor(result.obs, device=self.device),
                    "reward": reward,
                    "terminated": terminated,
                    "truncated": truncated,
                    "done": terminated | truncated,
                    "info": self._info_entries(result.info),
                }
            ),
            batch_size=self.batch_size,
            device=self.device,
        )

    def _step_proc_data(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        # _step hands over every reward, info and done leaf already in its spec's shape, so
        # TorchRL's per-key reshape and done completion (a spec lookup per info key, every step)
        # would find nothing to do; with run_type_checks on, TorchRL's checks run as usual
        if self.run_type_checks:
            return super()._step_proc_data(next_tensordict)
        return next_tensordict

    def _step_and_maybe_reset(self, tensordict: TensorDictBase) -> tuple[TensorDictBase, TensorDictBase]:
        """TorchRL's step and step_mdp, then the partial reset written for a batch.

        The result is what EnvBase's partial reset gives (the finished rows get the
        reset observation and cleared done flags, every other root entry of theirs is
        zeroed, the other rows keep theirs), without its TensorDict-wide ``where``:
        the task's reset already returns the whole batch's observation, so it is set
        as it is.  TransformedEnv and the other EnvBase paths keep using ``_reset``.
        """
        tensordict = self.step(tensordict)
        root = self._step_mdp(tensordict)
        if self._post_step_mdp_hooks is not None:
            tensordict, root = self._post_step_mdp_hooks(tensordict, root)
        done = root.get("done")
        if not done.any():
            return tensordict, root
        rows = done.reshape(-1)
        fresh = self._reset_entries(np.flatnonzero(rows.cpu().numpy()))
        for key in root.keys(True, True):
            if key not in fresh:
                value = root.get(key)
                root.set(key, value.masked_fill(rows.reshape(-1, *([1] * (value.ndim - 1))), 0))
        for key, value in fresh.items():
            root.set(key, value)
        return tensordict, root

    def _set_seed(self, seed: int | None) -> None:
        self.task.seed(0 if seed is None else int(seed))
