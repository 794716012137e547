"""Curricula: stages of env parameters, gates that decide when to move on, and their delivery.

Three parts, one job each:

* ``Curriculum`` (trainer side) holds the stages and the gates, watches finished training
  episodes and decides the stage.  A gate opens when every condition it names holds over the
  last ``window`` episodes of the stage: the paper's stability test
  (|mean of the last N returns - mean of the N before| < eps and std of the last N < delta),
  a success-rate threshold, and a minimum of frames in the stage; ``max_frames`` is a budget
  after which the stage advances anyway.  Optionally the curriculum steps back one stage when
  the success rate over the window falls below ``regress_below``.  It is a checkpoint
  component, so ``resume=`` continues in the same stage with the same history.
* ``StageBroadcast`` is a tiny module appended to the collector's policy: its buffer holds the
  stage and it writes it into every step's TensorDict (key ``curriculum_stage``).  Being part
  of the policy, the stage travels with the policy weights, so it reaches every env copy the
  way weights do: the same module in one process, the weight sync of multi-process and Ray
  collectors elsewhere.  No shared memory or side channel to keep in step.
* ``CurriculumTransform`` (env side, one per env copy) reads that key as each step comes in and,
  when the stage changes, hands the stage's parameters to the task, which applies them at each
  simulation's next reset.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import cast

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.envs import Transform

from torchrl_nav.errors import ConfigError

STAGE_KEY = "curriculum_stage"
GATE_KEYS = ("eps", "delta", "success", "min_frames", "max_frames")


@dataclass
class Gate:
    """When to leave a stage; a condition left as None is not checked."""

    eps: float | None = None  # stability: |mean(last N) - mean(N before)| < eps
    delta: float | None = None  # stability: std(last N) < delta
    success: float | None = None  # success rate over the last N episodes >= success
    min_frames: int = 0  # frames spent in the stage before any test counts
    max_frames: int | None = None  # frame budget: advance anyway after this many frames

    def opens(self, returns: np.ndarray, successes: np.ndarray, frames: int, window: int) -> bool:
        if self.max_frames is not None and frames >= self.max_frames:
            return True
        if frames < self.min_frames:
            return False
        stable_needed = self.eps is not None or self.delta is not None
        if stable_needed and len(returns) < 2 * window:
            return False
        if self.success is not None and len(successes) < window:
            return False
        last, before = returns[-window:], returns[-2 * window : -window]
        if self.eps is not None and not abs(last.mean() - before.mean()) < self.eps:
            return False
        if self.delta is not None and not last.std() < self.delta:
            return False
        if self.success is not None and not successes[-window:].mean() >= self.success:
            return False
        return stable_needed or self.success is not None


class Curriculum:
    """The stage, its episode history and the switches so far (trainer side)."""

    def __init__(self, stages: list[dict], gates: list[Gate], window: int, regress_below: float | None = None):
        self.stages, self.gates, self.window, self.regress_below = stages, gates, int(window), regress_below
        self.stage = 0
        self.frames_in_stage = 0
        self.returns: list[float] = []
        self.successes: list[float] = []
        self.switches: list[dict] = []  # {"stage", "frames", "time"} for each change

    @property
    def final(self) -> bool:
        return self.stage == len(self.stages) - 1

    def observe(self, batch, total_frames: int) -> bool:
        """Add a training batch's finished episodes; return True if the stage changed."""
        self.frames_in_stage += batch.numel()
        done = batch["next", "done"].reshape(-1)
        info = batch["next", "info"]
        if done.any():
            self.returns += info["episode_return"].reshape(-1)[done].tolist()
            if "success" in info.keys():
                self.successes += info["success"].reshape(-1)[done].float().tolist()
            keep = 2 * self.window  # all the gates look at
            self.returns, self.successes = self.returns[-keep:], self.successes[-keep:]
        target = self.stage
        succ = np.asarray(self.successes)
        if not self.final and self.gates[self.stage].opens(
            np.asarray(self.returns), succ, self.frames_in_stage, self.window
        ):
            target = self.stage + 1
        elif (
            self.regress_below is not None
            and self.stage > 0
            and len(succ) >= self.window
            and succ[-self.window :].mean() < self.regress_below
        ):
            target = self.stage - 1
        if target == self.stage:
            return False
        self.stage = target
        self.frames_in_stage = 0
        self.returns, self.successes = [], []
        self.switches.append({"stage": target, "frames": int(total_frames), "time": time.time()})
        return True

    def state_dict(self) -> dict:
        return {
            "stage": self.stage,
            "frames_in_stage": self.frames_in_stage,
            "returns": torch.tensor(self.returns, dtype=torch.float64),
            "successes": torch.tensor(self.successes, dtype=torch.float64),
            "switch_stage": torch.tensor([s["stage"] for s in self.switches], dtype=torch.int64),
            "switch_frames": torch.tensor([s["frames"] for s in self.switches], dtype=torch.int64),
            "switch_time": torch.tensor([s["time"] for s in self.switches], dtype=torch.float64),
        }

    def load_state_dict(self, state: dict) -> None:
        self.stage, self.frames_in_stage = int(state["stage"]), int(state["frames_in_stage"])
        self.returns = torch.as_tensor(state["returns"]).tolist()
        self.successes = torch.as_tensor(state["successes"]).tolist()
        self.switches = [
            {"stage": int(s), "frames": int(f), "time": float(t)}
            for s, f, t in zip(state["switch_stage"], state["switch_frames"], state["switch_time"], strict=True)
        ]


