"""kuka_grasp: our TorchRL DQN vs Stable-Baselines3's DQN on the same convolutional network, timed to the
paper's stopping rule: 50% success over the last 100 training episodes.

Each agent trains until its rolling success first reaches ``--target`` (or ``--minutes`` of wall time),
one after the other so each gets the whole machine; wall time counts everything after the agent's start
(start-up, replay warm-up, collection and updates). Rolling success is counted the same way for both:
episodes in whole batches of the experiment's frames_per_batch (256 frames: 32 envs x 8 steps), the
oldest batches dropped while the rest still hold 100 episodes (benchmarks/harness.py:RollingSuccess).

1. ours: ``launch/train.py experiment=kuka_dqn`` (subprocess, torch_threads=1, no periodic evaluation):
   32 envs in one MuJoCo batch, grayscale 48 x 48 images, the paper's 7 discrete actions, conv
   [[16, 8, 4], [32, 4, 2]] -> [128] -> 7, double DQN, soft target tau 0.01, batch 128, one update per
   8 frames, lr 3e-4, epsilon 1 -> 0.05 over 40k frames;
2. ours_multiasync: the same with ``collector=multiasync collector.num_workers=1``: one worker process
   steps the envs while the trainer updates (TorchRL's MultiAsyncCollector; batches may come from weights
   one update old);
3. sb3_oursettings: ``DQN("CnnPolicy")`` on a DummyVecEnv of 8 one-sim Gymnasium envs of the same task,
   its features extractor our very ConvTrunk (the same layers, built by torchrl_nav.models.vision), net_arch
   [128], and our DQN's numbers read from the composed config (one gradient step per 8 frames, the same
   batch, lr, tau, warm-up, buffer and epsilon schedule).

    python -m benchmarks.kuka_vs_sb3 --minutes 15
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import torch

from benchmarks.harness import RollingSuccess, composed_config, rolling_success_rows
from benchmarks.vs_sb3_common import (
    Comparison,
    SB3Agent,
    compare,
    header,
    log_point,
    make_vec_env,
    point,
    run_ours,
    sb3_dqn_oursettings,
)

EXPERIMENT = "experiment=kuka_dqn"
TARGET = 0.5  # docs/papers/kuka_grasp.md: training stops at 50% success over the last 100 episodes
WINDOW = 100
SB3_N_ENVS = 8
NOT_MIRRORED = (
    "SB3's DQN has no double-DQN target and always uses the Huber loss (ours: TorchRL's "
    "DQNLoss(double_dqn=True) with the experiment's l2 loss); the network, batch, update rate, target "
    "update, learning rate, warm-up, buffer and exploration schedule are the same numbers.",
    "Envs: ours steps 32 sims in one MuJoCo batch on both cores and renders them together; SB3's DummyVecEnv "
    "steps 8 one-sim Gymnasium envs (the same task code) one after another.",
    "Rolling success: the same rule for every agent, episodes counted in batches of 256 frames.",
)


def comparison(target: float) -> Comparison:
    from torchrl_nav.envs.builder import task_overrides

    env = composed_config([EXPERIMENT]).env
    return Comparison(
        stem="kuka_vs_sb3",
        env_conf="conf/env/kuka_grasp.yaml",
        gym_id="torchrl_nav/KukaGrasp-v0",
        train_args=(EXPERIMENT,),
        metric="rolling_success",
        point_key="success",
        target=target,
        target_tag="target",
        episodes=WINDOW,
        eval_seed=0,
        title="kuka_grasp: our DQN vs SB3 DQN (same conv net)",
        what=f"Success over the last {WINDOW} training episodes (the paper's stopping rule)",
        target_text=f"{target:.2f} rolling success",
        plot_title="kuka_grasp: TorchRL DQN (ours) vs SB3 DQN, same conv net",
        ylabel=f"success, last {WINDOW} training episodes",
        target_label=f"paper's stop ({TARGET:.2f})" if target == TARGET else f"target ({target:.2f})",
        digits=2,
        action_mode="discrete",
        gym_kwargs={**task_overrides(env), "action_mode": "discrete"},
        notes=NOT_MIRRORED,
    )


def rolling_scores(cmp: Comparison, rows: list[dict]) -> list[tuple[float, float, None]]:
    """ours: (frames, rolling success, no CI) after every batch that ended episodes."""
    return [(float(row["frames"]), rate, None) for row, rate in rolling_success_rows(rows, cmp.episodes)]


def trunk_extractor():
    """Our ConvTrunk as an SB3 features extractor (SB3 hands it float images of 0-255: the trunk scales
    them, so the policy must not: normalize_images=False)."""
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    from torchrl_nav.models.vision import make_trunk

    class TrunkExtractor(BaseFeaturesExtractor):
        def __init__(self, observation_space, algo_cfg):
            trunk = make_trunk(algo_cfg, observation_space.shape)
            super().__init__(observation_space, trunk.features)
            self.trunk = trunk

        def forward(self, observations: torch.Tensor) -> torch.Tensor:
            return self.trunk(observations)

    return TrunkExtractor


def sb3_agent(algo_cfg) -> SB3Agent:
    agent = sb3_dqn_oursettings(
        algo_cfg,
        SB3_N_ENVS,
        features_extractor_class=trunk_extractor(),
        features_extractor_kwargs=dict(algo_cfg=algo_cfg),
        normalize_images=False,
    )
    agent.kwargs["optimize_memory_usage"] = False
    return agent


def rolling_callback(cmp: Comparison, name: str, t0: float, budget: float, frames_per_batch: int, curve: list[dict]):
    """Counts the training episodes' outcomes (``info["success"]`` when an env is done) per
    ``frames_per_batch`` frames into the rolling rule, and stops SB3 at the target or the budget."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Rolling(BaseCallback):
        def __init__(self):
            super().__init__()
            self.rolling = RollingSuccess(cmp.episodes)
            self.batch = np.zeros(2)  # episodes, successes in the batch being collected
            self.batch_end = frames_per_batch

        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"], strict=True):
                if done:
                    self.batch += (1.0, float(info["success"]))
            if self.num_timesteps >= self.batch_end:
                self.batch_end += frames_per_batch
                if self.batch[0] > 0:
                    rate = self.rolling.add(*self.batch)
                    if rate is not None:
                        curve.append(point(cmp, time.perf_counter() - t0, self.num_timesteps, rate, None))
                        log_point(cmp, name, curve[-1])
                self.batch[:] = 0.0
            reached = bool(curve) and curve[-1][cmp.point_key] >= cmp.target
            return not reached and time.perf_counter() - t0 < budget

    return Rolling()


