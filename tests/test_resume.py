"""resume=<run dir> continues the same run: frames, optimiser, replay buffer, env streams, metrics."""

from __future__ import annotations

import csv
import json

import pytest
from torchrl.checkpoint import Checkpoint, resolve_checkpoint_path

from torchrl_nav.algos import make_agent
from torchrl_nav.algos.base import ReplayBufferState
from torchrl_nav.app import resolve_resume
from torchrl_nav.config import eval_env_config, plan_run
from torchrl_nav.envs.builder import make_task
from torchrl_nav.train import RunProgress, run_training

SAC = [
    "algo=sac",
    "algo.frames_per_batch=256",
    "algo.warmup_frames=256",
    "algo.utd_ratio=0.02",
    "algo.hidden=[32,32]",
    "eval.interval=1000",
    "checkpoint.interval=2",
]


def saved_state(cfg, run_dir):
    """Progress, Adam step count, replay-buffer length and env streams of the newest checkpoint."""
    from torchrl_nav.envs.batched import BatchedMujocoEnv

    env = BatchedMujocoEnv(make_task({"name": "drone2d"}, cfg.env.num_envs, 0, nthread=1))
    agent = make_agent(cfg.algo, env)
    progress = RunProgress()
    Checkpoint(
        progress=progress, optimizer=agent.optimizer, replay_buffer=ReplayBufferState(agent.buffer), env=env.task
    ).load(resolve_checkpoint_path(run_dir / "checkpoints"))
    steps = {int(s["step"]) for s in agent.optimizer.state_dict()["state"].values()}
    return progress, steps, len(agent.buffer), env.task.streams.counters


def agent_buffer_sample(cfg, run_dir):
    from torchrl_nav.envs.batched import BatchedMujocoEnv

    agent = make_agent(cfg.algo, BatchedMujocoEnv(make_task({"name": "drone2d"}, cfg.env.num_envs, 0, nthread=1)))
    Checkpoint(replay_buffer=ReplayBufferState(agent.buffer)).load(
        resolve_checkpoint_path(run_dir / "checkpoints"), components={"replay_buffer"}
    )
    return agent.buffer.sample(int(cfg.algo.batch_size))


def test_resume_continues_where_the_checkpoint_left_off(tiny_cfg):
    cfg = tiny_cfg(*SAC, "total_frames=1024")  # 4 iterations of 256 frames
    plan = plan_run(cfg)
    run_training(plan)
    progress, steps, buffered, _ = saved_state(cfg, plan.run_dir)
    assert (progress.iteration, progress.frames, buffered) == (4, 1024, 1024)
    assert steps == {4 * 5}  # round(256 * 0.02) = 5 updates per iteration

    resumed = resolve_resume(tiny_cfg(f"resume={plan.run_dir}"), overrides=["total_frames=2048"])
    assert resumed.algo.name == "sac" and resumed.total_frames == 2048
    plan2 = plan_run(resumed)
    assert plan2.resume and plan2.run_dir == plan.run_dir
    run_training(plan2)

    progress, steps, buffered, counters = saved_state(cfg, plan.run_dir)
    assert (progress.iteration, progress.frames, buffered) == (8, 2048, 2048)
    assert steps == {8 * 5}  # the optimiser went on counting: its state was restored
    assert counters["balloon"].max() > 0
    # the buffer came back with its rows: sampling works and holds real transitions
    sample = agent_buffer_sample(cfg, plan.run_dir)
    assert sample["next", "reward"].abs().sum() > 0
    with open(plan.run_dir / "metrics.csv") as f:
        iterations = [int(r["iteration"]) for r in csv.DictReader(f)]
    assert iterations == list(range(1, 9))  # no duplicated or missing iterations


def test_resume_without_checkpoints_is_refused(tiny_cfg, tmp_path):
    import pytest

    from torchrl_nav.errors import ConfigError

    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="resume="):
        resolve_resume(tiny_cfg(f"resume={tmp_path / 'empty'}"), overrides=[])


