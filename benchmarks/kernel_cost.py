"""The learner's cost in each kernel mode (torchrl_nav/kernels.py): milliseconds per update of our own
update step (benchmarks/learner_cost.py's "ours" row) with the CPU's own kernels, the portable AVX2 ones
and the strict default/SSE2 ones, each in a fresh process (the kernels are chosen when torch loads),
taken round-robin so that the host's load falls on every mode alike.

    python -m benchmarks.kernel_cost [--algos ppo,sac,dqn] [--repeats 3] [--out benchmarks/results]

Writes kernel_cost.json and kernel_cost.md: per mode and algorithm the time of each repeat, and its
ratio to the native run of the same repeat.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from benchmarks.harness import machine_info
from torchrl_nav.kernels import MODES

REPO = Path(__file__).resolve().parents[1]
PINNED_VARIABLES = ("TORCHRL_NAV_KERNELS", "ATEN_CPU_CAPABILITY", "MKL_CBWR")


def update_ms(mode: str, algos: str, out: Path) -> dict[str, float]:
    """Our update's milliseconds per algorithm, in a process whose torch loads under ``mode``'s kernels."""
    env = {k: v for k, v in os.environ.items() if k not in PINNED_VARIABLES} | MODES[mode]
    cmd = [sys.executable, "-m", "benchmarks.learner_cost", "--algos", algos, "--out", str(out), "--tag", mode]
    subprocess.run(cmd, cwd=REPO, env=env, check=True, capture_output=True)
    rows = json.loads((out / f"learner_cost_{mode}.json").read_text())["results"].values()
    return {r["algo"]: r["ours_ms"] for r in rows}


def table(result: dict) -> str:
    lines = [
        f"Learner update cost by kernel mode, {result['repeats']} round-robin repeats, 1 torch thread; "
        f"{result['machine']['cpu_model']}, {result['machine']['cpus_usable']} CPUs.",
        "",
        "| algo | mode | ms per update (each repeat) | ratio to native (each repeat) | median ratio |",
        "|---|---|---|---|---:|",
    ]
    for algo, by_mode in result["ms"].items():
        for mode, times in by_mode.items():
            ratios = [t / n for t, n in zip(times, by_mode["native"], strict=True)]
            lines.append(
                f"| {algo} | {mode} | {', '.join(f'{t:.2f}' for t in times)} | "
                f"{', '.join(f'{r:.2f}' for r in ratios)} | {statistics.median(ratios):.2f} |"
            )
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--algos", default="ppo,sac,dqn")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results")
    args = ap.parse_args(argv)
    modes = ["native", "portable", "strict"]
    ms: dict[str, dict[str, list[float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            for mode in modes:
                for algo, value in update_ms(mode, args.algos, Path(tmp)).items():
                    ms.setdefault(algo, {m: [] for m in modes})[mode].append(value)
    result = {"machine": machine_info(), "repeats": args.repeats, "command": "python -m benchmarks.kernel_cost"}
    result["ms"] = ms
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "kernel_cost.json").write_text(json.dumps(result, indent=2))
    (args.out / "kernel_cost.md").write_text(table(result))
    print(table(result))
    return result


if __name__ == "__main__":
    main()
