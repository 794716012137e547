"""drone2d: ours vs Stable-Baselines3 under the same wall-clock budget, SAC against SAC or our DQN
against SB3's DQN and SAC.

Each agent trains for ``--minutes`` of wall time (one after the other, so each gets
the same machine, or ``--parallel 2`` at a time, each single-threaded on its own core) and is
scored periodically on the same 20 balloon games (seed 1000) by ``torchrl_nav.evaluation.evaluate``;
``--stop-at-target`` ends an agent at its first score of 66 balloons per 100 s or more.

``--algo sac`` (drone2d_vs_sb3.json):
1. ours: ``launch/train.py algo=sac`` (subprocess, torch_threads=1), defaults of conf/algo/sac.yaml;
2. sb3_default: ``SAC("MlpPolicy", DummyVecEnv([make]))`` at SB3's defaults, raw reward;
3. sb3_oursettings: SB3 SAC with our SAC's numbers, read from the composed config: 8 envs, the same
   batch, learning rate, tau, gamma, ent_coef auto_<alpha_init>, updates per env step (train_freq x 8
   envs env steps per gradient step), warm-up, n-step returns, buffer, net and reward scale (the results
   committed before the learner work ran it at the old defaults: batch 512, lr 1e-3, 0.0625 updates per
   env step, 1-step returns);
4. ours_crossq: ``launch/train.py algo=crossq`` (TorchRL's CrossQLoss), defaults of conf/algo/crossq.yaml;
5. sb3_crossq: sb3-contrib's CrossQ with those numbers: 8 envs, batch 512, lr 1e-3, ent_coef auto_0.05,
   actor [64, 64], batch-renormalised critics [256, 256], 0.0625 updates per env step, 4096 warm-up
   steps, reward x 0.01 (its own policy delay of 3 and batch-renorm warm-up kept).

``--seeds 0,1`` runs every agent once per seed (ours: ``seed=``; SB3: ``seed=``), named ``<agent>_s<seed>``.

``--algo dqn`` (drone2d_vs_sb3_dqn.json), the fastest agents of each library to the paper's 66:
1. ours: ``launch/train.py experiment=drone2d_dqn_grid5`` (25 actions, Huber loss, dueling head,
   3-step returns, double DQN; subprocess, torch_threads=1);
2. sb3_oursettings: SB3 DQN on the same 25 actions with the experiment's numbers, read from the
   composed config: 8 envs, the same batch, lr, gamma, tau (a soft update per gradient step),
   updates per env step, warm-up, epsilon schedule, 3-step returns, grad-norm clip, net and
   reward scale; its loss is Huber as ours; it has no dueling head and no double DQN;
3. sb3_sac_oursettings: SB3 SAC as sb3_oursettings of ``--algo sac``.

Wall time counts everything after the agent's start, evaluations included (ours
evaluates inline in train.py, so SB3's evaluations are counted too).  The machinery
is shared with the other tasks' comparisons in benchmarks/vs_sb3_common.py.

    python -m benchmarks.drone2d_vs_sb3 --minutes 6
    python -m benchmarks.drone2d_vs_sb3 --algo dqn --minutes 25 --stop-at-target --parallel 2
    python -m benchmarks.drone2d_vs_sb3 --minutes 45 --stop-at-target --parallel 2 --agents ours,sb3_oursettings \
        --tag to66
    python -m benchmarks.drone2d_vs_sb3 --minutes 30 --stop-at-target --parallel 2 --seeds 0,1 \
        --agents ours,sb3_oursettings,sb3_crossq --tag to66_seeds
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

from benchmarks.harness import composed_config
from benchmarks.vs_sb3_common import Comparison, SB3Agent, compare, header, run_ours, run_sb3, sb3_dqn_oursettings

TARGET = 66.0  # the paper's balloons per 100 s
METRIC = "eval/balloons_per_100s"
DRONE2D = Comparison(
    stem="drone2d_vs_sb3",
    env_conf="conf/env/drone2d.yaml",
    gym_id="torchrl_nav/Drone2D-v0",
    train_args=("algo=sac",),
    metric="balloons_per_100s",
    point_key="balloons",
    target=TARGET,
    target_tag="66",
    episodes=20,
    eval_seed=1000,
    title="drone2d: ours vs SB3 SAC",
    what="Balloons per 100-s game on the same 20 games (seed 1000), 95% CI",
    target_text="66",
    plot_title="drone2d: TorchRL SAC (ours) vs SB3 SAC",
    ylabel="balloons per 100 s (20 games)",
    target_label="paper (66)",
    digits=1,
)
DQN_EXPERIMENT = "experiment=drone2d_dqn_grid5"
DQN_NOT_MIRRORED = (
    "SB3's DQN has no dueling head and no double-DQN target (ours: TorchRL's DuelingMlpDQNet and "
    "DQNLoss(double_dqn=True)); everything else is the experiment's numbers.",
    "Envs: ours steps 256 sims in one MuJoCo batch; SB3's DummyVecEnv steps 8 one-sim Gymnasium "
    "envs (the same task code) in turn.",
)
DRONE2D_DQN = dataclasses.replace(
    DRONE2D,
    stem="drone2d_vs_sb3_dqn",
    train_args=(DQN_EXPERIMENT,),
    action_mode="discrete",
    gym_kwargs={"action_mode": "discrete", "discrete_set": "grid5"},
    env_overrides={"discrete_set": "grid5"},
    title="drone2d: our DQN vs SB3",
    plot_title="drone2d: TorchRL DQN (ours) vs SB3",
    notes=DQN_NOT_MIRRORED,
)
SB3_N_ENVS = 8


def sb3_sac_oursettings() -> SB3Agent:
    """SB3 SAC with our SAC's numbers, read from the composed config (conf/algo/sac.yaml)."""
    from stable_baselines3 import SAC

    from torchrl_nav.models.mlp import ACTIVATIONS

    sac = composed_config(["algo=sac"]).algo
    ours = dict(
        batch_size=sac.batch_size,
        learning_rate=sac.actor_lr,
        tau=sac.tau,
        gamma=sac.gamma,
        ent_coef=f"auto_{sac.alpha_init}",
        # one gradient step per round(1 / utd_ratio) env steps, as ours
        train_freq=max(1, round(1 / sac.utd_ratio) // SB3_N_ENVS),
        gradient_steps=1,
        learning_starts=sac.warmup_frames,
        buffer_size=sac.buffer_size,
        n_steps=sac.n_step,
        policy_kwargs=dict(net_arch=list(sac.hidden), activation_fn=ACTIVATIONS[sac.activation]),
    )
    return SB3Agent(SAC, n_envs=SB3_N_ENVS, kwargs=ours, reward_scale=sac.reward_scale)


def sb3_crossq_oursettings() -> SB3Agent:
    from sb3_contrib import CrossQ

    crossq = composed_config(["algo=crossq"]).algo
    kwargs = dict(
        batch_size=crossq.batch_size,
        learning_rate=crossq.actor_lr,
        gamma=crossq.gamma,
        ent_coef=f"auto_{crossq.alpha_init}",
        train_freq=round(1 / crossq.utd_ratio) // SB3_N_ENVS,
        gradient_steps=1,
        learning_starts=crossq.warmup_frames,
        buffer_size=300_000,
        policy_kwargs=dict(net_arch=dict(pi=list(crossq.hidden), qf=list(crossq.critic_hidden))),
    )
    return SB3Agent(CrossQ, n_envs=SB3_N_ENVS, kwargs=kwargs, reward_scale=crossq.reward_scale)


def runners(algo: str, args, seed: int = 0) -> tuple[Comparison, dict]:
    """The comparison and its agents' runners for ``--algo``, with ``seed``."""

    def ours(cmp, *train_args):
        extra = [*train_args, f"seed={seed}"]
        return lambda: run_ours(
            cmp, args.minutes, args.ours_eval_interval, extra=extra, stop_at_target=args.stop_at_target
        )

    def sb3(cmp, name, agent):
        return lambda: run_sb3(
            cmp, name, agent, args.minutes, args.eval_every, stop_at_target=args.stop_at_target, seed=seed
        )

    if algo == "sac":
        from stable_baselines3 import SAC

        return DRONE2D, {
            "ours": ours(DRONE2D),
            "ours_crossq": ours(DRONE2D, "algo=crossq"),
            "sb3_default": sb3(DRONE2D, "sb3_default", SB3Agent(SAC, n_envs=1, defaults=True)),
            "sb3_oursettings": sb3(DRONE2D, "sb3_oursettings", sb3_sac_oursettings()),
            "sb3_crossq": sb3(DRONE2D, "sb3_crossq", sb3_crossq_oursettings()),
        }
    dqn = sb3_dqn_oursettings(composed_config([DQN_EXPERIMENT]).algo, SB3_N_ENVS)
    return DRONE2D_DQN, {
        "ours": ours(DRONE2D_DQN),
        "sb3_oursettings": sb3(DRONE2D_DQN, "sb3_oursettings", dqn),
        # SAC plays the continuous env: its own comparison's evaluator, this table's row
        "sb3_sac_oursettings": sb3(DRONE2D, "sb3_sac_oursettings", sb3_sac_oursettings()),
    }


DEFAULT_AGENTS = {"sac": "ours,sb3_default,sb3_oursettings", "dqn": "ours,sb3_oursettings,sb3_sac_oursettings"}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algo", choices=("sac", "dqn"), default="sac", help="which comparison (see above)")
    p.add_argument("--minutes", type=float, default=6.0, help="wall-clock budget per agent")
    p.add_argument("--eval-every", type=float, default=25.0, help="SB3: seconds between evaluations")
    p.add_argument("--ours-eval-interval", type=int, default=10, help="ours: iterations (2048 frames) between evals")
    p.add_argument("--stop-at-target", action="store_true", help="end each agent at its first score >= 66")
    p.add_argument("--parallel", type=int, default=1, help="agents trained at a time (each single-threaded)")
    p.add_argument("--agents", default=None, help="comma-separated; default: all of the comparison's")
    p.add_argument("--seeds", default=None, help="comma-separated seeds: every agent once per seed, as <agent>_s<seed>")
    p.add_argument(
        "--tag",
        default="",
        help="suffix of the output files (<stem>_<tag>.*), to keep another study's results beside the default one's",
    )
    args = p.parse_args()
    seeds = [int(x) for x in args.seeds.split(",")] if args.seeds else None
    cmp, agents = runners(args.algo, args)
    if seeds:
        agents = {f"{name}_s{seed}": run for seed in seeds for name, run in runners(args.algo, args, seed)[1].items()}
    if args.tag:
        cmp = dataclasses.replace(cmp, stem=f"{cmp.stem}_{args.tag}")
    out = header(
        cmp,
        args.minutes,
        "20 games, seed 1000, deterministic policy",
        "python -m benchmarks.drone2d_vs_sb3 " + " ".join(sys.argv[1:]),
    )
    names = (args.agents or DEFAULT_AGENTS[args.algo]).split(",")
    if seeds:
        names = [f"{name}_s{seed}" for seed in seeds for name in names]
    print(compare(cmp, out, names, agents, parallel=args.parallel))


if __name__ == "__main__":
    main()
