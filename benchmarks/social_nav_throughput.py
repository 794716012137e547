"""Env throughput of social_nav against its raw MuJoCo limit, in one run.

    python -m benchmarks.social_nav_throughput [--quick] [--num-envs 64] [--people 3] [--out benchmarks/results]

Env steps per second under uniformly random actions (360-beam LiDAR, 3 people,
64 envs by default) for

1. the raw limit: ``mujoco.batch.Batch`` of the same compiled room model, random
   ctrl, ``step(nstep=frame_skip)`` plus one ``Batch.ray`` call casting the same
   360 beams from every robot (no task logic, no people, no resets);
2. our ``SocialNavTask`` (NumPy level: ``step`` + ``reset(done ids)``);
3. our ``BatchedMujocoEnv`` (TorchRL ``step_and_maybe_reset``, one process).

Timing as in benchmarks/harness.py: every row built and warmed up, then a
fixed number of calls per row, repeats taken round-robin over rows, best repeat kept.
Writes ``social_nav_throughput.json`` and ``.md`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from benchmarks.harness import (
    Bench,
    bench_result,
    fmt,
    machine_info,
    social_nav_raw,
    social_nav_task,
    task_loop_bench,
    time_once,
    torchrl_bench,
    warm_up,
)

REPO = Path(__file__).resolve().parents[1]


def bench_task(num_envs: int, people: int, beams: int) -> Bench:
    return task_loop_bench(social_nav_task(num_envs, people, beams), "SocialNavTask step + reset(done ids)")


def bench_torchrl(num_envs: int, people: int, beams: int) -> Bench:
    return torchrl_bench(social_nav_task(num_envs, people, beams))


def render(result: dict) -> str:
    """The .md report of one run's result (also the README's table, via benchmarks/readme_results.py)."""
    cfg, rows, raw_key = result["config"], result["rows"], result["raw_best"]
    lines = [
        f"# social_nav env throughput ({result['machine']['date']})",
        "",
        f"{cfg['num_envs']} envs, {cfg['beams']}-beam LiDAR, {cfg['people']} people, uniformly random actions; "
        f"best of {cfg['repeats']} repeats taken round-robin over rows.",
        "",
        "| row | what | env steps/s | repeats |",
        "|---|---|---:|---:|",
    ]
    for key, r in rows.items():
        lines.append(
            f"| {key} | {r['label']} | {fmt(r['steps_per_s'])} | "
            f"{' / '.join(fmt(x) for x in r['steps_per_s_repeats'])} |"
        )
    lines += ["", "| ratio | value | target |", "|---|---:|---:|"]
    for name, value in result["ratios"].items():
        target = result["target"].get(name)
        lines.append(f"| {name} ({raw_key}) | {value:.2f} | {'>= 0.5' if target else ''} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs, for a smoke test")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--people", type=int, default=3)
    ap.add_argument("--beams", type=int, default=360)
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    cfg = (
        {"target_s": 0.15, "repeats": 2, "warm_s": 0.05}
        if args.quick
        else {"target_s": 0.6, "repeats": 7, "warm_s": 0.3}
    )
    n, people, beams = args.num_envs, args.people, args.beams
    benches = [
        social_nav_raw(n, people, beams, 0),
        social_nav_raw(n, people, beams, 1),
        bench_task(n, people, beams),
        bench_torchrl(n, people, beams),
    ]
    for b in benches:
        warm_up(b, cfg["target_s"], cfg["warm_s"])
    for _ in range(cfg["repeats"]):
        for b in benches:
            time_once(b)
    rows = {b.key: bench_result(b) for b in benches}
    raw_key = max((k for k in rows if k.startswith("raw/")), key=lambda k: rows[k]["steps_per_s"])
    raw = rows[raw_key]["steps_per_s"]
    ratios = {
        "ours-TorchRL / raw-best": rows["ours/torchrl"]["steps_per_s"] / raw,
        "ours-numpy / raw-best": rows["ours/numpy"]["steps_per_s"] / raw,
    }
    result = {
        "machine": machine_info(),
        "config": {**cfg, "num_envs": n, "people": people, "beams": beams},
        "rows": rows,
        "raw_best": raw_key,
        "ratios": ratios,
        "target": {"ours-TorchRL / raw-best": 0.5},
    }
    text = render(result)
    print(text)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "social_nav_throughput" if not args.quick else "social_nav_throughput_quick"
    (out / f"{stem}.json").write_text(json.dumps(result, indent=2))
    (out / f"{stem}.md").write_text(text)
    return result


if __name__ == "__main__":
    main()