def run_sb3_rolling(cmp: Comparison, name: str, agent: SB3Agent, minutes: float, frames_per_batch: int, seed: int):
    torch.set_num_threads(1)  # as ours (torch_threads=1)
    t0 = time.perf_counter()
    venv = make_vec_env(cmp, agent.n_envs, agent.reward_scale)
    model = agent.algo("CnnPolicy", venv, seed=seed, verbose=0, device="cpu", **agent.kwargs)
    settings = agent.settings()
    curve: list[dict] = []
    model.learn(
        total_timesteps=10**9, callback=rolling_callback(cmp, name, t0, minutes * 60.0, frames_per_batch, curve)
    )
    return {"curve": curve, "settings": settings, "seed": seed}


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=15.0, help="wall-clock budget per agent")
    p.add_argument("--agents", default="ours,ours_multiasync,sb3_oursettings")
    p.add_argument("--target", type=float, default=TARGET, help="rolling success to time each agent to")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--frames", type=int, default=None, help="ours: total_frames (default: until stopped)")
    p.add_argument("--out", default=None, help="results folder (default benchmarks/results)")
    return p.parse_args(argv)


def main(argv=None) -> str:
    from benchmarks.vs_sb3_common import RESULTS

    args = parse_args(argv)
    cmp = comparison(args.target)
    cfg = composed_config([EXPERIMENT])
    fpb = int(cfg.algo.frames_per_batch)
    shown = sys.argv[1:] if argv is None else list(argv)
    out = header(
        cmp,
        args.minutes,
        f"success of the last {WINDOW} training episodes, in batches of {fpb} frames",
        "python -m benchmarks.kuka_vs_sb3 " + " ".join(map(str, shown)),
    )
    no_evaluation = 10**6  # iterations between evaluations: the rule reads the training episodes

    def ours(*more: str):
        extra = [f"seed={args.seed}", *more]
        return lambda: run_ours(
            cmp, args.minutes, no_evaluation, args.frames, extra, stop_at_target=True, scores=rolling_scores
        )

    runners = {
        "ours": ours(),
        "ours_multiasync": ours("collector=multiasync", "collector.num_workers=1"),
        "sb3_oursettings": lambda: run_sb3_rolling(
            cmp, "sb3_oursettings", sb3_agent(cfg.algo), args.minutes, fpb, args.seed
        ),
    }
    table = compare(cmp, out, args.agents.split(","), runners, args.out or RESULTS)
    print(table)
    return table


if __name__ == "__main__":
    main()
