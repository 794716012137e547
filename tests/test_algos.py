"""Per algorithm: a two-batch run through the whole loop (the fast tier), and a tiny training run that must
beat a random policy (the slow tier)."""

from __future__ import annotations

import csv

import pytest
from torchrl.envs.utils import RandomPolicy

from torchrl_nav.config import eval_env_config, plan_run
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.evaluation.loading import load_trained_agent
from torchrl_nav.train import run_training

# small but real: the same code path as a full run, sized to train for a few seconds
TINY_ALGOS = {
    "ppo": ["algo=ppo", "algo.frames_per_batch=1024", "algo.minibatch_size=256", "algo.lr=1e-3", "total_frames=60000"],
    # off-policy: few large batches (an update costs ~5-10 ms of overhead here), fast targets (tau),
    # a replay buffer just big enough for the run
    "sac": [
        "algo=sac",
        "algo.frames_per_batch=256",
        "algo.warmup_frames=2048",
        "algo.utd_ratio=0.0625",
        "algo.batch_size=512",
        "algo.buffer_size=24000",
        "algo.tau=0.05",
        "algo.alpha_init=0.05",
        "algo.actor_lr=1e-3",
        "algo.critic_lr=1e-3",
        "algo.alpha_lr=1e-3",
        "algo.hidden=[64,64]",
        "total_frames=24000",
    ],
    # CrossQ: no target networks, batch-renormalised critics, renormalising from the first update; [64, 64]
    # critics learn on batches of 256 in 24k frames (on batches of 512 they stayed at a random policy's return)
    "crossq": [
        "algo=crossq",
        "algo.frames_per_batch=256",
        "algo.warmup_frames=2048",
        "algo.utd_ratio=0.0625",
        "algo.batch_size=256",
        "algo.buffer_size=24000",
        "algo.critic_hidden=[64,64]",
        "algo.bn_warmup_updates=0",
        "total_frames=24000",
    ],
    "dqn": [
        "algo=dqn",
        "algo.frames_per_batch=256",
        "algo.warmup_frames=2048",
        "algo.utd_ratio=0.0625",
        "algo.batch_size=512",
        "algo.buffer_size=20000",
        "algo.tau=0.05",
        "algo.hidden=[64,64]",
        "algo.eps_annealing_frames=10000",
        "algo.lr=1e-3",
        "total_frames=20000",
    ],
    # the options beside the defaults: a dueling Q-net with 3-step returns; a clipped Gaussian policy
    "dqn_dueling_3step": [
        "algo=dqn",
        "algo.frames_per_batch=256",
        "algo.warmup_frames=2048",
        "algo.utd_ratio=0.0625",
        "algo.batch_size=512",
        "algo.buffer_size=20000",
        "algo.tau=0.05",
        "algo.hidden=[64,64]",
        "algo.eps_annealing_frames=10000",
        "algo.lr=1e-3",
        "algo.dueling=true",
        "algo.n_step=3",
        "total_frames=20000",
    ],
    "ppo_normal": [
        "algo=ppo",
        "algo.frames_per_batch=1024",
        "algo.minibatch_size=256",
        "algo.lr=1e-3",
        "algo.distribution=normal",
        "total_frames=60000",
    ],
    "ddpg": [
        "algo=ddpg",
        "algo.frames_per_batch=256",
        "algo.warmup_frames=2048",
        "algo.utd_ratio=0.0625",
        "algo.batch_size=512",
        "algo.buffer_size=30000",
        "algo.tau=0.05",
        "algo.actor_lr=1e-3",
        "algo.critic_lr=1e-3",
        "algo.hidden=[64,64]",
        "algo.noise_annealing_frames=15000",
        "total_frames=30000",
    ],
}


def two_batches(overrides: list[str]) -> list[str]:
    """``overrides`` cut to two batches: the same algorithm and options, warm-up within the first batch."""
    frames = 1024 if "algo=ppo" in overrides else 256
    cut = [o for o in overrides if not o.startswith(("total_frames=", "algo.frames_per_batch=", "algo.warmup_frames="))]
    cut += [f"algo.frames_per_batch={frames}", f"total_frames={2 * frames}"]
    return cut + ([] if frames == 1024 else ["algo.warmup_frames=256", "algo.utd_ratio=0.25"])


@pytest.mark.parametrize("algo", sorted(TINY_ALGOS))
def test_two_batch_run(algo, tiny_cfg):
    """Collect, learn, evaluate, checkpoint, reload and record, two batches long, for every algorithm."""
    recorded = algo == "ppo"
    cfg = tiny_cfg(*two_batches(TINY_ALGOS[algo]), "+eval.env.game_seconds=10", f"eval.record_envs={int(recorded)}")
    plan = plan_run(cfg)
    final = run_training(plan)
    run = plan.run_dir
    with open(run / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and int(float(rows[-1]["frames"])) == cfg.total_frames, rows
    env = make_eval_env(eval_env_config(cfg), cfg.eval.episodes, cfg.eval.seed, plan.action_mode)
    _, _, reloaded, _ = load_trained_agent(run)
    assert evaluate(reloaded.eval_policy, env).summary()["return"][0] == pytest.approx(final["eval/return"])
    for name in ("config.yaml", "metrics.csv", "learning_curve.png", "run.json"):
        assert (run / name).is_file()
    assert bool(list((run / "rollouts").glob("eval_*.rrd"))) == recorded


@pytest.mark.slow
@pytest.mark.parametrize("algo", sorted(TINY_ALGOS))
def test_tiny_run_beats_random(algo, tiny_cfg):
    recorded = algo == "ppo"  # the recording path does not depend on the algorithm: one run records
    # one evaluation in the run, of 25-s games (each of the test's three evaluations of the 100-s game took
    # about 2.5 s), and one checkpoint, both at the end (a checkpoint writes the replay buffer: saved every
    # second iteration, checkpoints took a quarter of SAC's run)
    cfg = tiny_cfg(
        *TINY_ALGOS[algo],
        "eval.interval=1000",
        "+eval.env.game_seconds=25",
        "checkpoint.interval=1000",
        f"eval.record_envs={int(recorded)}",
    )
    plan = plan_run(cfg)
    final = run_training(plan)
    env = make_eval_env(eval_env_config(cfg), cfg.eval.episodes, cfg.eval.seed, plan.action_mode)
    random_return = evaluate(RandomPolicy(env.action_spec), env).summary()["return"][0]
    # a random drone crashes every few seconds (-1000 each); learning to stay up is the first win
    assert final["eval/return"] > random_return + 0.25 * abs(random_return), (final, random_return)
    run = plan.run_dir
    # the last checkpoint holds the policy that scored it (every network loads, lazy layers included)
    _, _, reloaded, _ = load_trained_agent(run)
    assert evaluate(reloaded.eval_policy, env).summary()["return"][0] == pytest.approx(final["eval/return"])
    for name in ("config.yaml", "metrics.csv", "learning_curve.png"):
        assert (run / name).is_file()
    assert list((run / "checkpoints").iterdir())
    assert bool(list((run / "rollouts").glob("eval_*.rrd"))) == recorded
