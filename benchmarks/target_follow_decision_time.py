"""Decision time of target_follow actors on this CPU: batch 1, median of 1000 forward passes.

    python -m benchmarks.target_follow_decision_time [--calls 1000] [--threads 1] [--out benchmarks/results]

The paper reports 0.04 s per decision for its actor; this times the same architecture
(``algo.model=paper``) and our default actor, built from the env's specs, in eval mode under
``torch.no_grad()``, after 50 warm-up calls; and the time of one DDPG gradient update of the
paper-sized networks at its batch of 200.  Writes ``target_follow_decision_time.json`` / ``.md``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks.harness import machine_info

REPO = Path(__file__).resolve().parents[1]


def actor_of(model: str, hidden: list[int]):
    from omegaconf import OmegaConf

    from torchrl_nav.algos import make_agent
    from torchrl_nav.envs.batched import BatchedMujocoEnv
    from torchrl_nav.envs.builder import make_task

    cfg = OmegaConf.load(REPO / "conf" / "algo" / "ddpg.yaml")
    cfg.model, cfg.hidden = model, hidden
    env = BatchedMujocoEnv(make_task({"name": "target_follow"}, num_envs=1, seed=0, nthread=1))
    agent = make_agent(cfg, env)
    return agent.eval_policy.eval(), env


def time_actor(actor, env, calls: int) -> dict:
    td = env.reset()
    with torch.no_grad():
        for _ in range(50):
            actor(td)
        seconds = []
        for _ in range(calls):
            t = time.perf_counter()
            actor(td)
            seconds.append(time.perf_counter() - t)
    s = np.asarray(seconds) * 1e3
    params = sum(p.numel() for p in actor.parameters())
    return {"median_ms": float(np.median(s)), "p90_ms": float(np.percentile(s, 90)), "params": int(params)}


def time_paper_update(updates: int = 5) -> float:
    """Seconds per DDPG gradient update of the paper-sized networks at the paper's batch of 200."""
    from omegaconf import OmegaConf

    from torchrl_nav.algos import make_agent
    from torchrl_nav.envs.batched import BatchedMujocoEnv
    from torchrl_nav.envs.builder import make_task

    cfg = OmegaConf.load(REPO / "conf" / "algo" / "ddpg.yaml")
    cfg.model, cfg.batch_size, cfg.warmup_frames, cfg.buffer_size = "paper", 200, 0, 4096
    env = BatchedMujocoEnv(make_task({"name": "target_follow", "observation": "paper"}, num_envs=64, seed=0, nthread=1))
    cfg.utd_ratio = updates / env.task.num_envs  # one collected step of 64 envs -> ``updates`` updates
    agent = make_agent(cfg, env)
    data = env.rollout(2, break_when_any_done=False)
    agent.update(data[:, :1])  # warm-up (first allocations)
    t = time.perf_counter()
    agent.update(data[:, 1:])
    return (time.perf_counter() - t) / updates


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=1000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    rows = {}
    for name, model, hidden in (("paper", "paper", [128, 128]), ("default", "default", [128, 128])):
        actor, env = actor_of(model, hidden)
        rows[name] = time_actor(actor, env, args.calls)
    update_s = time_paper_update()
    result = {
        "machine": machine_info(),
        "config": vars(args),
        "rows": rows,
        "paper_ms": 40.0,
        "paper_ddpg_update_s_batch200": update_s,
    }
    lines = [
        "# target_follow decision time (batch 1, TorchRL actor module, torch.no_grad)",
        "",
        f"{args.calls} calls after 50 warm-up calls, {args.threads} torch thread(s); the paper: 40 ms.",
        "",
        "| actor | parameters | median (ms) | p90 (ms) |",
        "|---|---:|---:|---:|",
    ]
    for name, r in rows.items():
        lines.append(f"| {name} | {r['params']:,} | {r['median_ms']:.3f} | {r['p90_ms']:.3f} |")
    lines += ["", f"One DDPG update of the paper-sized actor and critic at batch 200: {update_s:.2f} s."]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "target_follow_decision_time.json").write_text(json.dumps(result, indent=2))
    (out / "target_follow_decision_time.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return result


if __name__ == "__main__":
    main()
