"""Env throughput of drone2d: ours against the raw MuJoCo batch and the usual peers.

    python -m benchmarks.env_throughput [--quick] [--num-envs 256] [--out benchmarks/results]

Counts env steps per second ("frames" in TorchRL's sense: one env step of one
env = 5 physics frames of 1/60 s) under uniformly random actions, for

1. the raw ``mujoco.batch.Batch`` (random ctrl, ``step(nstep=5)``): the physical limit;
2. our ``Drone2DTask`` (NumPy level: ``step`` + ``reset(done ids)``);
3. our ``BatchedMujocoEnv`` (TorchRL ``step_and_maybe_reset``, one process, 1 torch thread);
4. the same inside a TorchRL ``Collector`` with a random policy;
5. Stable-Baselines3 VecEnvs over (a) our Gymnasium env and (b) a plain Gymnasium
   env on MjModel/MjData (benchmarks/peers/drone2d_plain_gym.py);
6. TorchRL's own ``MujocoEnv`` (backend "mujoco") on the same model, alone and in a
   2-worker ``ParallelEnv``.

Every row is built first (worker processes started), then warmed up (at least 2
calls and ``warm_s`` seconds, which also fixes the number of calls per repeat so
that one repeat takes about ``target_s``); then that fixed number of calls is
timed with ``time.perf_counter``, ``repeats`` times, round-robin over all rows so
that a load spike on this shared machine hits every row alike, and the best repeat
of each row is kept.  Ratios are taken between rows of the same run.  Results go to
``<out>/env_throughput.json`` (every repeat, machine info) and ``<out>/env_throughput.md``.
"""

from __future__ import annotations

import argparse
import functools
import json
import multiprocessing
import os
import time
import traceback
import warnings
from pathlib import Path

from benchmarks.harness import (
    PLAIN_GYM_ID,
    Bench,
    bench_raw_batch,
    bench_result,
    bench_sb3,
    bench_torchrl_mujoco,
    fmt,
    machine_info,
    task_loop_bench,
    time_once,
    torchrl_bench,
    warm_up,
)

REPO = Path(__file__).resolve().parents[1]
OURS_GYM_ID = "torchrl_nav/Drone2D-v0"


# ---- rows ------------------------------------------------------------------------


def bench_task(num_envs: int) -> Bench:
    from torchrl_nav.envs.builder import make_task

    return task_loop_bench(
        make_task({"name": "drone2d"}, num_envs=num_envs, seed=0, nthread=0), "Drone2DTask step + reset(done ids)"
    )


def _make_ours_env(num_envs: int, nthread: int = 0):
    from torchrl_nav.envs.batched import BatchedMujocoEnv
    from torchrl_nav.envs.builder import make_task

    return BatchedMujocoEnv(make_task({"name": "drone2d"}, num_envs=num_envs, seed=0, nthread=nthread))


def bench_torchrl(num_envs: int, nthread: int = 0) -> Bench:
    from torchrl_nav.envs.builder import make_task

    key = "ours/torchrl" if nthread == 0 else f"ours/torchrl/nthread={nthread}"
    return torchrl_bench(
        make_task({"name": "drone2d"}, num_envs=num_envs, seed=0, nthread=nthread),
        key,
        f"BatchedMujocoEnv(nthread={nthread}) step_and_maybe_reset",
    )


def breakdown_torchrl(env, run, steps: int) -> dict:
    """Where one BatchedMujocoEnv step goes: an extra pass with timers on the task's methods."""
    task = env.task
    spent = {"physics_rollout": 0.0, "step": 0.0, "reset": 0.0}

    def timed(attr):
        fn = getattr(task, attr)

        @functools.wraps(fn)
        def wrapper(*a, **kw):
            t = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                spent[attr] += time.perf_counter() - t

        setattr(task, attr, wrapper)  # an instance attribute shadows the method

    for attr in spent:
        timed(attr)
    try:
        t = time.perf_counter()
        run(steps)
        total = time.perf_counter() - t
    finally:
        for attr in spent:
            delattr(task, attr)
    physics = spent["physics_rollout"]
    parts = {
        "physics (Batch.rollout, C)": physics,
        "task step, NumPy + numba (obs, rewards, rules)": spent["step"] - physics,
        "task reset (Batch.reset + NumPy)": spent["reset"],
        "TorchRL/tensordict (EnvBase.step, maybe_reset, specs, TensorDicts)": total - spent["step"] - spent["reset"],
    }
    return {
        "env_steps": steps,
        "seconds": total,
        "ms_per_env_step": {k: 1e3 * v / steps for k, v in parts.items()},
        "fraction": {k: v / total for k, v in parts.items()},
    }


