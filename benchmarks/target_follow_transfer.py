"""target_follow: pre-train on the kinematic model, fine-tune on the wheeled robot, against training
on the wheeled robot from scratch (docs/papers/target_follow.md, "the method").

    python -m benchmarks.target_follow_transfer [--seeds 0 1] [--pretrain-frames 100000]
        [--finetune-frames 60000] [--episodes 1000] [--target 0.95] [--out benchmarks/results]

Per seed:
1. ``experiment=target_follow_transfer`` on the kinematic robot (``--pretrain-frames``);
2. its policy on the wheeled robot, before any fine-tuning (``--episodes`` test episodes,
   mixed patterns, evaluation seed 1000);
3. fine-tuning on the wheeled robot from those weights (``init_from=``), then the same test;
4. ``experiment=target_follow_transfer env.robot=wheeled`` from scratch for the same total frames,
   then the same test.
Wall-clock to reach ``--target`` success on the wheeled robot is read from each run's periodic
evaluations (``time/elapsed_s``), which run on the wheeled robot in all three runs: the transfer
path's time is the pre-training's if it gets there on its own, else the whole pre-training plus the
fine-tuning's time.  Runs are
subprocesses with their own run folders (reused if complete).  Writes
``target_follow_transfer_pretrain<N>k.json`` and ``.md`` to ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def train(run_dir: Path, frames: int, seed: int, *extra: str) -> Path:
    if any((run_dir / "rollouts").glob("eval_*.rrd")):
        return run_dir
    cmd = [
        sys.executable,
        str(REPO / "launch" / "train.py"),
        "experiment=target_follow_transfer",
        f"seed={seed}",
        f"total_frames={frames}",
        "progress=false",
        *extra,
    ]
    cmd += [f"resume={run_dir}"] if (run_dir / "checkpoints").is_dir() else [f"run_dir={run_dir}"]
    print(" ".join(cmd[1:]), flush=True)
    subprocess.run(cmd, check=True, cwd=REPO, stdout=subprocess.DEVNULL)
    return run_dir


def wheeled_success(run_dir: Path, episodes: int) -> tuple[float, float]:
    """Success (mean, 95% half-width) of a run's final policy on the wheeled robot."""
    import torch

    from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
    from torchrl_nav.evaluation.loading import load_trained_agent

    torch.set_num_threads(1)
    cfg, action_mode, agent, _ = load_trained_agent(run_dir)
    env_cfg = cfg.env.copy()
    env_cfg.robot, env_cfg.mjcf = "wheeled", None
    result = evaluate(agent.eval_policy, make_eval_env(env_cfg, episodes, 1000, action_mode))
    return result.summary()["success"]


def time_to(run_dir: Path, target: float) -> float | None:
    """Training wall-clock (s) at the first periodic evaluation with success >= target."""
    with open(run_dir / "metrics.csv", newline="") as f:
        for row in csv.DictReader(f):
            if row.get("eval/success") and float(row["eval/success"]) >= target:
                return float(row["time/elapsed_s"])
    return None


