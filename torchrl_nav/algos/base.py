"""What every algorithm gives the training loop: policies, an update step, checkpoint parts.

An algorithm builds its networks from the env's specs and never imports a task.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import LossModule, SoftUpdate

from torchrl_nav.algos.multistep import NStep
from torchrl_nav.models.mlp import ACTIVATIONS
from torchrl_nav.numerics import checked_backward
from torchrl_nav.schema import Bool, Choice, Float, Int, Key, List, Str


def scaled_reward(batch: TensorDictBase, scale: float) -> TensorDictBase:
    """A shallow copy whose ("next", "reward") is multiplied by ``scale`` (logged returns stay raw)."""
    if scale == 1.0:
        return batch
    batch = batch.copy()
    batch["next"] = batch["next"].copy()
    batch["next", "reward"] = batch["next", "reward"] * scale
    return batch


def adam(groups: list[tuple[Any, float]], fused: bool = False) -> torch.optim.Adam:
    """One Adam with a learning rate per parameter group.  ``fused`` (one kernel over all parameters; the
    off-policy agents, whose many small updates it speeds up): on CPU torch's default steps tensor by tensor,
    3.7x slower for these small networks (0.88 against 0.24 ms a step); PPO's few large minibatches keep it."""
    return torch.optim.Adam([{"params": list(p), "lr": lr} for p, lr in groups], fused=fused)


# the algo.* keys every algorithm reads; each agent class adds its own in ``config_keys``
COMMON_KEYS: dict[str, Key] = {
    "name": Str(),
    "total_frames": Int(ge=1),
    "frames_per_batch": Int(ge=1),
    "grad_clip": Float(gt=0, nullable=True, doc="no clipping"),
    "hidden": List(Int(ge=1)),
    "activation": Choice(*ACTIVATIONS),
}
RETURN_KEYS: dict[str, Key] = {"gamma": Float(ge=0, le=1), "reward_scale": Float(gt=0)}
REPLAY_KEYS: dict[str, Key] = {  # the replay buffer and update schedule (OffPolicyAgent, imitation)
    "buffer_size": Int(ge=1),
    "batch_size": Int(ge=1),
    "utd_ratio": Float(gt=0),
}
OFF_POLICY_KEYS: dict[str, Key] = {
    **COMMON_KEYS,
    **RETURN_KEYS,
    **REPLAY_KEYS,
    "warmup_frames": Int(ge=0),
    "n_step": Int(ge=1),
    "tau": Float(gt=0, le=1),
    "compile": Bool(),  # torch.compile the loss forward and backward
}


class Agent:
    """Base of the algorithms: ``policy`` explores (collectors run it), ``eval_policy`` is
    deterministic, ``update(batch)`` learns from one collected batch and returns scalar losses."""

    name = "agent"
    on_policy = True
    config_keys: dict[str, Key] = COMMON_KEYS  # every algo.* key it reads, with its type and range
    policy: TensorDictModuleBase
    eval_policy: TensorDictModuleBase

    def update(self, batch: TensorDictBase) -> dict[str, float]:
        raise NotImplementedError

    def components(self) -> dict[str, Any]:
        """Objects with state_dict/load_state_dict that a checkpoint must hold."""
        raise NotImplementedError


class ReplayBufferState:
    """A replay buffer as a checkpoint component that saves only its filled rows.

    The storage is preallocated to capacity, so its own state_dict would write the
    whole capacity (168 MB for a 1M-frame drone2d buffer holding 30k frames).  The
    rows are saved oldest first and re-inserted with ``extend``, which keeps the
    buffer's first-in-first-out eviction order.
    """

    def __init__(self, buffer: TensorDictReplayBuffer):
        self.buffer = buffer

    def state_dict(self) -> dict:
        n = len(self.buffer)
        if not n:
            return {"rows": {}, "count": 0}
        capacity = self.buffer.storage.max_size
        start = self.buffer.write_count % capacity if self.buffer.write_count > capacity else 0
        order = torch.cat([torch.arange(start, n), torch.arange(0, start)])
        rows = self.buffer.storage[order].exclude("index", "_weight")
        return {"rows": rows.flatten_keys("/").to_dict(), "count": n}

    def load_state_dict(self, state: dict) -> None:
        self.buffer.empty()
        if state["count"]:
            rows = TensorDict(dict(state["rows"]), batch_size=[int(state["count"])])
            self.buffer.extend(rows.unflatten_keys("/"))