@pytest.mark.slow
@pytest.mark.parametrize("signum", ["SIGTERM", "SIGINT"])
def test_sigterm_saves_a_checkpoint_and_exits_non_zero(tmp_path, signum):
    """A preempted run saves and exits 143 (SIGTERM) or 130 (SIGINT), without the final evaluation, so a
    scheduler can tell it from a finished one."""
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    run = tmp_path / "run"
    proc = subprocess.Popen(
        [
            sys.executable,
            "launch/train.py",
            "algo=ppo",
            "env.num_envs=32",
            "algo.frames_per_batch=1024",
            "algo.minibatch_size=256",
            "total_frames=10000000",
            "logger=none",
            "progress=false",
            "checkpoint.interval=1000",
            "eval.interval=1000",
            "eval.episodes=2",
            "eval.record_envs=0",
            f"run_dir={run}",
        ],
        cwd=root,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline:  # wait until a few iterations are on disk
            if (run / "metrics.csv").exists() and len((run / "metrics.csv").read_text().splitlines()) > 3:
                break
            time.sleep(0.5)
        proc.send_signal(getattr(signal, signum))
        assert proc.wait(timeout=120) == 128 + getattr(signal, signum), proc.stderr.read()[-2000:]
    finally:
        proc.kill()
    assert f"{signum} stopped the run" in proc.stderr.read()
    with open(run / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    last = int(rows[-1]["iteration"])
    assert not rows[-1].get("eval/return")  # no final evaluation
    ckpt = resolve_checkpoint_path(run / "checkpoints")
    assert ckpt.name.endswith(f"{last:012d}")  # the final checkpoint is the last finished iteration


# SIGKILL at many moments, then resume=, is tests/test_faults.py


def _corrupt(checkpoint_dir):
    """Truncate every file of a checkpoint to half its size, as a kill during a copy would."""
    for f in checkpoint_dir.rglob("*"):
        if f.is_file() and f.stat().st_size > 8:
            f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])


def test_a_corrupted_checkpoint_is_named_and_the_previous_one_used_when_asked(tiny_cfg):
    from torchrl_nav.errors import ConfigError

    cfg = tiny_cfg(*SAC, "total_frames=1024", "checkpoint.interval=1", "checkpoint.keep_last=2")
    plan = plan_run(cfg)
    run_training(plan)
    newest = resolve_checkpoint_path(plan.run_dir / "checkpoints")
    assert newest.name.endswith("000000000004")
    _corrupt(newest)
    before = {p: p.read_bytes() for p in (plan.run_dir / "checkpoints").rglob("*") if p.is_file()}

    with pytest.raises(ConfigError) as err:
        resolve_resume(tiny_cfg(f"resume={plan.run_dir}"), overrides=["total_frames=1536"])
    message = str(err.value)
    assert "checkpoint checkpoint-000000000004 has" in message
    assert "checkpoint.fallback=true continues from checkpoint-000000000003" in message
    assert "\n" not in message
    after = {p: p.read_bytes() for p in (plan.run_dir / "checkpoints").rglob("*") if p.is_file()}
    assert after == before  # nothing saved was touched

    resumed = resolve_resume(
        tiny_cfg(f"resume={plan.run_dir}"), overrides=["total_frames=1536", "checkpoint.fallback=true"]
    )
    run_training(plan_run(resumed))
    assert (plan.run_dir / "checkpoints" / "damaged" / newest.name).is_dir()  # set aside, not deleted
    progress, _, _, _ = saved_state(cfg, plan.run_dir)
    assert (progress.iteration, progress.frames) == (6, 1536)  # continued from iteration 3 to 6
    iterations = [int(r["iteration"]) for r in csv.DictReader(open(plan.run_dir / "metrics.csv"))]
    assert iterations == [1, 2, 3, 4, 5, 6]  # iteration 4 was redone once, not duplicated


def test_best_evaluation_is_kept_and_scores_the_same_when_reloaded(tiny_cfg):
    from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
    from torchrl_nav.evaluation.loading import load_trained_agent

    # it evaluates every iteration: on 20-s games, not the 100-s one
    cfg = tiny_cfg(*SAC, "total_frames=1536", "eval.interval=1", "+eval.env.game_seconds=20")
    plan = plan_run(cfg)
    run_training(plan)
    with open(plan.run_dir / "metrics.csv") as f:
        rows = [r for r in csv.DictReader(f) if r.get("eval/balloons_per_100s")]
    periodic = [float(r["eval/balloons_per_100s"]) for r in rows[:6]]  # the last row adds the final evaluation
    info = json.loads((plan.run_dir / "checkpoints" / "best.json").read_text())
    assert info["score"] == max(periodic) and info["iteration"] == 1 + periodic.index(max(periodic))
    _, action_mode, agent, path = load_trained_agent(plan.run_dir, plan.run_dir / "checkpoints" / "best")
    assert path.name == "best"
    env = make_eval_env(eval_env_config(cfg), cfg.eval.episodes, cfg.eval.seed, action_mode)
    again = evaluate(agent.eval_policy, env)
    assert again.scalars()["eval/balloons_per_100s"] == pytest.approx(info["score"])
    # the rotating checkpoints still resolve to the newest one, not to best
    assert resolve_checkpoint_path(plan.run_dir / "checkpoints").name.startswith("checkpoint-")