def elapsed(run_dir: Path) -> float:
    with open(run_dir / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return float(rows[-1]["time/elapsed_s"])


def _ci(value) -> str:
    return f"{value[0]:.3f} +- {value[1]:.3f}"


def seed_row(seed, entry: dict) -> str:
    """One seed's table row: the three policies' success on wheels and the wall-clock to the target."""
    times = " / ".join(
        "not reached" if t is None else f"{t:.0f}"
        for t in (entry["transfer_time_to_target_s"], entry["scratch_time_to_target_s"])
    )
    times += " (reached in pre-training)" if entry.get("reached_in_pretraining") else ""
    return (
        f"| {seed} | {_ci(entry['kinematic_on_wheels'])} | {_ci(entry['finetuned'])} | "
        f"{_ci(entry['scratch'])} | {times} |"
    )


def render(result: dict) -> str:
    """The .md report of a study's result (also read by benchmarks/readme_results.py)."""
    cfg = result["config"]
    lines = [
        f"# target_follow: kinematic pre-training + wheeled fine-tuning vs wheeled from scratch "
        f"({cfg['episodes']} test episodes on the wheeled robot, mixed patterns)",
        "",
        "| seed | kinematic policy on wheels | after fine-tuning | from scratch | "
        f"wall-clock to {cfg['target']:.0%} on wheels: pre-training + fine-tuning / scratch (s) |",
        "|---|---:|---:|---:|---:|",
    ]
    lines += [seed_row(seed, entry) for seed, entry in result["seeds"].items()]
    summary = result.get("summary")
    if summary:
        lines += [
            "",
            f"Mean wall-clock to {cfg['target']:.0%} on wheels over seeds {cfg['seeds']}: pre-training "
            f"(+ fine-tuning) {summary['mean_transfer_s']:.0f} s, from scratch "
            f"{summary['mean_scratch_s']:.0f} s; "
            f"the transfer path was faster on {summary['seeds_transfer_faster']} of {summary['seeds']} seeds.",
        ]
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--pretrain-frames", type=int, default=100_000)
    ap.add_argument("--finetune-frames", type=int, default=60_000)
    ap.add_argument(
        "--scratch-frames",
        type=int,
        default=None,
        help="frames for the from-scratch run (default: pre-training + fine-tuning frames)",
    )
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--target", type=float, default=0.95)
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    ap.add_argument("--runs", default=str(REPO / "outputs" / "transfer_study"))
    args = ap.parse_args(argv)
    runs = Path(args.runs)
    total = args.scratch_frames or args.pretrain_frames + args.finetune_frames
    result = {"config": vars(args), "seeds": {}}
    for seed in args.seeds:
        kin = train(runs / f"kinematic_s{seed}", args.pretrain_frames, seed, "env.robot=kinematic")
        fine = train(runs / f"finetune_s{seed}", args.finetune_frames, seed, "env.robot=wheeled", f"init_from={kin}")
        scratch = train(runs / f"scratch_s{seed}", total, seed, "env.robot=wheeled")
        before, after, alone = (wheeled_success(r, args.episodes) for r in (kin, fine, scratch))
        # the pre-training's own evaluations run on the wheeled robot (eval.env.robot=wheeled in
        # experiment=target_follow_transfer): reaching the target there needs no fine-tuning at all
        t_kin, t_fine = time_to(kin, args.target), time_to(fine, args.target)
        t_transfer = t_kin if t_kin is not None else None if t_fine is None else elapsed(kin) + t_fine
        t_scratch = time_to(scratch, args.target)
        entry = {
            "kinematic_on_wheels": before,
            "finetuned": after,
            "scratch": alone,
            "pretrain_s": elapsed(kin),
            "reached_in_pretraining": t_kin is not None,
            "transfer_time_to_target_s": t_transfer,
            "scratch_time_to_target_s": t_scratch,
            "runs": [str(kin), str(fine), str(scratch)],
        }
        result["seeds"][seed] = entry
        print(seed_row(seed, entry), flush=True)
    times = [(e["transfer_time_to_target_s"], e["scratch_time_to_target_s"]) for e in result["seeds"].values()]
    if all(t is not None for pair in times for t in pair):
        transfer, scratch = (float(np.mean(v)) for v in zip(*times, strict=True))
        faster = sum(a < b for a, b in times)
        result["summary"] = {
            "mean_transfer_s": transfer,
            "mean_scratch_s": scratch,
            "seeds_transfer_faster": faster,
            "seeds": len(times),
        }
    text = render(result)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"target_follow_transfer_pretrain{args.pretrain_frames // 1000}k"
    (out / f"{stem}.json").write_text(json.dumps(result, indent=2, default=float))
    (out / f"{stem}.md").write_text(text)
    print(text, end="")
    return result


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