def bench_collector(num_envs: int, steps_per_batch: int = 32) -> Bench:
    from torchrl.collectors import Collector

    env = _make_ours_env(num_envs)
    fpb = num_envs * steps_per_batch
    collector = Collector(env, policy=None, frames_per_batch=fpb, total_frames=-1)
    it = iter(collector)

    def run(k):
        for _ in range(k):
            next(it)

    return Bench(
        "ours/collector",
        f"torchrl Collector(BatchedMujocoEnv, policy=None), {fpb} frames/batch",
        num_envs,
        run,
        fpb,
        close=collector.shutdown,
        extra=lambda: {"frames_per_batch": fpb},
    )


# ---- report ----------------------------------------------------------------------


def _renamed(build, key: str):
    def make(*args):
        bench = build(*args)
        bench.key = key
        return bench

    return make


def build_ratios(rows: dict[str, dict]) -> list[dict]:
    def sps(key):
        row = rows.get(key)
        return None if row is None or row.get("steps_per_s") is None else row["steps_per_s"]

    def best_of(prefix):
        found = {k: r for k, r in rows.items() if k.startswith(prefix) and r.get("steps_per_s") is not None}
        return max(found, key=lambda k: found[k]["steps_per_s"]) if found else None

    sb3 = best_of("sb3/")
    raw = best_of("raw/")  # on a loaded machine the 1-thread batch can beat the 2-thread one
    specs = [
        ("ours-TorchRL / raw-batch (nthread=0)", "ours/torchrl", "raw/nthread=0", 0.5, "target >= 0.5, goal 0.8"),
        (f"ours-TorchRL / raw-batch-best ({raw})", "ours/torchrl", raw, 0.5, "target >= 0.5, goal 0.8"),
        ("ours-collector / raw-batch (nthread=0)", "ours/collector", "raw/nthread=0", None, ""),
        (f"ours-collector / raw-batch-best ({raw})", "ours/collector", raw, None, ""),
        (f"ours-numpy / raw-batch-best ({raw})", "ours/numpy", raw, None, "(reference)"),
        (f"ours-TorchRL / SB3-best ({sb3})", "ours/torchrl", sb3, 3.0, "target >= 3"),
        ("raw-batch-best / SB3-best", raw, sb3, None, "(reference: the ceiling of ours/SB3)"),
        (
            "ours-TorchRL / TorchRL-MujocoEnv-ParallelEnv",
            "ours/torchrl",
            "torchrl-mujocoenv/parallel",
            20.0,
            "target >= 20",
        ),
    ]
    big = best_of("scale/ours")
    if big:
        raw_big = best_of("scale/raw")
        specs += [
            (f"{big} / {raw_big}", big, raw_big, None, "(4x the envs)"),
            (f"{big} / SB3-best ({sb3})", big, sb3, None, "(4x the envs)"),
        ]
    out = []
    for name, num, den, target, note in specs:
        a, b = (sps(num) if num else None), (sps(den) if den else None)
        value = a / b if a is not None and b else None
        out.append(
            {
                "name": name,
                "numerator": num,
                "denominator": den,
                "value": value,
                "target": target,
                "met": None if target is None or value is None else value >= target,
                "note": note,
            }
        )
    return out