class _StageValue(nn.Module):
    stage: torch.Tensor  # a buffer: it rides in the policy's state and weight sync

    def __init__(self):
        super().__init__()
        self.register_buffer("stage", torch.zeros((), dtype=torch.int64))

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return self.stage.expand(*observation.shape[:-1], 1).clone()


class StageBroadcast(TensorDictModule):
    """Writes the current stage into every step's TensorDict; append it to the collector's policy."""

    def __init__(self, stage: int = 0):
        super().__init__(_StageValue(), in_keys=["observation"], out_keys=[STAGE_KEY])
        self.set(stage)

    def set(self, stage: int) -> None:
        cast(_StageValue, self.module).stage.fill_(int(stage))


class CurriculumTransform(Transform):
    """Applies the stage the policy carries to the task of the env it wraps (env side).

    ``stages`` are dicts of task parameters; the task's ``set_params`` applies them at each
    simulation's next reset.  ``stage`` is where a fresh env copy starts (a resumed run passes
    the restored stage, so even the first episodes are drawn in it).
    """

    def __init__(self, stages: list[dict], stage: int = 0):
        super().__init__(in_keys=[], out_keys=[])
        self.stages = stages
        self.applied: int | None = None
        self._initial = int(stage)

    def _task(self):
        return self.parent.base_env.task

    def apply(self, stage: int) -> None:
        if stage != self.applied:
            self._task().set_params(self.stages[stage])
            self.applied = stage

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return tensordict_reset

    def _reset_env_preprocess(self, tensordict):
        if self.applied is None:  # the very first reset of this env copy
            self.apply(self._initial)
        return tensordict

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        stage = tensordict.get(STAGE_KEY, None)
        if stage is not None:
            self.apply(int(stage.reshape(-1)[0]))
        return tensordict


def parse_curriculum(cfg, task_keys: set[str]) -> tuple[list[dict], list[Gate], int, float | None]:
    """Stages, gates, window and regression threshold from a ``curriculum`` config, checked."""
    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg, resolve=True)  # plain containers travel to worker processes
    stages = [dict(s) for s in cfg.get("stages") or []]
    if len(stages) < 2:
        raise ConfigError("curriculum.stages", len(stages), "a curriculum needs at least 2 stages")
    for i, stage in enumerate(stages):
        unknown = sorted(set(stage) - task_keys)
        if unknown:
            raise ConfigError(
                f"curriculum.stages[{i}].{unknown[0]}",
                stage[unknown[0]],
                f"stage keys are env parameters: {', '.join(sorted(task_keys))}",
            )
    raw_gates = list(cfg.get("gates") or [])
    if len(raw_gates) != len(stages) - 1:
        raise ConfigError(
            "curriculum.gates",
            len(raw_gates),
            f"expected one gate per stage but the last ({len(stages) - 1} for {len(stages)} stages)",
        )
    gates = []
    for i, g in enumerate(raw_gates):
        g = dict(g)
        unknown = sorted(set(g) - set(GATE_KEYS))
        if unknown:
            raise ConfigError(
                f"curriculum.gates[{i}].{unknown[0]}", g[unknown[0]], f"gate conditions are {', '.join(GATE_KEYS)}"
            )
        gate = Gate(**g)
        if all(getattr(gate, k) is None for k in ("eps", "delta", "success", "max_frames")):
            raise ConfigError(
                f"curriculum.gates[{i}]", g, "a gate needs at least one of eps, delta, success, max_frames"
            )
        for key in ("eps", "delta", "success"):
            value = getattr(gate, key)
            if value is not None and not (isinstance(value, (int, float)) and value > 0 and math.isfinite(value)):
                raise ConfigError(f"curriculum.gates[{i}].{key}", value, "it must be a number > 0")
        gates.append(gate)
    window = cfg.get("window", 50)
    if not isinstance(window, int) or window < 1:
        raise ConfigError("curriculum.window", window, "it must be an integer >= 1 (episodes)")
    regress = cfg.get("regress_below")
    if regress is not None and not 0 < regress < 1:
        raise ConfigError("curriculum.regress_below", regress, "it must be a success rate in (0, 1), or null")
    return stages, gates, window, regress
