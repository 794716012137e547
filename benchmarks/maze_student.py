"""maze: does the student exit unseen mazes alone? (docs/papers/maze_imitation.md, issue "Must show")

    python -m benchmarks.maze_student [--seeds 0] [--paper-seeds 0] [--episodes 100] [--methods dagger bc paper]
        [--runs outputs/benchmarks/maze] [--out benchmarks/results]

Trains (or reuses, if complete) one run per method and seed:
  dagger  experiment=maze_bc_dagger                      behaviour cloning, then DAgger relabelling
  bc      experiment=maze_bc_dagger algo.beta_decay=1.0  behaviour cloning only (the expert always drives)
  paper   experiment=maze_paper                          the paper's RL (PPO) on the expert-following reward
then plays each final policy with no expert (env.mode=solo) on ``--episodes`` unseen test-set mazes of
the training size (5 x 5 cells, 400 s limit) and 1.5x larger (8 x 8 cells, 1000 s limit), beside the
right-hand expert on the same mazes: success, wall contact, stalls, timeouts, time to exit and its
ratio to the expert's walk (0.2 m/s). Writes maze_student.json and maze_student.md to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks.harness import machine_info

REPO = Path(__file__).resolve().parents[1]

METHODS = {
    "dagger": ["experiment=maze_bc_dagger"],
    "bc": ["experiment=maze_bc_dagger", "algo.beta_decay=1.0"],
    "paper": ["experiment=maze_paper"],
}
SIZES = {
    "train size (5 x 5)": {"cells": [5, 5], "episode_seconds": 400.0},
    "1.5x larger (8 x 8)": {"cells": [8, 8], "episode_seconds": 1000.0},
}


def train(run_dir: Path, seed: int, overrides: list[str]) -> tuple[Path, list[str]]:
    cmd = [sys.executable, "launch/train.py", *overrides, f"seed={seed}", "progress=false"]
    if not any((run_dir / "rollouts").glob("eval_*.rrd")):
        resume = (run_dir / "checkpoints").is_dir()
        full = cmd + ([f"resume={run_dir}"] if resume else [f"run_dir={run_dir}"])
        print(" ".join(full[1:]), flush=True)
        subprocess.run(full, check=True, cwd=REPO, stdout=subprocess.DEVNULL)
    return run_dir, cmd[1:] + [f"run_dir={run_dir}"]


def play(policy, env_cfg, episodes: int, action_mode: str) -> dict:
    from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env

    t0 = time.perf_counter()
    per = evaluate(policy, make_eval_env(env_cfg, episodes, 1000, action_mode)).per_episode
    ok = per["success"] > 0
    student, expert = per["time_to_exit_s"][ok], per["expert_time_s"][ok]
    return {
        "episodes": episodes,
        "success": float(ok.mean()),
        "wall_contact": float(per["collision"].mean()),
        "no_wall_contact": float(1 - per["collision"].mean()),
        "stall": float(per["stall"].mean()),
        "timeout": float(per["timeout"].mean()),
        "time_to_exit_s": float(student.mean()) if ok.any() else None,
        "expert_time_s": float(expert.mean()) if ok.any() else None,
        "time_ratio_of_means": float(student.mean() / expert.mean()) if ok.any() else None,
        "time_ratio_per_episode": float(np.mean(student / expert)) if ok.any() else None,
        "eval_wall_s": time.perf_counter() - t0,
    }


def solo(env_cfg, size: dict):
    from omegaconf import OmegaConf

    return OmegaConf.merge(env_cfg, {"mode": "solo", "max_cells": None, **size})


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument(
        "--paper-seeds", type=int, nargs="+", default=None, help="seeds of the paper's RL (default: --seeds)"
    )
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS))
    ap.add_argument("--runs", type=Path, default=REPO / "outputs" / "benchmarks" / "maze")
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results")
    args = ap.parse_args(argv)

    import torch
    from omegaconf import OmegaConf

    from torchrl_nav.evaluation.loading import load_trained_agent
    from torchrl_nav.evaluation.scripted import label_policy

    torch.set_num_threads(1)
    results: dict = {"machine": machine_info(), "episodes": args.episodes, "expert": {}, "runs": []}
    base = OmegaConf.load(REPO / "conf" / "env" / "maze.yaml")
    for label, size in SIZES.items():
        results["expert"][label] = play(label_policy(), solo(base, size), args.episodes, "continuous")
        print("expert", label, results["expert"][label], flush=True)
    for method in args.methods:
        for seed in args.paper_seeds if method == "paper" and args.paper_seeds is not None else args.seeds:
            run_dir, command = train(args.runs / f"{method}_s{seed}", seed, METHODS[method])
            cfg, action_mode, agent, ckpt = load_trained_agent(run_dir)
            entry = {
                "method": method,
                "seed": seed,
                "command": "python " + " ".join(command),
                "frames": int(cfg.total_frames),
                "train_wall_s": _elapsed(run_dir),
                "solo": {},
            }
            for label, size in SIZES.items():
                entry["solo"][label] = play(agent.eval_policy, solo(cfg.env, size), args.episodes, action_mode)
                print(method, seed, label, entry["solo"][label], flush=True)
            results["runs"].append(entry)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "maze_student.json").write_text(json.dumps(results, indent=2))
    (args.out / "maze_student.md").write_text(table(results))
    print(table(results))
    return results


def _elapsed(run_dir: Path) -> float:
    import csv

    with open(run_dir / "metrics.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get("time/elapsed_s")]
    return float(rows[-1]["time/elapsed_s"])


def _fmt(x, spec=".2f"):
    return "-" if x is None else format(x, spec)


def table(results: dict) -> str:
    lines = [
        f"Alone (env.mode=solo) on {results['episodes']} unseen test mazes per size; "
        f"{results['machine']['cpus_usable']} CPUs ({results['machine']['cpu_model']})",
        "",
        "| agent | seed | frames | train (s) | mazes | success | no wall contact | stall | timeout | "
        "time to exit (s) | expert (s) | time / expert |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, r in results["expert"].items():
        lines.append(
            f"| right-hand expert (labels) | - | - | - | {label} | {_fmt(r['success'])} | "
            f"{_fmt(r['no_wall_contact'])} | {_fmt(r['stall'])} | {_fmt(r['timeout'])} | "
            f"{_fmt(r['time_to_exit_s'], '.1f')} | {_fmt(r['expert_time_s'], '.1f')} | "
            f"{_fmt(r['time_ratio_of_means'])} |"
        )
    for run in results["runs"]:
        for label, r in run["solo"].items():
            lines.append(
                f"| {run['method']} | {run['seed']} | {run['frames']:,} | {run['train_wall_s']:.0f} | "
                f"{label} | "
                f"{_fmt(r['success'])} | {_fmt(r['no_wall_contact'])} | {_fmt(r['stall'])} | "
                f"{_fmt(r['timeout'])} | {_fmt(r['time_to_exit_s'], '.1f')} | "
                f"{_fmt(r['expert_time_s'], '.1f')} | {_fmt(r['time_ratio_of_means'])} |"
            )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
