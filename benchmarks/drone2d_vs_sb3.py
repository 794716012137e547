"""drone2d: our TorchRL SAC vs Stable-Baselines3 SAC under the same wall-clock budget.

Each agent trains for ``--minutes`` of wall time (one after the other, so each gets
the same machine) and is scored periodically on the same 20 balloon games (seed
1000) by ``torchrl_nav.evaluate``:

1. ours: ``launch/train.py algo=sac`` (subprocess, torch_threads=1), defaults of conf/algo/sac.yaml;
2. sb3_default: ``SAC("MlpPolicy", DummyVecEnv([make]))`` at SB3's defaults, raw reward;
3. sb3_oursettings: 8 envs, batch 512, lr 1e-3, tau 0.05, net [64, 64], ent_coef auto_0.05,
   train_freq 2 / gradient_steps 1 (0.0625 updates per env step), 4096 warm-up steps,
   reward x 0.01.

Wall time counts everything after the agent's start, evaluations included (ours
evaluates inline in train.py, so SB3's evaluations are counted too).  The machinery
is shared with the other tasks' comparisons in benchmarks/vs_sb3_common.py.

    python benchmarks/drone2d_vs_sb3.py --minutes 6
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.vs_sb3_common import Comparison, SB3Agent, compare, header, run_ours, run_sb3  # noqa: E402

TARGET = 66.0  # the paper's balloons per 100 s
METRIC = "eval/balloons_per_100s"
DRONE2D = Comparison(
    stem="drone2d_vs_sb3", env_conf="conf/env/drone2d.yaml", gym_id="torchrl_nav/Drone2D-v0",
    train_args=("algo=sac",), metric="balloons_per_100s", point_key="balloons", target=TARGET,
    target_tag="66", episodes=20, eval_seed=1000,
    title="drone2d: ours vs SB3 SAC",
    what="Balloons per 100-s game on the same 20 games (seed 1000), 95% CI",
    target_text="66", plot_title="drone2d: TorchRL SAC (ours) vs SB3 SAC",
    ylabel="balloons per 100 s (20 games)", target_label="paper (66)", digits=1)


def sb3_agents() -> dict[str, SB3Agent]:
    from stable_baselines3 import SAC

    ours = dict(batch_size=512, learning_rate=1e-3, tau=0.05, gamma=0.99, ent_coef="auto_0.05",
                train_freq=2, gradient_steps=1, learning_starts=4096, buffer_size=300_000,
                policy_kwargs=dict(net_arch=[64, 64]))
    return {"sb3_default": SB3Agent(SAC, n_envs=1, defaults=True),
            "sb3_oursettings": SB3Agent(SAC, n_envs=8, kwargs=ours, reward_scale=0.01)}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=6.0, help="wall-clock budget per agent")
    p.add_argument("--eval-every", type=float, default=25.0, help="SB3: seconds between evaluations")
    p.add_argument("--ours-eval-interval", type=int, default=10, help="ours: iterations (2048 frames) between evals")
    p.add_argument("--agents", default="ours,sb3_default,sb3_oursettings")
    args = p.parse_args()
    out = header(DRONE2D, args.minutes, "20 games, seed 1000, deterministic policy",
                 "python benchmarks/drone2d_vs_sb3.py " + " ".join(sys.argv[1:]))
    runners = {"ours": lambda: run_ours(DRONE2D, args.minutes, args.ours_eval_interval)}
    for name, agent in sb3_agents().items():
        runners[name] = lambda name=name, agent=agent: run_sb3(DRONE2D, name, agent, args.minutes, args.eval_every)
    print(compare(DRONE2D, out, args.agents.split(","), runners))


if __name__ == "__main__":
    main()
