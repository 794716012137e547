"""Every benchmark in one command, each in its own process, with one index of what ran.

    python -m benchmarks all [--full] [--only NAME ...] [--list]     (make bench: the quick mode)

Quick mode (the default; about 5 min on 2 idle cores before task_peers joined): the throughput benchmarks
(ours against raw MuJoCo, Stable-Baselines3 and TorchRL's MujocoEnv in the same run), the
per-task peer table (every task against the same three peers), the scaling curves of every
task against its raw MuJoCo limit, worker scaling, decision time and the tabular Q baseline,
with shorter timings, written to benchmarks/results/quick/ so the committed full results stay.
Full mode: every benchmark at its defaults, including the learning studies (hours), written to
benchmarks/results/. Each mode writes suite_<mode>.json: the machine, versions, commit, and per
benchmark its command, exit code, wall time and output files.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.harness import machine_info
from torchrl_nav.provenance import git_commit

REPO = Path(__file__).resolve().parents[1]

# name (the module benchmarks.<name>) -> (quick arguments or None to skip in quick mode, full arguments);
# every benchmark takes --out except drone2d_vs_sb3, which writes benchmarks/results/ itself
SUITE: dict[str, tuple[list[str] | None, list[str]]] = {
    "env_throughput": ([], []),
    "social_nav_throughput": ([], []),
    "kuka_throughput": (["--num-envs", "1", "16", "64", "--repeats", "2"], []),
    "scaling_workers": (["--repeats", "3"], []),
    "scaling": (["--quick"], []),
    "task_peers": (["--quick"], []),
    "target_follow_decision_time": (["--calls", "300"], []),
    "learner_cost": (["--quick"], ["--compile"]),
    "kernel_cost": (None, []),
    "maze_tabular_q": (["--pairs", "2"], []),
    "drone2d_vs_sb3": (None, []),
    "learning_cost": ([], []),  # reads the learning studies' JSON: seconds
    "social_nav_vs_sb3": (None, []),
    "maze_student": (None, ["--seeds", "0", "1", "2", "--paper-seeds", "0"]),
    "social_nav_curriculum": (None, []),
    "target_follow_transfer": (None, []),
    "kuka_agents": (None, []),
    "drone2d_agents": (None, []),
    "deploy": (
        ["--policies", "target_follow_wheeled", "--observations", "200", "--repeats", "300", "--episodes", "0"],
        [],
    ),
}
TAKES_OUT = set(SUITE) - {"drone2d_vs_sb3"}


def plan(full: bool, only: list[str] | None) -> list[tuple[str, list[str]]]:
    out = REPO / "benchmarks" / "results" / ("" if full else "quick")
    runs = []
    for name, (quick, full_args) in SUITE.items():
        if only and name not in only:
            continue
        args = full_args if full else quick
        if args is None:
            continue
        extra = ["--out", str(out)] if name in TAKES_OUT else []
        runs.append((name, [sys.executable, "-m", f"benchmarks.{name}", *args, *extra]))
    return runs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=["all"], nargs="?", default="all")
    ap.add_argument("--full", action="store_true", help="every benchmark at its defaults (hours)")
    ap.add_argument("--only", nargs="+", choices=sorted(SUITE), help="run these only")
    ap.add_argument("--list", action="store_true", help="print the commands and stop")
    args = ap.parse_args(argv)
    runs = plan(args.full, args.only)
    if args.list:
        for name, cmd in runs:
            print(f"{name}: python {' '.join(cmd[1:])}")
        return 0
    mode = "full" if args.full else "quick"
    out_dir = REPO / "benchmarks" / "results" / ("" if args.full else "quick")
    out_dir.mkdir(parents=True, exist_ok=True)
    index = {"mode": mode, "commit": git_commit(), "machine": machine_info(), "benchmarks": []}
    failed = 0
    for name, cmd in runs:
        print(f"== {name}: python {' '.join(cmd[1:])}", flush=True)
        before = {p: p.stat().st_mtime for p in out_dir.glob("*") if p.is_file()}
        t0 = time.perf_counter()
        rc = subprocess.run(cmd, cwd=REPO).returncode
        wrote = sorted(
            str(p.relative_to(REPO)) for p in out_dir.glob("*") if p.is_file() and before.get(p) != p.stat().st_mtime
        )
        index["benchmarks"].append(
            {
                "name": name,
                "command": " ".join(["python", *cmd[1:]]),
                "rc": rc,
                "wall_s": round(time.perf_counter() - t0, 1),
                "wrote": wrote,
            }
        )
        failed += rc != 0
        (out_dir / f"suite_{mode}.json").write_text(json.dumps(index, indent=2))
    print(f"{len(runs) - failed} of {len(runs)} benchmarks finished; index: {out_dir / f'suite_{mode}.json'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
