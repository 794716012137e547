"""Plain PPO against PPO + the four-stage curriculum on social_nav, same frame budget, several seeds.

    python -m benchmarks.social_nav_curriculum [--seeds 0 1 2] [--frames 3000000] [--episodes 500]
        [--people 3 5 8] [--out benchmarks/results] [--runs outputs/curriculum_study]
        [--env safety_stop.enabled=true ...] [--tag stop]

For every seed and arm it trains ``experiment=social_nav_ppo`` or ``experiment=social_nav_ppo_cl``
(a subprocess each, so every run is a normal run folder), then evaluates the final policy on
``--episodes`` test episodes of the final scene (7 obstacles, 3 people, evaluation seed 1000:
the same episodes for every policy); the curriculum's policies again with 5 and 8 people, to
see how they degrade.  ``--env KEY=VALUE`` changes the env of both arms, in training and in the
test episodes (for example the LiDAR safety stop).

Reports success with 95% intervals per run and per arm (all episodes pooled), a two-proportion
z-test on the pooled episodes and Welch's t-test on the per-seed success rates (normal
approximation; with few seeds it is only indicative), collisions and intimate-zone intrusion,
and one figure with both arms' learning curves (mean over seeds of the periodic evaluation).
Writes ``social_nav_curriculum.json``, ``.md`` and ``.png`` to ``--out``.  Existing run folders are
reused (a crashed study continues where it stopped).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

ARMS = {"ppo": "social_nav_ppo", "ppo_cl": "social_nav_ppo_cl"}
# per-episode metrics also reported (means): what the collisions were, and how often the safety stop acted
EXTRA = ("collision_person", "timeout", "stopped_ratio")


def train(arm: str, seed: int, frames: int, runs: Path, env: list[str] = ()) -> Path:
    run_dir = runs / f"{arm}_s{seed}"
    if (run_dir / "rollouts").is_dir() and any((run_dir / "rollouts").glob("eval_*.rrd")):
        return run_dir  # finished before
    cmd = [
        sys.executable,
        str(REPO / "launch" / "train.py"),
        f"experiment={ARMS[arm]}",
        f"seed={seed}",
        f"total_frames={frames}",
        "progress=false",
        *(f"env.{kv}" for kv in env),
    ]
    cmd += [f"resume={run_dir}"] if (run_dir / "checkpoints").is_dir() else [f"run_dir={run_dir}"]
    print(" ".join(cmd[1:]), flush=True)
    subprocess.run(cmd, check=True, cwd=REPO, stdout=subprocess.DEVNULL)
    return run_dir


def evaluate_run(run_dir: Path, episodes: int, people: int) -> dict[str, np.ndarray]:
    """Per-episode metrics of the run's final policy in the final scene with ``people`` people."""
    import torch

    from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
    from torchrl_nav.evaluation.loading import load_trained_agent

    torch.set_num_threads(1)
    cfg, action_mode, agent, _ = load_trained_agent(run_dir)
    env_cfg = cfg.env.copy()
    env_cfg.num_people = people
    env_cfg.max_people = max(people, env_cfg.max_people)
    env = make_eval_env(env_cfg, episodes, 1000, action_mode)
    return evaluate(agent.eval_policy, env).per_episode


def proportion_ci(successes: np.ndarray) -> tuple[float, float]:
    p, n = float(successes.mean()), len(successes)
    return p, 1.96 * math.sqrt(max(p * (1 - p), 1e-12) / n)


def two_proportion_p(a: np.ndarray, b: np.ndarray) -> float:
    """Two-sided p-value of a two-proportion z-test."""
    pa, pb, na, nb = a.mean(), b.mean(), len(a), len(b)
    pooled = (a.sum() + b.sum()) / (na + nb)
    se = math.sqrt(max(pooled * (1 - pooled) * (1 / na + 1 / nb), 1e-300))
    return math.erfc(abs(pa - pb) / se / math.sqrt(2))


def welch_p(a: list[float], b: list[float]) -> float | None:
    """Two-sided p-value of Welch's t-test, by the normal approximation (None with < 2 seeds)."""
    if len(a) < 2 or len(b) < 2:
        return None
    va, vb = np.var(a, ddof=1) / len(a), np.var(b, ddof=1) / len(b)
    if va + vb == 0:
        return 0.0 if np.mean(a) != np.mean(b) else 1.0
    return math.erfc(abs(np.mean(a) - np.mean(b)) / math.sqrt(va + vb) / math.sqrt(2))


