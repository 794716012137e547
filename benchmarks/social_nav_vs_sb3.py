"""social_nav: our TorchRL PPO vs Stable-Baselines3 PPO under the same wall-clock budget.

Each agent trains for ``--minutes`` of wall time (one after the other, so each gets the
same machine) and is scored periodically on the same 100 test episodes (evaluation seed
1000, the final scene: 7 obstacles, 3 people) by ``torchrl_nav.evaluation.evaluate``, the episodes
and count our train.py evaluates on (eval.episodes of the experiment).  The score is the
success rate; the target is the paper's plain-PPO test result, 70% success.

1. ours: ``launch/train.py experiment=social_nav_ppo`` (subprocess, torch_threads=1): 64 envs
   in one MuJoCo batch x 128 steps (8192 frames per batch), 4 epochs of minibatch 2048,
   lr 3e-4, gamma 0.99, GAE lambda 0.95, clip 0.2, entropy 0.001, critic 0.5, grad norm 1.0,
   separate tanh [128, 128] actor and critic, reward x 0.1, a Gaussian with a state-independent
   std clipped to [-1, 1] by the env (algo.distribution=normal, as SB3's);
2. sb3_default: ``PPO("MlpPolicy", DummyVecEnv of 8 envs)`` at SB3's defaults (2048 steps per
   env = 16384 per rollout, batch 64, 10 epochs, lr 3e-4, gamma 0.99, lambda 0.95, clip 0.2,
   no entropy bonus, vf 0.5, grad norm 0.5, tanh [64, 64], orthogonal init), raw reward;
3. sb3_oursettings: the same numbers as ours, read from the composed config (conf/algo/ppo.yaml
   + conf/experiment/social_nav_ppo.yaml): DummyVecEnv of 64 envs x n_steps 128, batch 2048,
   n_epochs 4, the same lr, gamma, lambda, clip, entropy, vf and grad-norm coefficients,
   net_arch pi/vf [128, 128] tanh, PyTorch's default init (ortho_init=False) and Adam eps
   1e-8 as ours, reward x 0.1 by a TransformReward wrapper;
4. ours_fast: ``launch/train.py experiment=social_nav_ppo_fast``, ours with 10 epochs of minibatch 512
   (160 gradient steps per batch instead of 16), everything else as ours.

What SB3 cannot mirror (NOT_MIRRORED, also under the markdown table): GAE recomputed before every
epoch (SB3: once per rollout) and one batched MuJoCo simulation (SB3: 64 one-sim envs in turn); the
action distribution is the same kind (a clipped Gaussian with a state-independent std).

Wall time counts everything after the agent's start, evaluations included (ours
evaluates inline in train.py, so SB3's evaluations are counted too).

    python -m benchmarks.social_nav_vs_sb3 --minutes 10

``--frames``, ``--num-envs`` and ``--eval-episodes`` make tiny runs (the smoke test); the
defaults are the experiment's.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from benchmarks.harness import composed_config
from benchmarks.vs_sb3_common import RESULTS, Comparison, SB3Agent, compare, header, run_ours, run_sb3

EXPERIMENT = "experiment=social_nav_ppo"
FAST_EXPERIMENT = "experiment=social_nav_ppo_fast"  # 10 epochs of minibatch 512: more updates per frame
ENV_CONF = "conf/env/social_nav.yaml"
TARGET = 0.70  # docs/papers/social_nav.md: "PPO 70% success" on the test episodes
NOT_MIRRORED = (
    "Action distribution: both are Gaussians with a state-independent log-std (initial std 1) whose samples "
    "the env clips to [-1, 1] (ours: experiment=social_nav_ppo sets algo.distribution=normal, TorchRL's "
    "IndependentNormal with tensordict's AddStateIndependentNormalScale); both use the exact entropy.",
    "Advantages: ours recomputes GAE and the value targets with the current critic before every epoch; "
    "SB3 computes them once per rollout.",
    "Envs: ours steps all its sims together in one MuJoCo batch (all cores); SB3's DummyVecEnv steps as many "
    "one-sim Gymnasium envs (the same task code) one after another. Training episodes differ (other "
    "random streams); the evaluation episodes are the same.",
)


def our_config(overrides: list[str]):
    """The config ``launch/train.py experiment=social_nav_ppo <overrides>`` runs, resolved."""
    return composed_config([EXPERIMENT, *overrides])


def size_overrides(num_envs: int | None) -> list[str]:
    """train.py overrides for ``num_envs`` envs keeping the experiment's rollout length and
    minibatches per epoch (empty: the experiment as it is)."""
    if num_envs is None:
        return []
    base = our_config([])
    rollout = base.algo.frames_per_batch // base.env.num_envs
    minibatches = base.algo.frames_per_batch // base.algo.minibatch_size
    fpb = num_envs * rollout
    return [
        f"env.num_envs={num_envs}",
        f"algo.frames_per_batch={fpb}",
        f"algo.minibatch_size={max(fpb // minibatches, 1)}",
    ]


def comparison(episodes: int, eval_seed: int, target: float = TARGET, stem: str = "social_nav_vs_sb3") -> Comparison:
    from omegaconf import OmegaConf

    from torchrl_nav.config import task_overrides

    env_cfg = OmegaConf.load(Path(__file__).resolve().parents[1] / ENV_CONF)
    return Comparison(
        stem=stem,
        env_conf=ENV_CONF,
        gym_id="torchrl_nav/SocialNav-v0",
        train_args=(EXPERIMENT,),
        metric="success",
        point_key="success",
        target=target,
        target_tag="target",
        episodes=episodes,
        eval_seed=eval_seed,
        title="social_nav: ours vs SB3 PPO",
        what=f"Success rate on the same {episodes} test episodes (seed {eval_seed}; 7 obstacles, 3 people), 95% CI",
        target_text=f"{target:.2f} success",
        plot_title="social_nav: TorchRL PPO (ours) vs SB3 PPO",
        ylabel=f"success rate ({episodes} episodes)",
        target_label=f"paper PPO ({TARGET:.2f})" if target == TARGET else f"target ({target:.2f})",
        digits=2,
        gym_kwargs=task_overrides(env_cfg),  # the config's task, not only the dataclass defaults
        notes=NOT_MIRRORED,
    )


def sb3_oursettings(algo_cfg, num_envs: int) -> SB3Agent:
    """SB3 PPO with our PPO's numbers, as far as SB3 can express them."""
    from stable_baselines3 import PPO

    from torchrl_nav.models.mlp import ACTIVATIONS

    hidden = list(algo_cfg.hidden)
    kwargs = dict(
        n_steps=algo_cfg.frames_per_batch // num_envs,
        batch_size=algo_cfg.minibatch_size,
        n_epochs=algo_cfg.epochs,
        learning_rate=algo_cfg.lr,
        gamma=algo_cfg.gamma,
        gae_lambda=algo_cfg.gae_lambda,
        clip_range=algo_cfg.clip_epsilon,
        ent_coef=algo_cfg.entropy_coeff,
        vf_coef=algo_cfg.critic_coeff,
        max_grad_norm=algo_cfg.grad_clip,
        normalize_advantage=True,
        policy_kwargs=dict(
            net_arch=dict(pi=hidden, vf=hidden),
            activation_fn=ACTIVATIONS[algo_cfg.activation],
            ortho_init=False,  # ours keeps PyTorch's default init
            optimizer_kwargs=dict(eps=1e-8),
        ),
    )  # torch's Adam default, as ours (SB3: 1e-5)
    return SB3Agent(PPO, n_envs=num_envs, kwargs=kwargs, reward_scale=float(algo_cfg.reward_scale))


