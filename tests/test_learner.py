"""The learner's update step: compiling it changes its speed, not its maths; samples are drawn in chunks
with the batch size asked for; benchmarks/learner_cost.py times every algorithm against its peers."""

from __future__ import annotations

import json

import pytest
import torch

from benchmarks import learner_cost
from tests.conftest import make_cfg
from torchrl_nav.algos import make_agent
from torchrl_nav.envs.builder import make_env


def filled_agent(algo: str, *overrides: str):
    cfg = make_cfg([f"algo={algo}", "algo.batch_size=64", *overrides])
    env = make_env(cfg.env, 8, 0, action_mode="discrete" if algo == "dqn" else "continuous", nthread=1)
    torch.manual_seed(0)
    agent = make_agent(cfg.algo, env)
    with torch.no_grad():
        agent.buffer.extend(agent.n_step(env.rollout(40, break_when_any_done=False)).reshape(-1))
    return agent


def test_samples_come_in_the_batch_size_and_in_draws_of_at_most_sample_rows(monkeypatch):
    agent = filled_agent("sac")
    monkeypatch.setattr("torchrl_nav.algos.base.SAMPLE_ROWS", 64 * 3)
    draws = []
    sample = agent.buffer.sample
    monkeypatch.setattr(agent.buffer, "sample", lambda n: draws.append(n) or sample(n))
    batches = list(agent.samples(7))
    assert [b.batch_size[0] for b in batches] == [64] * 7 and draws == [192, 192, 64]
    # the loss reads scaled rewards, the buffer keeps the raw ones
    raw = agent.buffer.storage[batches[0]["index"]]["next", "reward"]
    assert torch.allclose(batches[0]["next", "reward"], raw * agent.cfg.reward_scale)


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_a_compiled_update_computes_what_the_eager_one_does():
    """DQN's loss draws no random numbers, so the compiled and the eager update agree to float error."""
    eager, compiled = filled_agent("dqn"), filled_agent("dqn", "algo.compile=true")
    compiled.loss.load_state_dict(eager.loss.state_dict())
    torch.manual_seed(1)
    samples = [s.clone() for s in eager.samples(3)]
    for sample in samples:
        a, b = eager.gradient_step(sample.clone()), compiled.gradient_step(sample.clone())
        assert a.keys() == b.keys() and all(torch.allclose(a[k], b[k], rtol=1e-4, atol=1e-6) for k in a)
    for p, q in zip(eager.loss.parameters(), compiled.loss.parameters(), strict=True):
        assert torch.allclose(p, q, rtol=1e-4, atol=1e-6)


@pytest.mark.timeout(300)
def test_learner_cost_quick_times_every_row(tmp_path):
    learner_cost.main(["--quick", "--algos", "sac,dqn,ppo", "--out", str(tmp_path)])
    results = json.loads((tmp_path / "learner_cost.json").read_text())["results"]
    assert set(results) == {"sac/2048", "dqn/512", "ppo/4096"}  # each at its configured batch
    for row in results.values():
        assert row["ours_ms"] > 0 and row["sb3_ms"] > 0 and row["floor_ms"] > 0
        assert row["ours_over_sb3"] == pytest.approx(row["ours_ms"] / row["sb3_ms"])
    assert {"replay sample", "loss forward", "backward", "optimizer step", "target update"} == set(
        results["sac/2048"]["ours_phases_ms"]
    )
    assert "minibatch index" in results["ppo/4096"]["ours_phases_ms"]
    assert "| sac | 2048 |" in (tmp_path / "learner_cost.md").read_text()