def eval_curve(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    frames, success = [], []
    with open(run_dir / "metrics.csv", newline="") as f:
        for row in csv.DictReader(f):
            if row.get("eval/success"):
                frames.append(float(row["frames"]))
                success.append(float(row["eval/success"]))
    return np.asarray(frames), np.asarray(success)


def plot(curves: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for (arm, runs), color in zip(curves.items(), ("tab:blue", "tab:red"), strict=False):
        for frames, succ in runs:
            ax.plot(frames, succ, color=color, alpha=0.25, lw=1)
        n = min(len(f) for f, _ in runs)
        mean = np.mean([s[:n] for _, s in runs], axis=0)
        ax.plot(runs[0][0][:n], mean, color=color, lw=2.5, label=f"{arm} (mean of {len(runs)} seeds)")
    ax.set_xlabel("frames")
    ax.set_ylabel("evaluation success (final scene)")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("social_nav: PPO vs PPO + four-stage curriculum")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--frames", type=int, default=3_000_000)
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--people", type=int, nargs="+", default=[3, 5, 8])
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    ap.add_argument("--runs", default=str(REPO / "outputs" / "curriculum_study"))
    ap.add_argument(
        "--env",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="env overrides for both arms, training and test episodes (as env.KEY=VALUE)",
    )
    ap.add_argument(
        "--tag",
        default="",
        help="suffix of the output files (social_nav_curriculum_<tag>.*), "
        "to keep studies of other budgets beside the default one",
    )
    args = ap.parse_args(argv)
    runs = Path(args.runs)
    result: dict = {"config": vars(args), "runs": {}, "arms": {}}
    curves: dict = {arm: [] for arm in ARMS}
    pooled: dict = {arm: {p: [] for p in args.people} for arm in ARMS}
    for seed in args.seeds:
        for arm in ARMS:
            run_dir = train(arm, seed, args.frames, runs, args.env)
            curves[arm].append(eval_curve(run_dir))
            entry = {"run_dir": str(run_dir)}
            # more people: only for the curriculum's policies (the "degrades gracefully")
            for people in args.people if arm == "ppo_cl" else args.people[:1]:
                ep = evaluate_run(run_dir, args.episodes, people)
                pooled[arm][people].append(ep)
                p, half = proportion_ci(ep["success"])
                entry[f"people_{people}"] = {
                    "success": p,
                    "success_ci95": half,
                    "collision": float(ep["collision"].mean()),
                    "intimate_ratio": float(np.mean(ep["intimate_zone_ratio"])),
                    "personal_zone_ratio": float(np.mean(ep["personal_zone_ratio"])),
                    **{k: float(np.mean(ep[k])) for k in EXTRA if k in ep},
                }
            result["runs"][f"{arm}_s{seed}"] = entry
            print(arm, seed, json.dumps(entry), flush=True)
    env_note = f", env {' '.join(args.env)}" if args.env else ""
    lines = [
        f"# social_nav: PPO vs PPO + four-stage curriculum ({len(args.seeds)} seeds x {args.episodes} "
        f"test episodes, {args.frames:,} frames each{env_note})",
        "",
        "| arm | people | success (pooled, 95% CI) | per-seed success | collision | of which people | timeout "
        "| intimate-zone steps | safety-stop steps |",
        "|---|---:|---:|---|---:|---:|---:|---:|---:|",
    ]
    for arm in ARMS:
        result["arms"][arm] = {}
        for people in args.people:
            eps = pooled[arm][people]
            if not eps:
                continue
            succ = np.concatenate([e["success"] for e in eps])
            p, half = proportion_ci(succ)
            per_seed = [float(e["success"].mean()) for e in eps]
            coll = float(np.concatenate([e["collision"] for e in eps]).mean())
            intimate = float(np.mean(np.concatenate([e["intimate_zone_ratio"] for e in eps])))
            extra = {k: float(np.mean(np.concatenate([e[k] for e in eps]))) for k in EXTRA if k in eps[0]}
            result["arms"][arm][people] = {
                "success": p,
                "success_ci95": half,
                "per_seed": per_seed,
                "collision": coll,
                "intimate_ratio": intimate,
                **extra,
            }
            cells = [f"{extra[k]:.3f}" if k in extra else "-" for k in EXTRA]
            lines.append(
                f"| {arm} | {people} | {p:.3f} +- {half:.3f} | {', '.join(f'{s:.3f}' for s in per_seed)} "
                f"| {coll:.3f} | {cells[0]} | {cells[1]} | {intimate:.3f} | {cells[2]} |"
            )
    main_people = args.people[0]
    a = np.concatenate([e["success"] for e in pooled["ppo_cl"][main_people]])
    b = np.concatenate([e["success"] for e in pooled["ppo"][main_people]])
    tests = {
        "two_proportion_p": two_proportion_p(a, b),
        "welch_p_over_seeds": welch_p(
            result["arms"]["ppo_cl"][main_people]["per_seed"], result["arms"]["ppo"][main_people]["per_seed"]
        ),
        "difference": float(a.mean() - b.mean()),
    }
    result["tests"] = tests
    welch = "n/a" if tests["welch_p_over_seeds"] is None else f"{tests['welch_p_over_seeds']:.3g}"
    lines += [
        "",
        f"With {main_people} people: PPO + curriculum - PPO = {tests['difference']:+.3f}; "
        f"two-proportion z-test on pooled episodes p = {tests['two_proportion_p']:.3g}; "
        f"Welch's t-test over seeds p = {welch}.",
        "",
        "![curves](social_nav_curriculum.png)",
    ]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "social_nav_curriculum" + (f"_{args.tag}" if args.tag else "")
    plot(curves, out / f"{stem}.png")
    lines[-1] = f"![curves]({stem}.png)"
    (out / f"{stem}.json").write_text(json.dumps(result, indent=2, default=float))
    (out / f"{stem}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return result


if __name__ == "__main__":
    main()
