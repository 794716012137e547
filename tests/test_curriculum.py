"""The curriculum: gates, stage switches, delivery to every env copy, logging, checkpoints and resume."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule, TensorDictSequential
from torchrl.collectors import Collector, MultiSyncCollector

from tests.conftest import make_cfg
from torchrl_nav.app import resolve_resume
from torchrl_nav.config import curriculum_of, plan_run
from torchrl_nav.curriculum import STAGE_KEY, Curriculum, Gate, StageBroadcast
from torchrl_nav.envs.builder import env_maker
from torchrl_nav.errors import ConfigError
from torchrl_nav.train import run_training

STAGES = [{"num_people": 0}, {"num_people": 2}]


# ---- gates ------------------------------------------------------------------------------


def test_stability_gate_is_the_papers_test():
    gate = Gate(eps=1.0, delta=2.0)
    rising = np.concatenate([np.zeros(10), np.full(10, 5.0)])
    flat = np.concatenate([np.full(10, 5.0), np.full(10, 5.2)])
    noisy = np.concatenate([np.full(10, 5.0), np.tile([0.0, 10.0], 5)])
    assert not gate.opens(rising, np.array([]), 0, window=10)  # the mean still moves
    assert gate.opens(flat, np.array([]), 0, window=10)
    assert not gate.opens(noisy, np.array([]), 0, window=10)  # mean steady, spread too wide
    assert not gate.opens(flat[-15:], np.array([]), 0, window=10)  # fewer than 2N episodes yet


def test_success_gate_min_frames_and_frame_budget():
    gate = Gate(success=0.8, min_frames=100, max_frames=1000)
    good, bad = np.ones(10), np.r_[np.ones(7), np.zeros(3)]
    assert not gate.opens(np.zeros(10), good, frames=50, window=10)  # too early
    assert gate.opens(np.zeros(10), good, frames=200, window=10)
    assert not gate.opens(np.zeros(10), bad, frames=200, window=10)
    assert gate.opens(np.zeros(0), np.zeros(0), frames=1000, window=10)  # the budget forces it


def fake_batch(returns, successes, steps=4):
    """A (len(returns), steps) batch whose last step ends one episode per row."""
    n = len(returns)
    done = torch.zeros(n, steps, 1, dtype=torch.bool)
    done[:, -1] = True
    info = TensorDict(
        {
            "episode_return": torch.tensor(returns, dtype=torch.float32)[:, None].expand(n, steps),
            "success": torch.tensor(successes, dtype=torch.bool)[:, None].expand(n, steps),
        },
        batch_size=[n, steps],
    )
    return TensorDict({"next": TensorDict({"done": done, "info": info}, batch_size=[n, steps])}, batch_size=[n, steps])


def test_curriculum_advances_regresses_and_logs_switches():
    cur = Curriculum([{}, {}, {}], [Gate(success=0.9), Gate(success=0.9)], window=4, regress_below=0.3)
    assert not cur.observe(fake_batch([1.0] * 4, [True, True, True, False]), 16)
    assert cur.observe(fake_batch([1.0] * 4, [True] * 4), 32) and cur.stage == 1
    assert cur.returns == []  # each stage starts its own history
    assert cur.observe(fake_batch([0.0] * 4, [False] * 4), 48) and cur.stage == 0  # collapsed: back one
    assert [s["stage"] for s in cur.switches] == [1, 0] and cur.switches[0]["frames"] == 32
    state = cur.state_dict()
    again = Curriculum([{}, {}, {}], [Gate(success=0.9), Gate(success=0.9)], window=4, regress_below=0.3)
    again.load_state_dict(state)
    assert again.stage == 0 and again.switches == cur.switches and again.frames_in_stage == cur.frames_in_stage


# ---- delivery to env copies ---------------------------------------------------------------


def people_seen(batch) -> np.ndarray:
    """The number of people in each step's observation (the masks of the 3 person slots)."""
    obs = batch["observation"].reshape(-1, batch["observation"].shape[-1])
    return obs[:, -15:].reshape(-1, 3, 5)[:, :, 4].sum(-1).numpy()