def table_lines(rows: dict[str, dict], ratios: list[dict], cfg: dict, markdown: bool) -> list[str]:
    best = f"best of {cfg['repeats']}"
    header = ["row", "what", "envs", f"env steps/s ({best})", "repeats (steps/s)"]
    body = []
    for key, r in rows.items():
        if r.get("steps_per_s") is None:
            body.append([key, r["label"], str(r.get("envs", "")), "FAILED", r.get("error", "")[:80]])
            continue
        reps = " / ".join(fmt(x) for x in r["steps_per_s_repeats"])
        body.append([key, r["label"], str(r["envs"]), fmt(r["steps_per_s"]), reps])
    lines = []
    if markdown:
        lines.append("| " + " | ".join(header) + " |")
        lines.append("|" + "|".join(["---"] * 3 + ["---:", "---:"]) + "|")
        lines += ["| " + " | ".join(b) + " |" for b in body]
        lines += ["", "| ratio | value | target | met |", "|---|---:|---:|---|"]
        for q in ratios:
            v = "n/a" if q["value"] is None else f"{q['value']:.2f}"
            t = "" if q["target"] is None else f">= {q['target']:g}"
            m = "" if q["met"] is None else ("yes" if q["met"] else "NO")
            lines.append(f"| {q['name']} | {v} | {t} | {m} |")
    else:
        widths = [max(len(header[i]), *(len(b[i]) for b in body)) for i in range(len(header))]
        sep = "  "
        lines.append(sep.join(h.ljust(w) for h, w in zip(header, widths, strict=True)))
        lines.append(sep.join("-" * w for w in widths))
        for b in body:
            lines.append(
                sep.join(
                    [b[0].ljust(widths[0]), b[1].ljust(widths[1]), b[2].rjust(widths[2]), b[3].rjust(widths[3]), b[4]]
                )
            )
        lines.append("")
        for q in ratios:
            v = "n/a" if q["value"] is None else f"{q['value']:.2f}"
            flag = "" if q["met"] is None else ("  [met]" if q["met"] else "  [NOT met]")
            lines.append(f"{q['name']:<62} {v:>7}  {q['note']}{flag}")
    return lines


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs, for a smoke test")
    ap.add_argument("--num-envs", type=int, default=256)
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    args = ap.parse_args(argv)

    warnings.filterwarnings("ignore", module="gymnasium")
    warnings.filterwarnings("ignore", category=UserWarning, module="torchrl")
    # SB3's SubprocVecEnv forks its workers from a forkserver: import the envs there once,
    # not once per worker (startup is not timed, but 8 fresh torch imports take long on 2 cores)
    multiprocessing.set_forkserver_preload(["torchrl_nav", "benchmarks.peers.drone2d_plain_gym"])
    import torch

    torch.set_num_threads(1)
    cfg = (
        {"target_s": 0.15, "repeats": 2, "warm_s": 0.05}
        if args.quick
        else {"target_s": 0.6, "repeats": 7, "warm_s": 0.3}
    )
    n = args.num_envs
    info = machine_info()
    t_start = time.perf_counter()
    failed: dict[str, dict] = {}
    mujocoenv_status: dict = {}

    builders = [(f"raw/nthread={t}", bench_raw_batch, (n, t)) for t in (0, 1)]
    builders += [
        ("ours/numpy", bench_task, (n,)),
        ("ours/torchrl", bench_torchrl, (n,)),
        ("ours/torchrl/nthread=1", bench_torchrl, (n, 1)),  # reference: the pool's worth here
        ("ours/collector", bench_collector, (n,)),
    ]
    # how the fixed per-step Python cost amortises: the same two rows with 4x the envs
    builders += [
        ("scale/raw", _renamed(bench_raw_batch, f"scale/raw-{4 * n}"), (4 * n, 0)),
        ("scale/ours", _renamed(bench_torchrl, f"scale/ours-torchrl-{4 * n}"), (4 * n,)),
    ]
    for gym_id, tag in ((OURS_GYM_ID, "ours-gym"), (PLAIN_GYM_ID, "plain-gym")):
        for vec, k in (("DummyVecEnv", 8), ("SubprocVecEnv", 2), ("SubprocVecEnv", 8)):
            builders.append((f"sb3/{tag}/{vec}x{k}", bench_sb3, (gym_id, tag, vec, k)))
    builders.append(("torchrl-mujocoenv/*", bench_torchrl_mujoco, (2, mujocoenv_status)))

    benches: list[Bench] = []
    for key, build, bargs in builders:  # every row is built first (processes started) ...
        print(f"build {key}", flush=True)
        try:
            made = build(*bargs)
            benches += made if isinstance(made, list) else [made]
        except Exception as err:  # noqa: BLE001  (one broken peer must not lose the other rows)
            failed[key] = {
                "steps_per_s": None,
                "label": key,
                "envs": "",
                "error": f"{type(err).__name__}: {err}",
                "traceback": traceback.format_exc(),
            }
            print(f"    FAILED: {failed[key]['error']}", flush=True)
        torch.set_num_threads(1)  # ParallelEnv adjusts the parent's torch threads
    for b in benches:  # ... then warmed up ...
        warm_up(b, cfg["target_s"], cfg["warm_s"])
    for rep in range(cfg["repeats"]):  # ... then timed round-robin, so every row sees the same machine load
        print(f"repeat {rep + 1}/{cfg['repeats']}", flush=True)
        for b in benches:
            time_once(b)
    rows = {b.key: bench_result(b) for b in benches}
    rows.update(failed)
    breakdown = None
    ours = next((b for b in benches if b.key == "ours/torchrl"), None)
    if ours is not None:
        breakdown = breakdown_torchrl(ours.env, ours.run, ours.calls)
    for b in benches:
        try:
            b.close()
        except Exception:  # noqa: BLE001
            pass
    ratios = build_ratios(rows)
    info["loadavg_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    return finish(args, cfg, info, rows, ratios, breakdown, mujocoenv_status, time.perf_counter() - t_start)


def finish(args, cfg, info, rows, ratios, breakdown, mujocoenv_status, total) -> dict:
    method = (
        f"uniformly random actions; every row built and warmed up first, then a fixed number of calls "
        f"per row (~{cfg['target_s']} s) timed with time.perf_counter, {cfg['repeats']} repeats taken "
        f"round-robin over all rows (same machine load for all), best repeat kept; an env step = "
        f"5 physics frames of drone2d (1/60 s each)"
    )
    print()
    print(f"drone2d env steps per second, {info['cpus_usable']} CPUs ({info['cpu_model']}), {info['date']}")
    print(method)
    print()
    for line in table_lines(rows, ratios, cfg, markdown=False):
        print(line)
    if mujocoenv_status.get("error"):
        print(f"\nTorchRL MujocoEnv rows: {mujocoenv_status['error']}")
        print(f"  -> fell back to: {mujocoenv_status['impl']}")
    if breakdown:
        print(f"\nwhere ours/torchrl spends a step (an extra, instrumented pass of {breakdown['env_steps']} steps):")
        for k, ms in breakdown["ms_per_env_step"].items():
            print(f"  {k:<70} {ms:7.3f} ms  {100 * breakdown['fraction'][k]:5.1f} %")
    print(f"\nload average start {info['loadavg_start']}, end {info['loadavg_end']}; total {total:.0f} s")

    out = Path(args.out)
    if not out.is_absolute():
        out = Path.cwd() / out
    out.mkdir(parents=True, exist_ok=True)
    result = {
        "benchmark": "drone2d env throughput",
        "unit": "env steps per second (TorchRL frames)",
        "method": method,
        "quick": bool(args.quick),
        "num_envs": args.num_envs,
        "settings": cfg,
        "machine": info,
        "rows": rows,
        "ratios": ratios,
        "ours_torchrl_breakdown": breakdown,
        "torchrl_mujocoenv": mujocoenv_status,
        "total_seconds": total,
    }
    (out / "env_throughput.json").write_text(json.dumps(result, indent=2) + "\n")
    md = [
        f"# drone2d env throughput ({info['date']})",
        "",
        f"{info['cpus_usable']} CPUs ({info['cpu_model']}); "
        + ", ".join(f"{k} {v}" for k, v in info["versions"].items())
        + ".",
        "",
        method + ("; **--quick run**" if args.quick else "") + ".",
        "",
    ]
    md += table_lines(rows, ratios, cfg, markdown=True)
    if mujocoenv_status.get("error"):
        md += ["", f"TorchRL MujocoEnv rows: {mujocoenv_status['error']}; fell back to {mujocoenv_status['impl']}."]
    if breakdown:
        md += [
            "",
            "Where ours/torchrl spends an env step (instrumented extra pass):",
            "",
            "| part | ms per step | share |",
            "|---|---:|---:|",
        ]
        md += [
            f"| {k} | {ms:.3f} | {100 * breakdown['fraction'][k]:.1f} % |"
            for k, ms in breakdown["ms_per_env_step"].items()
        ]
    (out / "env_throughput.md").write_text("\n".join(md) + "\n")
    print(f"wrote {out / 'env_throughput.json'} and {out / 'env_throughput.md'}")
    return result


if __name__ == "__main__":
    main()