SAMPLE_ROWS = 16384  # replay rows per draw of the sampler (about 3 MB of drone2d rows)


def total_loss(loss_td: TensorDictBase) -> torch.Tensor:
    return sum(v for k, v in loss_td.items() if k.startswith("loss"))


class OffPolicyAgent(Agent):
    """Replay buffer, warm-up, updates-to-data ratio, n-step returns and target networks, shared by
    SAC, DQN and DDPG.

    TorchRL's losses detach the critic inside the actor loss, so one optimiser over the
    summed loss terms (with one learning rate per parameter group) is exact.
    """

    on_policy = False
    has_targets = True  # soft-updated target networks (tau); CrossQ has none

    def __init__(self, cfg, loss: LossModule, optimizer: torch.optim.Optimizer, exploration=None):
        self.cfg = cfg
        self.loss = loss
        self.optimizer = optimizer
        self.exploration = exploration
        self.target_updater = SoftUpdate(loss, tau=cfg.tau) if self.has_targets else None
        self.buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(int(cfg.buffer_size)))
        self.frames_seen = 0
        self.n_step = NStep(cfg.gamma, cfg.get("n_step", 1))
        # one graph for the loss and (through AOTAutograd) its backward, shapes fixed by batch_size
        self.loss_terms = torch.compile(self._loss_terms, dynamic=False) if cfg.get("compile") else self._loss_terms

    def update(self, batch: TensorDictBase) -> dict[str, float]:
        flat = self.n_step(batch).reshape(-1)
        self.buffer.extend(flat)
        self.frames_seen += flat.numel()
        if self.exploration is not None:
            self.exploration.step(flat.numel())
        # warm-up counts the (checkpointed) replay buffer: frames_seen restarts at 0 on resume,
        # which used to repeat the whole warm-up without updates
        if len(self.buffer) < self.cfg.warmup_frames:
            return {}
        n_updates = max(1, round(flat.numel() * self.cfg.utd_ratio))
        terms = [self.gradient_step(sample) for sample in self.samples(n_updates)]
        # one read of the loss terms per batch, not one per update and key
        return {k: float(torch.stack([t[k] for t in terms]).double().mean()) for k in terms[0]}

    def samples(self, n_updates: int) -> Iterator[TensorDictBase]:
        """``n_updates`` replay samples of ``batch_size`` rows (rewards scaled), drawn up to SAMPLE_ROWS rows
        at a time: the sampler, its indexing of every key and the reward scaling run once per draw, not
        once per update (1.3 of 8 ms per SAC update), and uniform draws with replacement split into
        batches are the same distribution as one draw per batch."""
        size = int(self.cfg.batch_size)
        per_draw = max(1, SAMPLE_ROWS // size)
        for start in range(0, n_updates, per_draw):
            k = min(per_draw, n_updates - start)
            yield from scaled_reward(self.buffer.sample(k * size), self.cfg.reward_scale).split(size)

    def gradient_step(
        self, sample: TensorDictBase, clock: Callable[[str], None] = lambda phase: None
    ) -> dict[str, torch.Tensor]:
        """One gradient update on a replay sample; returns the loss terms it logs (detached scalars).
        ``clock(phase)`` is called at the end of each phase (benchmarks/learner_cost.py times them)."""
        clock("replay sample")
        loss, terms = self.loss_terms(sample)
        clock("loss forward")
        checked_backward(self.optimizer, loss, self.loss.parameters(), self.cfg.grad_clip, f"the {self.name} loss")
        clock("backward")
        self.optimizer.step()
        clock("optimizer step")
        if self.target_updater is not None:
            self.target_updater.step()
            clock("target update")
        return terms

    def _loss_terms(self, sample: TensorDictBase) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """(the summed loss, the terms it logs, detached)."""
        loss_td = self.loss(sample)
        logged = {k: v.detach().mean() for k, v in loss_td.items() if k.startswith("loss") or k in ("alpha", "entropy")}
        return total_loss(loss_td), logged

    def components(self) -> dict[str, Any]:
        parts = {"loss": self.loss, "optimizer": self.optimizer, "replay_buffer": ReplayBufferState(self.buffer)}
        if self.exploration is not None:
            parts["exploration"] = self.exploration
        return parts
