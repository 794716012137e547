"""The kuka paper's early stop (mean of an episode metric over the last N training episodes)."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from torchrl_nav.config import plan_run
from torchrl_nav.early_stop import EarlyStop
from torchrl_nav.errors import ConfigError
from torchrl_nav.train import run_training


def batch(done, success):
    n = len(done)
    return TensorDict(
        {
            "next": {
                "done": torch.tensor(done).reshape(n, 1),
                "info": {"success": torch.tensor(success), "episode_return": torch.zeros(n)},
            }
        },
        batch_size=[n],
    )


def test_it_stops_once_the_window_is_full_and_its_mean_reaches_the_threshold():
    stop = EarlyStop("success", 0.5, episodes=4)
    assert not stop.observe(batch([True, True, False], [True, True, False]))  # 2 finished: window not full
    assert not stop.observe(batch([True], [False]))  # 3 finished
    assert stop.observe(batch([False, True], [True, False]))  # 1, 1, 0, 0: mean 0.5
    assert len(stop.recent) == 4
    assert not EarlyStop("success", 0.75, 4).observe(batch([True] * 4, [True, False, False, False]))


def test_a_run_with_early_stop_ends_before_its_frame_budget(tiny_cfg):
    cfg = tiny_cfg(
        "algo=ppo",
        "algo.frames_per_batch=1024",
        "algo.minibatch_size=256",
        "total_frames=40960",
        "early_stop.enabled=true",
        "early_stop.metric=return",
        "early_stop.threshold=-1e12",
        "early_stop.episodes=1",
        "eval.interval=1000",
    )
    plan = plan_run(cfg)
    run_training(plan)
    rows = (plan.run_dir / "metrics.csv").read_text().splitlines()
    assert len(rows) - 1 < 40  # iterations run: far fewer than the 40 of the budget


@pytest.mark.parametrize(
    "override, key",
    [("early_stop.metric=score", "early_stop.metric"), ("early_stop.episodes=0", "early_stop.episodes")],
)
def test_bad_early_stop_settings_are_refused_before_any_work(tiny_cfg, override, key):
    with pytest.raises(ConfigError, match=key):
        plan_run(tiny_cfg("early_stop.enabled=true", override))