def sb3_agents(cfg) -> dict[str, SB3Agent]:
    from stable_baselines3 import PPO

    return {
        "sb3_default": SB3Agent(PPO, n_envs=8, defaults=True),
        "sb3_oursettings": sb3_oursettings(cfg.algo, int(cfg.env.num_envs)),
    }


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=10.0, help="wall-clock budget per agent")
    p.add_argument("--eval-every", type=float, default=20.0, help="SB3: seconds between evaluations")
    p.add_argument(
        "--ours-eval-interval",
        type=int,
        default=5,
        help="ours: iterations (8192 frames at the experiment's size) between evals",
    )
    p.add_argument("--agents", default="ours,sb3_default,sb3_oursettings")
    p.add_argument("--frames", type=int, default=None, help="also stop each agent at this many env steps")
    p.add_argument(
        "--num-envs",
        type=int,
        default=None,
        help="ours and sb3_oursettings: envs (rollout length and minibatches per epoch kept); "
        "default the experiment's 64",
    )
    p.add_argument("--eval-episodes", type=int, default=None, help="default the experiment's eval.episodes (100)")
    p.add_argument("--out", type=Path, default=RESULTS, help="folder for social_nav_vs_sb3.{json,md,png}")
    p.add_argument("--target", type=float, default=TARGET, help="success to time each agent to (the paper's 0.70)")
    p.add_argument("--stop-at-target", action="store_true", help="end each agent at its first score >= --target")
    p.add_argument("--tag", default="", help="suffix of the output files (social_nav_vs_sb3_<tag>.*)")
    return p.parse_args(argv)


def main(argv=None) -> str:
    args = parse_args(argv)
    extra = size_overrides(args.num_envs)
    if args.eval_episodes is not None:
        extra.append(f"eval.episodes={args.eval_episodes}")
    cfg = our_config(extra)
    stem = "social_nav_vs_sb3" + (f"_{args.tag}" if args.tag else "")
    cmp = comparison(int(cfg.eval.episodes), int(cfg.eval.seed), args.target, stem)
    shown = sys.argv[1:] if argv is None else list(argv)
    out = header(
        cmp,
        args.minutes,
        f"{cmp.episodes} test episodes, seed {cmp.eval_seed}, deterministic policy, success rate",
        "python -m benchmarks.social_nav_vs_sb3 " + " ".join(map(str, shown)),
    )
    stops = args.stop_at_target
    fast = dataclasses.replace(cmp, train_args=(FAST_EXPERIMENT,))
    runners = {
        "ours": lambda: run_ours(cmp, args.minutes, args.ours_eval_interval, args.frames, extra, stop_at_target=stops),
        "ours_fast": lambda: run_ours(
            fast, args.minutes, args.ours_eval_interval, args.frames, extra, stop_at_target=stops
        ),
    }
    for name, agent in sb3_agents(cfg).items():
        runners[name] = lambda name=name, agent=agent: run_sb3(
            cmp, name, agent, args.minutes, args.eval_every, args.frames, stop_at_target=stops
        )
    table = compare(cmp, out, args.agents.split(","), runners, args.out)
    print(table)
    return table


if __name__ == "__main__":
    main()
