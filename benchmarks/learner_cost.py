"""Learner cost: milliseconds per gradient update, ours against Stable-Baselines3's ``train()`` and a
plain-PyTorch floor of the same maths, on the same networks and batch, in one process.

At one update per 16 env steps the off-policy runs are bound by their updates (drone2d steps 68k frames
per second batched; an update costs milliseconds), so this table says where their wall-clock goes.

Rows, per algorithm and batch size (drone2d's observation and action sizes, the algo's own config):

- ours: the agent's real update step (``OffPolicyAgent.gradient_step``: replay sample, TorchRL loss
  forward, backward with the finite checks and clipping, Adam, target update; ``PPOAgent.minibatch_step``
  for one PPO minibatch, its indexing included), timed whole and, in a second pass, phase by phase;
- sb3: SB3's ``train(gradient_steps=1)`` as SB3 runs it at our settings (one call per gradient step; DQN's
  soft target update, which SB3 does outside train(), added); PPO: ``train()`` over a filled rollout buffer
  of 4 minibatches, divided by 4; CrossQ is sb3-contrib's;
- floor: the same losses written directly in PyTorch (index a tensor for the sample, one Adam with
  ``foreach``, ``torch._foreach_lerp_`` for the targets): what eager PyTorch costs without a framework.

Each row is warmed up, then timed in repeats taken round-robin over the rows (the best repeat is kept);
``--threads`` sets torch's intra-op threads for every row.

    python -m benchmarks.learner_cost                       # every algorithm at the batch sizes in use
    python -m benchmarks.learner_cost --algos sac --batch-sizes 512,2048,4096 --threads 2
    python -m benchmarks.learner_cost --quick               # a smoke test (the suite runs it)
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from benchmarks.harness import Bench, bench_result, composed_config, machine_info, time_once, warm_up

ALGOS = ("sac", "crossq", "dqn", "ddpg", "ppo")
SB3_N_ENVS = 8
FILL_FRAMES = 64 * 100  # replay rows before timing (64 envs x 100 steps)
PPO_BATCH = 16384  # conf/algo/ppo.yaml's frames_per_batch: the minibatches are drawn from it


# ---- ours ------------------------------------------------------------------------


def ours_config(algo: str, batch_size: int | None, compiled: bool = False):
    overrides = [f"algo={algo}"] + (["algo.compile=true"] if compiled else [])
    if batch_size is not None:
        overrides.append(f"algo.{'minibatch_size' if algo == 'ppo' else 'batch_size'}={batch_size}")
    return composed_config(overrides)


def build_ours(algo: str, batch_size: int | None, compiled: bool = False):
    """(agent, step(clock)): our agent, its buffer or PPO batch filled from env rollouts, and its update step
    (``compiled``: with ``algo.compile=true``, compiled by its first call, which is timed here)."""
    import torch
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from torchrl_nav.algos import make_agent
    from torchrl_nav.algos.base import scaled_reward
    from torchrl_nav.envs.builder import make_env

    cfg = ours_config(algo, batch_size, compiled)
    env = make_env(cfg.env, 64, 0, action_mode="discrete" if algo == "dqn" else "continuous")
    torch.manual_seed(0)
    agent = make_agent(cfg.algo, env)
    if algo != "ppo":
        with torch.no_grad():
            rollout = env.rollout(FILL_FRAMES // 64, break_when_any_done=False)
        agent.buffer.extend(agent.n_step(rollout).reshape(-1))
        stream = agent.samples(10**9)
        step = lambda clock=lambda phase: None: agent.gradient_step(next(stream), clock)  # noqa: E731
        t0 = time.perf_counter()
        step()
        agent.first_step_s = time.perf_counter() - t0
        return agent, step
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        rollout = env.rollout(PPO_BATCH // 64, agent.policy, break_when_any_done=False)
        flat = agent.advantage(scaled_reward(rollout, cfg.algo.reward_scale)).reshape(-1)
        flat = flat.select(*agent.loss_keys, strict=False)  # as PPOAgent.update
    size = int(cfg.algo.minibatch_size)

    def minibatch(clock=lambda phase: None):
        mb = flat[torch.randint(flat.numel(), (size,))]
        clock("minibatch index")
        return agent.minibatch_step(mb, clock)

    return agent, minibatch


class PhaseClock:
    """``clock(phase)`` adds the time since the previous call to ``phase``."""

    def __init__(self):
        self.totals: dict[str, float] = {}
        self.last = time.perf_counter()

    def __call__(self, phase: str) -> None:
        now = time.perf_counter()
        self.totals[phase] = self.totals.get(phase, 0.0) + now - self.last
        self.last = now


def phases(step: Callable, n: int) -> dict[str, float]:
    """Milliseconds per update in each phase of ``step``, over ``n`` updates."""
    clock = PhaseClock()
    for _ in range(n):
        clock.last = time.perf_counter()
        step(clock)
    return {k: 1e3 * v / n for k, v in clock.totals.items()}


# ---- Stable-Baselines3 -----------------------------------------------------------


def gym_env(algo: str):
    """drone2d as a Gymnasium env, in the action space ``algo`` trains on."""
    import gymnasium

    import torchrl_nav  # noqa: F401  (registers the Gymnasium ids)

    return gymnasium.make("torchrl_nav/Drone2D-v0", **({"action_mode": "discrete"} if algo == "dqn" else {}))


def sb3_env(algo: str):
    from stable_baselines3.common.vec_env import DummyVecEnv

    return DummyVecEnv([lambda: gym_env(algo)] * SB3_N_ENVS)


def _fill_replay(model, venv, frames: int) -> None:
    """Random transitions of the env's shapes into an off-policy SB3 model's buffer."""
    rng = np.random.default_rng(0)
    obs_shape = venv.observation_space.shape
    for _ in range(frames // SB3_N_ENVS):
        obs = rng.standard_normal((SB3_N_ENVS, *obs_shape)).astype(np.float32)
        nxt = rng.standard_normal((SB3_N_ENVS, *obs_shape)).astype(np.float32)
        action = np.array([venv.action_space.sample() for _ in range(SB3_N_ENVS)])
        reward = rng.standard_normal(SB3_N_ENVS).astype(np.float32)
        done = rng.random(SB3_N_ENVS) < 0.01
        model.replay_buffer.add(obs, nxt, action, reward, done, [{} for _ in range(SB3_N_ENVS)])


def build_sb3(algo: str, cfg) -> Callable[[], None]:
    """SB3's update step for ``algo`` with our config's numbers and networks."""
    import torch
    from stable_baselines3 import DDPG, DQN, PPO, SAC
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.utils import polyak_update

    from torchrl_nav.models.mlp import ACTIVATIONS

    a = cfg.algo
    venv = sb3_env(algo)
    net = dict(net_arch=list(a.hidden), activation_fn=ACTIVATIONS[a.activation])
    common = dict(gamma=a.gamma, seed=0, device="cpu", verbose=0)
    if algo == "ppo":
        model = PPO(
            "MlpPolicy",
            venv,
            n_steps=PPO_BATCH // SB3_N_ENVS,
            batch_size=int(a.minibatch_size),
            n_epochs=1,
            learning_rate=a.lr,
            gae_lambda=a.gae_lambda,
            clip_range=a.clip_epsilon,
            ent_coef=a.entropy_coeff,
            vf_coef=a.critic_coeff,
            max_grad_norm=a.grad_clip,
            policy_kwargs=net,
            **common,
        )
        _fill_rollout(model, venv)
    else:
        off = dict(batch_size=int(a.batch_size), buffer_size=FILL_FRAMES * 2, learning_starts=0, **common)
        if algo == "sac":
            model = SAC(
                "MlpPolicy", venv, learning_rate=a.actor_lr, tau=a.tau, ent_coef=f"auto_{a.alpha_init}",
                policy_kwargs=net, **off,
            )  # fmt: skip
        elif algo == "crossq":
            from sb3_contrib import CrossQ

            model = CrossQ(
                "MlpPolicy", venv, learning_rate=a.actor_lr, ent_coef=f"auto_{a.alpha_init}", policy_delay=1,
                policy_kwargs=dict(net_arch=dict(pi=list(a.hidden), qf=list(a.critic_hidden)),
                                   activation_fn=ACTIVATIONS[a.activation]),
                **off,
            )  # fmt: skip
        elif algo == "ddpg":
            model = DDPG("MlpPolicy", venv, learning_rate=a.actor_lr, tau=a.tau, policy_kwargs=net, **off)
        else:
            model = DQN(
                "MlpPolicy", venv, learning_rate=a.lr, tau=a.tau, max_grad_norm=a.grad_clip or math.inf,
                policy_kwargs=net, **off,
            )  # fmt: skip
        _fill_replay(model, venv, FILL_FRAMES)
    model.set_logger(configure(None, []))
    if algo == "ppo":
        return model.train
    if algo == "dqn":
        online, target = list(model.q_net.parameters()), list(model.q_net_target.parameters())

        def dqn_step():
            model.train(gradient_steps=1, batch_size=int(a.batch_size))
            with torch.no_grad():
                polyak_update(online, target, a.tau)

        return dqn_step
    return lambda: model.train(gradient_steps=1, batch_size=int(a.batch_size))


def _fill_rollout(model, venv) -> None:
    import torch

    rng = np.random.default_rng(0)
    buf = model.rollout_buffer
    buf.reset()
    shape = venv.observation_space.shape
    for _ in range(buf.buffer_size):
        obs = torch.as_tensor(rng.standard_normal((SB3_N_ENVS, *shape)), dtype=torch.float32)
        with torch.no_grad():
            actions, values, log_probs = model.policy(obs)
        buf.add(
            obs.numpy(),
            actions.numpy(),
            rng.standard_normal(SB3_N_ENVS).astype(np.float32),
            rng.random(SB3_N_ENVS) < 0.01,
            values,
            log_probs,
        )
    buf.compute_returns_and_advantage(last_values=torch.zeros(SB3_N_ENVS, 1), dones=np.zeros(SB3_N_ENVS))


# ---- the plain-PyTorch floor --------------------------------------------------------


def build_floor(algo: str, cfg) -> Callable[[], None]:
    """The update of ``algo`` in plain eager PyTorch: the cost with no framework around the maths."""
    import torch
    import torch.nn.functional as F
    from torch import nn

    from torchrl_nav.models.mlp import ACTIVATIONS

    a = cfg.algo
    torch.manual_seed(0)
    n_obs, n_act = _drone2d_sizes(algo)
    act = ACTIVATIONS[a.activation]

    def mlp(n_in, n_out, hidden=a.hidden):
        layers, width = [], n_in
        for h in hidden:
            layers += [nn.Linear(width, h), act()]
            width = h
        return nn.Sequential(*layers, nn.Linear(width, n_out))

    n = FILL_FRAMES if algo != "ppo" else PPO_BATCH
    data = {
        "obs": torch.randn(n, n_obs),
        "next_obs": torch.randn(n, n_obs),
        "reward": torch.randn(n, 1),
        "done": (torch.rand(n, 1) < 0.01).float(),
        "action": torch.randint(n_act, (n,)) if algo == "dqn" else torch.rand(n, n_act) * 2 - 1,
    }
    size = int(a.minibatch_size if algo == "ppo" else a.batch_size)
    gamma = float(a.gamma)

    def sample():
        idx = torch.randint(n, (size,))
        return {k: v[idx] for k, v in data.items()}

    def soft_update(targets, sources, tau):
        with torch.no_grad():
            torch._foreach_lerp_(targets, sources, tau)

    def adam(params, lr):
        return torch.optim.Adam(params, lr=lr, foreach=True)

    def tanh_normal(out, noise=True):
        mu, raw = out.chunk(2, -1)
        std = F.softplus(raw) + 1e-4
        u = mu + std * torch.randn_like(mu) if noise else mu
        a_ = torch.tanh(u)
        logp = (-0.5 * ((u - mu) / std) ** 2 - std.log() - 0.9189385).sum(-1)
        return a_, logp - torch.log1p(-a_.pow(2) + 1e-6).sum(-1)

    if algo in ("sac", "crossq"):
        actor = mlp(n_obs, 2 * n_act)
        qs = [mlp(n_obs + n_act, 1) for _ in range(2)]
        q_targets = [copy.deepcopy(q) for q in qs]
        log_alpha = torch.tensor(math.log(a.alpha_init), requires_grad=True)
        q_params = [p for q in qs for p in q.parameters()]
        target_params = [p for q in q_targets for p in q.parameters()]
        opt = adam([*actor.parameters(), *q_params, log_alpha], a.actor_lr)

        def sac_step():
            b = sample()
            alpha = log_alpha.exp().detach()
            with torch.no_grad():
                a2, logp2 = tanh_normal(actor(b["next_obs"]))
                x2 = torch.cat([b["next_obs"], a2], -1)
                q_next = torch.min(q_targets[0](x2), q_targets[1](x2)).squeeze(-1) - alpha * logp2
                y = b["reward"].squeeze(-1) + gamma * (1 - b["done"].squeeze(-1)) * q_next
            a_pi, logp = tanh_normal(actor(b["obs"]))
            x_pi = torch.cat([b["obs"], a_pi], -1)
            actor_loss = (alpha * logp - torch.min(qs[0](x_pi), qs[1](x_pi)).squeeze(-1)).mean()
            alpha_loss = -(log_alpha * (logp.detach() - n_act)).mean()
            opt.zero_grad(set_to_none=True)
            (actor_loss + alpha_loss).backward()
            for p in q_params:  # the actor's loss moves the actor only
                p.grad = None
            x = torch.cat([b["obs"], b["action"]], -1)
            q_loss = sum(F.mse_loss(q(x).squeeze(-1), y) for q in qs)
            q_loss.backward()
            opt.step()
            soft_update(target_params, q_params, a.tau)

        return sac_step
    if algo == "dqn":
        q = mlp(n_obs, n_act)
        q_target = copy.deepcopy(q)
        params, target_params = list(q.parameters()), list(q_target.parameters())
        opt = adam(params, a.lr)

        def dqn_step():
            b = sample()
            with torch.no_grad():
                best = q(b["next_obs"]).argmax(-1, keepdim=True)  # double DQN: the online net picks
                q_next = q_target(b["next_obs"]).gather(-1, best).squeeze(-1)
                y = b["reward"].squeeze(-1) + gamma * (1 - b["done"].squeeze(-1)) * q_next
            pred = q(b["obs"]).gather(-1, b["action"].unsqueeze(-1)).squeeze(-1)
            loss = F.mse_loss(pred, y) if a.loss_function == "l2" else F.smooth_l1_loss(pred, y)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, a.grad_clip or math.inf, foreach=True)
            opt.step()
            soft_update(target_params, params, a.tau)

        return dqn_step
    if algo == "ddpg":
        actor, critic = nn.Sequential(mlp(n_obs, n_act), nn.Tanh()), mlp(n_obs + n_act, 1)
        actor_t, critic_t = copy.deepcopy(actor), copy.deepcopy(critic)
        params = [*actor.parameters(), *critic.parameters()]
        target_params = [*actor_t.parameters(), *critic_t.parameters()]
        critic_params = list(critic.parameters())
        opt = adam(params, a.actor_lr)

        def ddpg_step():
            b = sample()
            with torch.no_grad():
                q_next = critic_t(torch.cat([b["next_obs"], actor_t(b["next_obs"])], -1)).squeeze(-1)
                y = b["reward"].squeeze(-1) + gamma * (1 - b["done"].squeeze(-1)) * q_next
            actor_loss = -critic(torch.cat([b["obs"], actor(b["obs"])], -1)).mean()
            opt.zero_grad(set_to_none=True)
            actor_loss.backward()
            for p in critic_params:
                p.grad = None
            F.mse_loss(critic(torch.cat([b["obs"], b["action"]], -1)).squeeze(-1), y).backward()
            opt.step()
            soft_update(target_params, params, a.tau)

        return ddpg_step
    # ppo: one minibatch of the clipped objective (tanh-normal policy), value loss and entropy bonus
    actor, critic = mlp(n_obs, 2 * n_act), mlp(n_obs, 1)
    params = [*actor.parameters(), *critic.parameters()]
    opt = adam(params, a.lr)
    data["old_logp"] = torch.randn(n) * 0.1
    data["advantage"] = torch.randn(n)
    data["value_target"] = torch.randn(n)

    def ppo_step():
        b = sample()
        mu, raw = actor(b["obs"]).chunk(2, -1)
        std = F.softplus(raw) + 1e-4
        act_ = b["action"].clamp(-0.999, 0.999)
        u = torch.atanh(act_)
        logp = ((-0.5 * ((u - mu) / std) ** 2 - std.log() - 0.9189385) - torch.log1p(-act_.pow(2))).sum(-1)
        adv = b["advantage"]
        adv = (adv - adv.mean()) / adv.std().clamp_min(1e-6)
        ratio = (logp - b["old_logp"]).exp()
        eps = a.clip_epsilon
        objective = -torch.min(ratio * adv, ratio.clamp(1 - eps, 1 + eps) * adv).mean()
        _, logp_sample = tanh_normal(torch.cat([mu, raw], -1))  # one-sample entropy, as TorchRL's
        value_loss = a.critic_coeff * F.mse_loss(critic(b["obs"]).squeeze(-1), b["value_target"])
        loss = objective + value_loss - a.entropy_coeff * (-logp_sample).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, a.grad_clip or math.inf, foreach=True)
        opt.step()

    return ppo_step


def _drone2d_sizes(algo: str) -> tuple[int, int]:
    """(observation width, action width or number of discrete actions) of the env ``algo`` trains on."""
    env = gym_env(algo)
    n_act = env.action_space.n if algo == "dqn" else env.action_space.shape[0]
    return int(env.observation_space.shape[0]), int(n_act)


# ---- the run -------------------------------------------------------------------------


def run(
    algos, batch_sizes, threads: int, target_s: float, warm_s: float, repeats: int, phase_updates: int, compiled: bool
) -> dict:
    import torch

    torch.set_num_threads(threads)
    rows: list[tuple[str, int | None, str, Bench]] = []
    ours_steps, compile_s = {}, {}
    for algo in algos:
        for batch in batch_sizes.get(algo, [None]):
            cfg = ours_config(algo, batch)
            size = int(cfg.algo.minibatch_size if algo == "ppo" else cfg.algo.batch_size)
            agent, step = build_ours(algo, batch)
            ours_steps[(algo, size, "ours")] = step
            per_call = 4 if algo == "ppo" else 1  # SB3's PPO train() is 4 minibatches here
            rows.append((algo, size, "ours", Bench(f"{algo}/{size}/ours", "ours", 1, lambda k, s=step: _loop(s, k), 1)))
            if compiled and algo != "ppo":
                agent, step = build_ours(algo, batch, compiled=True)
                ours_steps[(algo, size, "ours_compiled")] = step
                compile_s[(algo, size)] = agent.first_step_s
                rows.append(
                    (
                        algo,
                        size,
                        "ours_compiled",
                        Bench(f"{algo}/{size}/oc", "ours", 1, lambda k, s=step: _loop(s, k), 1),
                    )
                )
            rows.append(
                (algo, size, "sb3", Bench(f"{algo}/{size}/sb3", "sb3", 1, _calls(build_sb3(algo, cfg)), per_call))
            )
            if algo != "crossq":
                rows.append(
                    (algo, size, "floor", Bench(f"{algo}/{size}/floor", "floor", 1, _calls(build_floor(algo, cfg)), 1))
                )
    for *_, bench in rows:
        warm_up(bench, target_s, warm_s)
    for _ in range(repeats):
        for *_, bench in rows:
            time_once(bench)
    results: dict = {}
    for algo, size, who, bench in rows:
        r = bench_result(bench)
        entry = results.setdefault(f"{algo}/{size}", {"algo": algo, "batch_size": size})
        entry[f"{who}_ms"] = 1e3 / r["steps_per_s"]
        entry[f"{who}_ms_repeats"] = [1e3 / x for x in r["steps_per_s_repeats"]]
    for (algo, size, who), step in ours_steps.items():
        entry = results[f"{algo}/{size}"]
        entry[f"{who}_phases_ms"] = phases(step, phase_updates)
        entry[f"{who}_over_sb3"] = entry[f"{who}_ms"] / entry["sb3_ms"]
        if "floor_ms" in entry:
            entry[f"{who}_over_floor"] = entry[f"{who}_ms"] / entry["floor_ms"]
            entry["sb3_over_floor"] = entry["sb3_ms"] / entry["floor_ms"]
        if (algo, size) in compile_s:
            entry["compile_s"] = compile_s[(algo, size)]
    return results


def _loop(step, k):
    for _ in range(k):
        step()


def _calls(fn):
    return lambda k: [fn() for _ in range(k)]


HEADER = [
    "algo",
    "batch",
    "ours ms",
    "sb3 ms",
    "floor ms",
    "ours / sb3",
    "ours / floor",
    "ours: where the time goes (ms)",
]


def table_rows(results: dict) -> list[list[str]]:
    """One row per algorithm, batch size and our variant (eager, compiled)."""
    rows = []
    for e in results.values():
        for who in ("ours", "ours_compiled"):
            if f"{who}_ms" not in e:
                continue
            parts = ", ".join(f"{k} {v:.2f}" for k, v in e[f"{who}_phases_ms"].items())
            floor = f"{e['floor_ms']:.2f}" if "floor_ms" in e else "-"
            over_floor = f"{e[who + '_over_floor']:.2f}" if who + "_over_floor" in e else "-"
            name = e["algo"] + (f" (compiled: {e['compile_s']:.0f} s first update)" if who == "ours_compiled" else "")
            rows.append(
                [name, str(e["batch_size"]), f"{e[who + '_ms']:.2f}", f"{e['sb3_ms']:.2f}", floor]
                + [f"{e[who + '_over_sb3']:.2f}", over_floor, parts]
            )
    return rows


def method(meta: dict) -> str:
    return (
        f"drone2d's sizes; {meta['threads']} torch thread(s); best of {meta['repeats']} round-robin repeats. "
        "ours: the agent's own update step; sb3: Stable-Baselines3's train() (CrossQ: sb3-contrib's); floor: "
        "the same maths in plain eager PyTorch. PPO: one minibatch"
    )


def markdown(results: dict, meta: dict) -> str:
    lines = ["# Learner cost: milliseconds per gradient update", "", method(meta) + ".", ""]
    lines += ["| " + " | ".join(HEADER) + " |", "|---|" + "---:|" * (len(HEADER) - 2) + "---|"]
    lines += ["| " + " | ".join(row) + " |" for row in table_rows(results)]
    lines += ["", f"Machine: {meta['machine']['cpu_model']}, load {meta['machine']['loadavg_start']}.", ""]
    lines.append(f"Command: `{meta['command']}`")
    return "\n".join(lines) + "\n"


def parse_batch_sizes(text: str | None, algos) -> dict:
    if not text:
        return {}
    sizes = [int(x) for x in text.split(",")]
    return {algo: sizes for algo in algos}


def main(argv=None):
    import sys

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algos", default=",".join(ALGOS))
    p.add_argument("--batch-sizes", default=None, help="comma-separated; default: each algo's configured size")
    p.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    p.add_argument("--compile", action="store_true", help="also time our off-policy updates with algo.compile=true")
    p.add_argument("--quick", action="store_true", help="short timings, for a smoke test")
    p.add_argument("--out", default="benchmarks/results")
    p.add_argument("--tag", default="", help="suffix of the output files")
    args = p.parse_args(argv)
    algos = [a for a in args.algos.split(",") if a]
    for a in algos:
        if a not in ALGOS:
            p.error(f"--algos: {a!r} is not one of {', '.join(ALGOS)}")
    os.environ.setdefault("RL_WARNINGS", "False")
    machine = machine_info()
    timing = dict(target_s=0.05, warm_s=0.05, repeats=2, phase_updates=5) if args.quick else dict(
        target_s=1.0, warm_s=1.0, repeats=5, phase_updates=200
    )  # fmt: skip
    results = run(algos, parse_batch_sizes(args.batch_sizes, algos), args.threads, compiled=args.compile, **timing)
    meta = {
        "machine": machine,
        "loadavg_end": list(os.getloadavg()),
        "threads": args.threads,
        "quick": args.quick,
        "compile": args.compile,
        "command": "python -m benchmarks.learner_cost " + " ".join(sys.argv[1:] if argv is None else argv),
        **timing,
    }
    text = markdown(results, meta)
    print(text)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "learner_cost" + (f"_{args.tag}" if args.tag else "")
    (out / f"{stem}.json").write_text(json.dumps({"meta": meta, "results": results}, indent=2) + "\n")
    (out / f"{stem}.md").write_text(text)


if __name__ == "__main__":
    main()
