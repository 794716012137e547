"""NaN and inf guards: a bad loss, gradient or observation stops the run with a sentence, nothing learns from it."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from torchrl_nav.config import plan_run
from torchrl_nav.numerics import NumericalFault, backward_and_step
from torchrl_nav.tasks.drone2d.task import Drone2DTask
from torchrl_nav.train import run_training


def test_a_nan_loss_is_refused_and_nothing_changes():
    w = torch.nn.Parameter(torch.ones(3))
    opt = torch.optim.Adam([w], lr=0.1)
    with pytest.raises(NumericalFault, match="the test loss holds a NaN or inf"):
        backward_and_step(opt, (w * float("nan")).sum(), [w], None, "the test loss")
    assert torch.equal(w.detach(), torch.ones(3)) and not opt.state


def test_an_infinite_gradient_is_refused_and_nothing_changes():
    w = torch.nn.Parameter(torch.zeros(2))
    opt = torch.optim.SGD([w], lr=0.1)
    with pytest.raises(NumericalFault, match="the gradient of the test loss"):
        backward_and_step(opt, torch.sqrt(w).sum(), [w], 1.0, "the test loss")  # d sqrt(x)/dx at 0 = inf
    assert torch.equal(w.detach(), torch.zeros(2))


def test_a_nan_observation_stops_training_with_the_iteration_and_keeps_the_checkpoint(tiny_cfg, monkeypatch):
    clean = Drone2DTask._observe
    calls = {"n": 0}

    def observe(self):
        obs = clean(self)
        calls["n"] += 1
        if (
            calls["n"] > 100 and self.num_envs == 32
        ):  # the training batch goes bad in its 3rd iteration (32 steps each, plus resets)
            obs[3, 0] = np.nan
        return obs

    monkeypatch.setattr(Drone2DTask, "_observe", observe)
    cfg = tiny_cfg(
        "algo=ppo",
        "algo.frames_per_batch=1024",
        "algo.minibatch_size=512",
        "algo.epochs=1",
        "total_frames=8192",
        "checkpoint.interval=2",
        "eval.interval=1000",
    )
    plan = plan_run(cfg)
    with pytest.raises(NumericalFault) as err:
        run_training(plan)
    message = str(err.value)
    assert "iteration 3: the observation of drone2d env rows [3] holds a NaN or inf" in message and "\n" not in message
    assert f"resume={plan.run_dir}" in message
    assert sorted(p.name for p in (plan.run_dir / "checkpoints").iterdir())[-1].endswith("000000000002")
