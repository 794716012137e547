"""kuka_grasp: each agent variant's training time to 50% rolling success and its success on test
objects, in the paper's table format (docs/papers/kuka_grasp.md).

    python -m benchmarks.kuka_agents [--variants kuka_ppo kuka_dqn ...] [--seed 0] [--episodes 1000]
        [--runs outputs/benchmarks/kuka] [--out benchmarks/results]

Per variant: ``python launch/train.py experiment=<variant> seed=<seed>`` (reused if complete),
then the wall-clock at which the success of the last 100 training episodes first reaches 0.5
(read from metrics.csv: episodes and their success per batch; evaluation time excluded), and the
final policy's success over ``--episodes`` episodes with the held-out test objects (evaluation
seed 1000, 95% CI). Writes kuka_agents.json and kuka_agents.md to ``--out`` after every variant
(rows of other variants from earlier runs are kept).

    python -m benchmarks.kuka_agents --rescore kuka_dqn=pretrained/kuka_dqn

scores an existing row's policy again with the code as it is now (after a change to the simulation),
keeping its training columns and recording the success it had before and the commit that rescored it.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

from benchmarks.harness import KUKA_PAPER, machine_info, rolling_success_rows

REPO = Path(__file__).resolve().parents[1]

VARIANTS = ["kuka_dqn", "kuka_ppo", "kuka_ppov1", "kuka_ppov2", "kuka_ppov3", "kuka_ppov4", "kuka_ppo_keypoints"]
# the paper's table: success over 1000 test episodes and training time to its 50% early stop
PAPER = KUKA_PAPER


def train(variant: str, seed: int, run_dir: Path) -> list[str]:
    cmd = ["launch/train.py", f"experiment={variant}", f"seed={seed}", "progress=false"]
    if not any((run_dir / "rollouts").glob("eval_*.rrd")):
        resume = (run_dir / "checkpoints").is_dir()
        full = [sys.executable, *cmd, f"resume={run_dir}" if resume else f"run_dir={run_dir}"]
        print(" ".join(full[1:]), flush=True)
        subprocess.run(full, check=True, cwd=REPO, stdout=subprocess.DEVNULL)
    return cmd + [f"run_dir={run_dir}"]


def time_to_rolling(run_dir: Path, target: float = 0.5, window: int = 100) -> tuple[float | None, int | None]:
    """(training seconds, frames) when the success of the last ``window`` training episodes first
    reaches ``target``; batch-level means weighted by their episode counts."""
    with open(run_dir / "metrics.csv", newline="") as f:
        for row, rate in rolling_success_rows(csv.DictReader(f), window):
            if rate >= target:
                return float(row["time/elapsed_s"]), int(row["frames"])
    return None, None


def test_success(run_dir: Path, episodes: int) -> tuple[float, float]:
    import torch

    from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
    from torchrl_nav.evaluation.loading import load_trained_agent

    torch.set_num_threads(1)
    cfg, action_mode, agent, _ = load_trained_agent(run_dir)
    return evaluate(agent.eval_policy, make_eval_env(cfg.env, episodes, 1000, action_mode)).summary()["success"]


def final_elapsed(run_dir: Path) -> float:
    with open(run_dir / "metrics.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get("time/elapsed_s")]
    return float(rows[-1]["time/elapsed_s"])


def table(results: dict) -> str:
    lines = [
        f"kuka_grasp agents, success over {results['episodes']} episodes with held-out test objects "
        f"(evaluation seed 1000, 95% CI); {results['machine']['cpus_usable']} CPUs "
        f"({results['machine']['cpu_model']}).",
        "",
        "| agent | success (test objects) | time to 50% rolling success | frames then | training in all | "
        "paper success | paper time |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in results["runs"]:
        t50 = "not reached" if r["time_to_50_s"] is None else f"{r['time_to_50_s'] / 60:.1f} min"
        frames = "-" if r["frames_to_50"] is None else f"{r['frames_to_50']:,}"
        paper = PAPER.get(r["variant"], (None, None))
        lines.append(
            f"| {r['variant']} (seed {r['seed']}) | {r['success']:.3f} +- {r['success_ci95']:.3f} | {t50} | "
            f"{frames} | {r['train_wall_s'] / 60:.1f} min | {paper[0] if paper[0] else '-'} | "
            f"{paper[1] or '-'} |"
        )
    return "\n".join(lines) + "\n"


def rescore(pairs: list[str], seed: int, episodes: int, out: Path) -> dict:
    from torchrl_nav.provenance import git_commit

    results = json.loads((out / "kuka_agents.json").read_text())
    for pair in pairs:
        variant, _, run = pair.partition("=")
        row = next(r for r in results["runs"] if (r["variant"], r["seed"]) == (variant, seed))
        mean, half = test_success(REPO / run, episodes)
        row["rescored"] = {
            "run": run,
            "commit": git_commit(),
            "success_before": row["success"],
            "success_ci95_before": row["success_ci95"],
        }
        row["success"], row["success_ci95"] = mean, half
        print(variant, row["rescored"]["success_before"], "->", mean, flush=True)
    (out / "kuka_agents.json").write_text(json.dumps(results, indent=2))
    (out / "kuka_agents.md").write_text(table(results))
    return results


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--variants", nargs="+", default=VARIANTS, choices=VARIANTS)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--runs", type=Path, default=REPO / "outputs" / "benchmarks" / "kuka")
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results")
    ap.add_argument("--rescore", nargs="+", default=[], metavar="VARIANT=RUN", help="score these policies again")
    args = ap.parse_args(argv)
    if args.rescore:
        return rescore(args.rescore, args.seed, args.episodes, args.out)
    results = {"machine": machine_info(), "episodes": args.episodes, "runs": []}
    args.out.mkdir(parents=True, exist_ok=True)
    previous = args.out / "kuka_agents.json"
    if previous.is_file():  # keep other variants' rows from earlier runs of this script
        kept = json.loads(previous.read_text()).get("runs", [])
        results["runs"] = [r for r in kept if r["variant"] not in args.variants or r["seed"] != args.seed]
    for variant in args.variants:
        run_dir = args.runs / f"{variant}_s{args.seed}"
        command = train(variant, args.seed, run_dir)
        t50, f50 = time_to_rolling(run_dir)
        mean, half = test_success(run_dir, args.episodes)
        results["runs"] = [r for r in results["runs"] if (r["variant"], r["seed"]) != (variant, args.seed)]
        results["runs"].append(
            {
                "variant": variant,
                "seed": args.seed,
                "command": "python " + " ".join(command),
                "time_to_50_s": t50,
                "frames_to_50": f50,
                "train_wall_s": final_elapsed(run_dir),
                "success": mean,
                "success_ci95": half,
            }
        )
        print(results["runs"][-1], flush=True)
        (args.out / "kuka_agents.json").write_text(json.dumps(results, indent=2))
        (args.out / "kuka_agents.md").write_text(table(results))
    print(table(results))
    return results


if __name__ == "__main__":
    main()
