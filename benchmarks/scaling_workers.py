"""Collection throughput with 1 and 2 workers: worker processes (multisync) and Ray actors, with the
single in-process collector (sync) as the reference.

    python -m benchmarks.scaling_workers [--seconds 2] [--repeats 3] [--envs 256] [--steps 16] [--out ...]

Every row is built by torchrl_nav.collectors.make_collector from the config a training run would use
(collector=sync|multisync|ray, collector.num_workers=W, env.nthread=W so that each worker's batched env
gets one MuJoCo thread); every worker steps ``--envs`` drone2d simulations with the default PPO actor
(64x64, sampling actions), ``--steps`` steps per batch, so W workers deliver W x envs x steps frames per
batch.  A row's rate is the frames the trainer receives per second of iterating the collector, the weights
pushed after every batch as train.py does (no learning in between: this is the collection ceiling).

All five rows are built first (worker processes and Ray actors started; start-up is reported, not timed),
each warmed up, then timed round-robin: every repeat visits every row, so a load spike on this shared
machine hits them alike; idle rows' workers wait without using a core.  One local Ray (loopback only)
holds the CPUs for both Ray rows.  Best repeat kept.  Results: <out>/scaling_workers.json and .md.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import os
import tempfile
import time
import warnings
from pathlib import Path

from benchmarks.harness import composed_config, machine_info

REPO = Path(__file__).resolve().parents[1]


class Row:
    """One collector being timed: ``run(k)`` takes k batches and pushes the weights after each."""

    def __init__(self, key: str, cfg, collector, frames_per_batch: int, build_s: float):
        from torchrl_nav.collectors import push_weights

        self.key, self.cfg, self.collector, self.fpb, self.build_s = key, cfg, collector, frames_per_batch, build_s
        self.it = iter(collector)
        self.calls, self.seconds = 0, []
        self._push = push_weights

    def run(self, k: int) -> None:
        for _ in range(k):
            next(self.it)
            self._push(self.cfg, self.collector)

    def warm_up(self, target_s: float, warm_s: float) -> None:
        self.run(2)  # first batches: worker start-up, buffer allocation
        t0, n = time.perf_counter(), 0
        while n < 2 or time.perf_counter() - t0 < warm_s:
            self.run(1)
            n += 1
        rate = n / (time.perf_counter() - t0)
        self.calls = max(1, math.ceil(target_s * rate))

    def time_once(self) -> None:
        t = time.perf_counter()
        self.run(self.calls)
        self.seconds.append(time.perf_counter() - t)

    def result(self) -> dict:
        fps = [self.calls * self.fpb / s for s in self.seconds]
        return {
            "fps": max(fps),
            "fps_repeats": fps,
            "batches_per_repeat": self.calls,
            "frames_per_batch": self.fpb,
            "build_s": self.build_s,
        }

    def close(self) -> None:
        from torchrl_nav.collectors import close_collector

        close_collector(self.cfg, self.collector)


def build_row(name: str, workers: int, args, tmp: Path) -> Row:
    """A collector exactly as train.py builds it for this collector config."""
    from torchrl_nav.algos import make_agent
    from torchrl_nav.collectors import make_collector
    from torchrl_nav.config import plan_run
    from torchrl_nav.envs.builder import make_env

    fpb = workers * args.envs * args.steps
    cfg = composed_config(
        [
            f"collector={name}",
            f"collector.num_workers={workers}",
            f"env.num_envs={args.envs}",
            f"env.nthread={workers}",
            "algo=ppo",
            f"algo.frames_per_batch={fpb}",
            f"run_dir={tmp / f'{name}{workers}'}",
            "progress=false",
            "logger=none",
        ]
    )
    plan = plan_run(cfg)
    main_env = make_env(cfg.env, args.envs, cfg.seed, action_mode=plan.action_mode, nthread=1)
    agent = make_agent(cfg.algo, main_env)
    t = time.perf_counter()
    collector = make_collector(cfg, plan, agent.policy, 10**12, main_env)
    row = Row(f"{name}x{workers}" if name != "sync" else "sync", cfg, collector, fpb, 0.0)
    row.run(1)  # Ray starts its actors lazily: start-up ends with the first batch
    row.build_s = time.perf_counter() - t
    return row


def time_phase(rows: list[Row], args) -> float:
    """Warm up, then time round-robin; return the cores other processes kept busy meanwhile."""
    for row in rows:
        row.warm_up(args.seconds, min(1.0, args.seconds / 2))
    ours, t0, busy0 = _our_cpu_s(), time.perf_counter(), _busy_cpu_s()
    for rep in range(args.repeats):
        print(f"  repeat {rep + 1}/{args.repeats}", flush=True)
        for row in rows:
            row.time_once()
    wall = time.perf_counter() - t0
    return max(0.0, (_busy_cpu_s() - busy0) - (_our_cpu_s() - ours)) / wall


def _busy_cpu_s() -> float:
    import psutil

    t = psutil.cpu_times()
    return t.user + t.nice + t.system + getattr(t, "irq", 0.0) + getattr(t, "softirq", 0.0)


def _our_cpu_s() -> float:
    """CPU seconds of this process and every descendant (worker processes, the local Ray and its actors)."""
    import psutil

    total = 0.0
    for proc in [psutil.Process(), *psutil.Process().children(recursive=True)]:
        try:
            t = proc.cpu_times()
            total += t.user + t.system
        except psutil.Error:
            pass
    return total


def cost_model(fps1: float, fps2: float, cores: int) -> dict:
    """Per-frame worker cost s (parallel over workers) and trainer-side cost g (serial: gathering,
    copying, weight pushes), from 1/fps(W) = s / W + g at W = 1, 2; then fps(W) for more workers,
    one core each plus one for the trainer."""
    s = 2 * (1 / fps1 - 1 / fps2)
    g = max(0.0, 1 / fps1 - s)
    predicted = {w: 1 / (s / w + g) if s > 0 else None for w in (1, 2, 4, 8, 16)}
    return {
        "worker_us_per_frame": 1e6 * s,
        "trainer_us_per_frame": 1e6 * g,
        "ceiling_fps": (1 / g) if g > 0 else None,
        "predicted_fps": predicted,
        "note": f"fit on W=1,2 measured with {cores} CPUs; W workers need W+1 free cores",
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=1.0, help="target length of one timed repeat of a row")
    ap.add_argument("--repeats", type=int, default=6, help="round-robin repeats (best kept)")
    ap.add_argument("--envs", type=int, default=256, help="simulations per worker")
    ap.add_argument("--steps", type=int, default=16, help="env steps per batch per worker")
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore")
    import torch

    torch.set_num_threads(1)
    info = machine_info()
    for pkg in ("ray", "hydra-core"):
        info["versions"][pkg] = importlib.metadata.version(pkg)
    t_start = time.perf_counter()
    from omegaconf import OmegaConf

    from torchrl_nav.collectors import acquire_ray

    tmp = Path(tempfile.mkdtemp(prefix="scaling_workers_"))
    layout = [("sync", 1), ("multisync", 1), ("multisync", 2), ("ray", 1), ("ray", 2)]
    lease = acquire_ray(OmegaConf.create({"address": None, "object_store_mb": 300}), 3)  # both Ray rows at once
    built: list[Row] = []
    try:
        for name, workers in layout:
            print(f"build {name} x{workers}", flush=True)
            built.append(build_row(name, workers, args, tmp))
        info["cores_busy_elsewhere"] = time_phase(built, args)
        rows = {row.key: row.result() for row in built}
    finally:
        for row in built:
            row.close()
        lease.release()
    info["loadavg_end"] = list(os.getloadavg())
    return finish(args, info, rows, time.perf_counter() - t_start)


def finish(args, info, rows, total) -> dict:
    fps = {k: v["fps"] for k, v in rows.items()}
    ratios = {
        "multisync x2 / x1": fps["multisyncx2"] / fps["multisyncx1"],
        "ray x2 / x1": fps["rayx2"] / fps["rayx1"],
        "multisync x1 / sync": fps["multisyncx1"] / fps["sync"],
        "ray x1 / sync": fps["rayx1"] / fps["sync"],
    }
    cores = info["cpus_usable"]
    models = {
        "multisync": cost_model(fps["multisyncx1"], fps["multisyncx2"], cores),
        "ray": cost_model(fps["rayx1"], fps["rayx2"], cores),
    }
    goal = 1.7
    result = {
        "benchmark": "collection fps vs workers (drone2d)",
        "unit": "frames (env steps) per second",
        "settings": {
            "seconds": args.seconds,
            "repeats": args.repeats,
            "envs_per_worker": args.envs,
            "steps_per_batch": args.steps,
            "policy": "PPO actor 64x64 (default algo=ppo)",
        },
        "machine": info,
        "rows": rows,
        "ratios": ratios,
        "cost_model": models,
        "goal": f"2 workers >= {goal}x 1 worker",
        "total_seconds": total,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "scaling_workers.json").write_text(json.dumps(result, indent=2, default=str) + "\n")
    md = markdown(result, goal)
    (out / "scaling_workers.md").write_text(md)
    print(md)
    print(f"wrote {out / 'scaling_workers.json'} and {out / 'scaling_workers.md'}")
    return result


def markdown(result: dict, goal: float) -> str:
    info, rows, s = result["machine"], result["rows"], result["settings"]
    lines = [
        f"# Collection throughput vs workers, drone2d ({info['date']})",
        "",
        f"{info['cpus_usable']} CPUs ({info['cpu_model']}), load average {info['loadavg_start'][0]:.2f} at start, "
        f"{info['loadavg_end'][0]:.2f} at end; other processes kept {info['cores_busy_elsewhere']:.2f} cores "
        "busy while the rows were timed (the machine is shared); "
        + ", ".join(f"{k} {v}" for k, v in info["versions"].items())
        + ".",
        "",
        f"Each worker: {s['envs_per_worker']} simulations, 1 MuJoCo thread, {s['steps_per_batch']} steps per "
        f"batch, {s['policy']}; best of {s['repeats']} repeats of ~{s['seconds']} s, round-robin over all "
        "rows; weights pushed after every batch; no learning (the collection ceiling).",
        "",
        "| row | frames/batch | frames/s (best) | repeats | s to first batch |",
        "|---|---:|---:|---|---:|",
    ]
    for k, r in rows.items():
        reps = ", ".join(f"{x:,.0f}" for x in r["fps_repeats"])
        lines.append(f"| {k} | {r['frames_per_batch']:,} | {r['fps']:,.0f} | {reps} | {r['build_s']:.1f} |")
    lines += ["", "| ratio | value |", "|---|---:|"]
    lines += [f"| {k} | {v:.2f} |" for k, v in result["ratios"].items()]
    verdict = {k: result["ratios"][k] >= goal for k in ("multisync x2 / x1", "ray x2 / x1")}
    lines += [
        "",
        f"Goal {result['goal']}: " + "; ".join(f"{k} {'met' if ok else 'not met'}" for k, ok in verdict.items()) + ".",
        "",
        "## Cost model",
        "",
        "1/fps(W) = s / W + g: s is a worker's cost per frame (env step, policy, its copy of the batch; runs "
        "in parallel), g the trainer's per-frame cost (receiving and stacking batches, pushing weights; "
        "serial), fitted on W = 1, 2.  With one free core per worker plus one for the trainer:",
        "",
        "| collector | s (us/frame) | g (us/frame) | W=4 | W=8 | W=16 | ceiling 1/g |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, m in result["cost_model"].items():
        p = m["predicted_fps"]
        cells = [f"{p[w]:,.0f}" if p[w] else "n/a" for w in (4, 8, 16)]
        ceiling = f"{m['ceiling_fps']:,.0f}" if m["ceiling_fps"] else "n/a"
        lines.append(
            f"| {name} | {m['worker_us_per_frame']:.2f} | {m['trainer_us_per_frame']:.2f} | "
            + " | ".join(cells)
            + f" | {ceiling} |"
        )
    lines += [
        "",
        f"The fit uses this run's rates, measured while other processes kept "
        f"{info['cores_busy_elsewhere']:.2f} of the {info['cpus_usable']} cores busy, so both s and g carry "
        "that contention.",
        "",
        "On this 2-core machine two workers already take both cores, so the trainer's share (and "
        "whatever else runs here) comes out of theirs; in training the learner's updates need cores "
        "too.  More cores add throughput while s / W is large against g; as s / W approaches g the trainer "
        "becomes the bottleneck (fps tends to 1/g), and larger batches per worker amortise its per-batch "
        "part.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