def collect_after_switch(make_collector):
    """Collect in stage 0, switch to stage 1 on the trainer side, then collect again."""
    factory = env_maker(
        {"name": "social_nav", "max_people": 3, "episode_seconds": 8.0}, 4, 0, nthread=1, curriculum=(STAGES, 0)
    )
    broadcast = StageBroadcast(0)
    policy = TensorDictSequential(uniform_actor(), broadcast)
    collector = make_collector(factory, policy)
    try:
        it = iter(collector)
        before = next(it)
        broadcast.set(1)
        collector.update_policy_weights_()
        next(it)  # the switch arrives during this batch; episodes started after it have 2 people
        after = next(it)
    finally:
        collector.shutdown()
    return before, after


class Uniform(torch.nn.Module):
    def forward(self, observation):
        return torch.rand(*observation.shape[:-1], 2) * 2 - 1


def uniform_actor():
    """Uniform random actions, as a module so the collector can sync it like a real policy."""
    return TensorDictModule(Uniform(), in_keys=["observation"], out_keys=["action"])


def test_stage_reaches_the_env_in_a_sync_collector():
    before, after = collect_after_switch(
        lambda factory, policy: Collector(factory(), policy, frames_per_batch=4 * 50, total_frames=-1)
    )
    assert people_seen(before).max() == 0
    assert people_seen(after).max() == 2
    assert (before[STAGE_KEY] == 0).all() and (after[STAGE_KEY] == 1).all()


@pytest.mark.slow
def test_stage_reaches_the_envs_of_multiprocess_workers():
    before, after = collect_after_switch(
        lambda factory, policy: MultiSyncCollector(
            [factory, factory], policy, frames_per_batch=2 * 4 * 50, total_frames=-1, cat_results="stack"
        )
    )
    assert people_seen(before).max() == 0
    assert people_seen(after).max() == 2  # both workers' tasks switched (the stage came with the weights)
    assert (after[STAGE_KEY] == 1).all()


# ---- training: logging, checkpoint, resume --------------------------------------------------

CL = [
    "env=social_nav",
    "algo=ppo",
    "curriculum=four_stage",
    "env.num_envs=8",
    "algo.frames_per_batch=512",
    "algo.minibatch_size=256",
    "algo.epochs=1",
    "algo.hidden=[16,16]",
    "eval.interval=1000",
    "eval.episodes=4",
    "eval.record_envs=0",
    # budgets of one iteration per stage, so the test sees every switch
    "curriculum.gates=[{max_frames: 512}, {max_frames: 512}, {max_frames: 512}]",
]


def test_stage_is_logged_saved_and_restored_by_resume(tiny_cfg):
    cfg = tiny_cfg(*CL, "total_frames=1024")
    plan = plan_run(cfg)
    run_training(plan)
    log = json.loads((plan.run_dir / "curriculum.json").read_text())
    assert log["stage"] == 2 and [s["stage"] for s in log["switches"]] == [1, 2]
    assert [s["frames"] for s in log["switches"]] == [512, 1024]

    resumed = resolve_resume(tiny_cfg(f"resume={plan.run_dir}"), overrides=["total_frames=2048"])
    run_training(plan_run(resumed))
    rows = list(csv.DictReader(open(plan.run_dir / "metrics.csv")))
    stages = [int(float(r["curriculum/stage"])) for r in rows]
    assert [int(float(r["iteration"])) for r in rows] == [1, 2, 3, 4]
    assert stages == [1, 2, 3, 3]  # resumed in stage 2 (not 0), went on to the last stage and stayed


# ---- config errors ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "override, key",
    [
        ("curriculum.stages=[{num_people: 0}, {lidar_beams: 3}]", "curriculum.stages[1].lidar_beams"),
        ("curriculum.gates=[{eps: 1.0}]", "curriculum.gates"),
        ("curriculum.gates=[{eps: 1.0}, {speed: 1}, {eps: 1.0}]", "curriculum.gates[1].speed"),
        ("curriculum.gates=[{eps: -1.0}, {eps: 1.0}, {eps: 1.0}]", "curriculum.gates[0].eps"),
        ("curriculum.window=0", "curriculum.window"),
    ],
)
def test_bad_curriculum_configs_fail_before_any_work(tmp_path, override, key):
    cfg = make_cfg(["env=social_nav", "curriculum=four_stage", f"run_dir={tmp_path / 'run'}", override])
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        plan_run(cfg)
    assert not (tmp_path / "run").exists()


def test_a_curriculum_on_a_task_it_does_not_fit_is_refused(tmp_path):
    cfg = make_cfg(["env=drone2d", "curriculum=four_stage", f"run_dir={tmp_path / 'run'}"])
    with pytest.raises(ConfigError, match="num_people"):
        curriculum_of(cfg)
