"""Per-task peer throughput: ours beside raw MuJoCo, Stable-Baselines3 and TorchRL's MujocoEnv, in one run.

    python -m benchmarks.task_peers [--quick] [--tasks drone2d social_nav maze target_follow kuka_grasp]
                                    [--num-envs N] [--repeats R] [--target-s S] [--out benchmarks/results]

For every task at num_envs 256 (kuka_grasp 64: it renders an image per env step), at the task's
default settings, env steps per second under uniformly random actions of

raw        the limit: the task's model and sensors in ``mujoco.batch.Batch`` and nothing else
           (the task's point in benchmarks/harness.py, as benchmarks/scaling.py draws it);
ours       ``BatchedMujocoEnv(task).step_and_maybe_reset`` (the same point's other row);
sb3        Stable-Baselines3 ``DummyVecEnv(8)`` and ``SubprocVecEnv(2)`` over ``REGISTERED[task].gym_id``, our
           task as a single-env Gymnasium env (one MuJoCo sim each, the same task code); the best
           of the two is the SB3 figure;
mujocoenv  TorchRL's ``MujocoEnv`` (backend "mujoco"), alone and in ``ParallelEnv(2)``: for drone2d
           env_throughput.py's peer (drone2d's rules, benchmarks/harness.py), for the others
           benchmarks/peers/mujocoenv_generic.py, physics only (no LiDAR/people/rendering/rules),
           so it does less work than ours.  If MujocoEnv cannot run a task, its error is recorded
           and the rows are left out.

The issue's targets, per task: ours/raw >= 0.5; ours/SB3 >= 3 where the limit allows it (raw/SB3
>= 3; otherwise n/a, and raw/SB3 is reported beside it); ours / MujocoEnv-ParallelEnv >= 20, by the
same rule (n/a where raw / MujocoEnv < 20: its physics-only peer does less work than the raw limit).

Timing as in benchmarks/harness.py, one task at a time: every row of the task built
(worker processes started), warmed up, then ``--repeats`` repeats of about ``--target-s`` s taken
round-robin over the task's rows, so a load spike hits them alike; best repeat kept; the task's
rows and workers are closed before the next task.  Defaults 5 x 0.6 s, ``--quick`` 3 x 0.3 s.
Writes ``task_peers.json`` (every repeat of every row, machine, settings, commit) and
``task_peers.md`` (one table) to ``--out``.
"""

from __future__ import annotations

import argparse
import functools
import json
import multiprocessing
import os
import shlex
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: kuka_grasp renders headless

from benchmarks.harness import (  # noqa: E402
    SOCIAL_NAV_DEFAULTS,
    TASKS,
    Bench,
    bench_result,
    bench_sb3,
    bench_torchrl_mujoco,
    drone2d_point,
    fmt,
    kuka_point,
    kuka_task,
    machine_info,
    machine_summary,
    markdown_table,
    maze_point,
    maze_task,
    social_nav_point,
    social_nav_task,
    target_follow_point,
    target_follow_task,
    time_once,
    torchrl_loop,
    warm_up,
)

REPO = Path(__file__).resolve().parents[1]
SB3_VECS = (("DummyVecEnv", 8), ("SubprocVecEnv", 2))
MUJOCOENV_WORKERS = 2
TARGETS = {"raw": 0.5, "sb3": 3.0, "mujocoenv": 20.0}  # ours / peer, from the issue
RAW, OURS, MUJOCOENV_PARALLEL = "raw", "ours/torchrl", "torchrl-mujocoenv/parallel"  # row keys


# ---- what is measured per task ------------------------------------------------------------


@dataclass(frozen=True)
class TaskSetup:
    num_envs: int
    point: Callable[[int], tuple[Bench, Bench]]  # the task's (raw, ours) point at num_envs
    mujocoenv: Callable[[int, dict], list[Bench]]  # (workers, status) -> the MujocoEnv rows
    params: dict  # the settings the rows share, for the report


def generic_mujocoenv_rows(build_probe: Callable[[], object], workers: int, status: dict) -> list[Bench]:
    """PhysicsOnlyMujocoEnv over the probe task's model (written to a temp XML): one env in process,
    and a ParallelEnv of ``workers``."""
    from torchrl.envs import ParallelEnv

    from benchmarks.peers.mujocoenv_generic import PEER_NOTE, compiled_xml, make_physics_env

    status.update(
        impl="benchmarks/peers/mujocoenv_generic.py PhysicsOnlyMujocoEnv (backend='mujoco')", note=PEER_NOTE, error=None
    )
    workdir = tempfile.TemporaryDirectory(prefix="task_peers_")  # until the workers have loaded the XML
    try:
        probe, xml = compiled_xml(build_probe, Path(workdir.name))
        factory = functools.partial(make_physics_env, str(xml), probe.frame_skip, probe.max_steps)
        single = factory()
        penv = ParallelEnv(workers, factory)
        penv.set_seed(0)
        parallel_loop = torchrl_loop(penv)  # its reset starts the workers
    except Exception as err:
        status["error"] = f"MujocoEnv could not run: {type(err).__name__}: {err}"
        workdir.cleanup()
        raise
    status.update(frame_skip=probe.frame_skip, max_steps=probe.max_steps)
    name = f"PhysicsOnlyMujocoEnv(frame_skip={probe.frame_skip})"

    def close_parallel():
        penv.close()
        workdir.cleanup()

    return [
        Bench(
            "torchrl-mujocoenv/single",
            f"{name}, 1 env, in process ({PEER_NOTE})",
            1,
            torchrl_loop(single),
            1,
            close=single.close,
        ),
        Bench(
            MUJOCOENV_PARALLEL,
            f"ParallelEnv({workers}, {name}) ({PEER_NOTE})",
            workers,
            parallel_loop,
            workers,
            close=close_parallel,
        ),
    ]


def drone2d_mujocoenv_rows(workers: int, status: dict) -> list[Bench]:
    """env_throughput.py's MujocoEnv rows: drone2d's peer carries its rules, unlike the generic one."""
    rows = bench_torchrl_mujoco(workers, status)
    status.setdefault("note", "drone2d's rules (benchmarks/peers/drone2d_plain_gym.py)")
    return rows


def task_setups() -> dict[str, TaskSetup]:
    from torchrl_nav.envs.builder import task_params

    people, beams = SOCIAL_NAV_DEFAULTS["people"], SOCIAL_NAV_DEFAULTS["beams"]
    size = task_params("kuka_grasp", {}).image_size  # the task's default (conf/env/kuka_grasp.yaml agrees)

    def generic(probe):
        return functools.partial(generic_mujocoenv_rows, probe)

    return {
        "drone2d": TaskSetup(256, drone2d_point, drone2d_mujocoenv_rows, {}),
        "social_nav": TaskSetup(
            256,
            lambda n: social_nav_point(n, people, beams),
            generic(lambda: social_nav_task(1, people, beams)),
            {"people": people, "beams": beams},
        ),
        "maze": TaskSetup(
            256,
            lambda n: maze_point(n, None),
            generic(lambda: maze_task(1, None)),
            {"beams": "task default (25, forward fan)"},
        ),
        "target_follow": TaskSetup(
            256,
            lambda n: target_follow_point(n, "kinematic"),
            generic(lambda: target_follow_task(1, "kinematic")),
            {"robot": "kinematic"},
        ),
        "kuka_grasp": TaskSetup(
            64, lambda n: kuka_point(n, size), generic(lambda: kuka_task(1, size, 0)), {"image_size": size}
        ),
    }


# ---- measuring one task -------------------------------------------------------------------


def _failure(key: str, err: Exception) -> dict:
    print(f"    {key} FAILED: {type(err).__name__}: {err}", flush=True)
    return {
        "steps_per_s": None,
        "label": key,
        "error": f"{type(err).__name__}: {err}",
        "traceback": traceback.format_exc(),
    }


def point_rows(setup: TaskSetup, num_envs: int) -> list[Bench]:
    """The task's (raw, ours) point under one name for every task (its builders name them per task)."""
    raw, ours = setup.point(num_envs)
    raw.key, ours.key = RAW, OURS
    return [raw, ours]


def build_rows(task: str, setup: TaskSetup, num_envs: int, status: dict) -> tuple[list[Bench], dict]:
    """Every row of one task, processes started; a builder that fails is recorded, not fatal."""
    import torch

    from torchrl_nav.tasks import TASKS as REGISTERED

    builders = [("raw+ours", functools.partial(point_rows, setup, num_envs))]
    builders += [
        (f"sb3/{vec}x{k}", functools.partial(bench_sb3, REGISTERED[task].gym_id, "ours-gym", vec, k))
        for vec, k in SB3_VECS
    ]
    builders.append(("torchrl-mujocoenv", functools.partial(setup.mujocoenv, MUJOCOENV_WORKERS, status)))
    benches, failed = [], {}
    for key, build in builders:
        print(f"  build {key}", flush=True)
        try:
            made = build()
            benches += made if isinstance(made, list) else [made]
        except Exception as err:  # noqa: BLE001  (one broken peer must not lose the other rows)
            failed[key] = _failure(key, err)
        torch.set_num_threads(1)  # ParallelEnv adjusts the parent's torch threads
    return benches, failed


def _guarded(benches: list[Bench], failed: dict, step: Callable[[Bench], object]) -> list[Bench]:
    """Apply ``step`` to every row; a row that raises (a dead worker) is dropped and recorded."""
    alive = []
    for bench in benches:
        try:
            step(bench)
            alive.append(bench)
        except Exception as err:  # noqa: BLE001
            failed[bench.key] = _failure(bench.key, err)
            _close(bench)
    return alive


def _close(bench: Bench) -> None:
    try:
        bench.close()
    except Exception:  # noqa: BLE001  (closing is tidying up, not a result)
        pass


def measure_task(task: str, setup: TaskSetup, num_envs: int, cfg: dict) -> dict:
    """Build, warm up, then time the task's rows round-robin; close them all before returning."""
    print(f"{task} at num_envs={num_envs}", flush=True)
    status: dict = {}
    benches, failed = build_rows(task, setup, num_envs, status)
    benches = _guarded(benches, failed, lambda b: warm_up(b, cfg["target_s"], cfg["warm_s"]))
    for _ in range(cfg["repeats"]):
        benches = _guarded(benches, failed, time_once)
    rows = {b.key: bench_result(b) for b in benches}
    rows.update(failed)
    for bench in benches:
        _close(bench)
    return {"num_envs": num_envs, "params": setup.params, "rows": rows, "mujocoenv": status, "summary": summarise(rows)}


def _sps(rows: dict, key: str | None) -> float | None:
    return None if key is None or key not in rows else rows[key].get("steps_per_s")


def _ratio(a: float | None, b: float | None) -> float | None:
    return a / b if a is not None and b else None


def _meets(value: float | None, target: float) -> bool | None:
    return None if value is None else value >= target


def summarise(rows: dict) -> dict:
    """The ratios of one task, all between rows of this run, and the issue's flags."""
    timed_sb3 = [k for k in rows if k.startswith("sb3/") and _sps(rows, k) is not None]
    sb3 = max(timed_sb3, key=lambda k: _sps(rows, k), default=None)
    raw, ours, sb3_sps = _sps(rows, RAW), _sps(rows, OURS), _sps(rows, sb3)
    mujocoenv = _sps(rows, MUJOCOENV_PARALLEL)
    ours_raw, ours_sb3, raw_sb3 = _ratio(ours, raw), _ratio(ours, sb3_sps), _ratio(raw, sb3_sps)
    ours_mujocoenv, raw_mujocoenv = _ratio(ours, mujocoenv), _ratio(raw, mujocoenv)
    sb3_applies = raw_sb3 is not None and raw_sb3 >= TARGETS["sb3"]  # "where the raw limit allows it"
    # the same rule for MujocoEnv: its generic peer does physics only (no rays, people or images),
    # so where even the raw limit of our work is under 20x of it, no env of ours could reach 20x
    mujocoenv_applies = raw_mujocoenv is not None and raw_mujocoenv >= TARGETS["mujocoenv"]
    return {
        "raw": raw,
        "ours": ours,
        "ours_over_raw": ours_raw,
        "sb3_best": sb3,
        "sb3": sb3_sps,
        "ours_over_sb3": ours_sb3,
        "raw_over_sb3": raw_sb3,
        "mujocoenv_parallel": mujocoenv,
        "ours_over_mujocoenv": ours_mujocoenv,
        "raw_over_mujocoenv": raw_mujocoenv,
        "targets": TARGETS,
        "sb3_target_applies": sb3_applies,
        "mujocoenv_target_applies": mujocoenv_applies,
        "meets": {
            "raw": _meets(ours_raw, TARGETS["raw"]),
            "sb3": _meets(ours_sb3, TARGETS["sb3"]) if sb3_applies else None,
            "mujocoenv": _meets(ours_mujocoenv, TARGETS["mujocoenv"]) if mujocoenv_applies else None,
        },
    }


# ---- report -------------------------------------------------------------------------------

HEADER = [
    "task",
    "envs",
    "raw steps/s",
    "ours steps/s",
    "ours/raw",
    "SB3 best steps/s (vec)",
    "ours/SB3",
    "raw/SB3 (limit)",
    f"MujocoEnv ParallelEnv({MUJOCOENV_WORKERS}) steps/s",
    "ours/MujocoEnv",
    "raw/MujocoEnv (limit)",
    f">= {TARGETS['raw']:g} raw",
    f">= {TARGETS['sb3']:g}x SB3",
    f">= {TARGETS['mujocoenv']:g}x MujocoEnv",
]


def _num(x: float | None) -> str:
    return "FAILED" if x is None else fmt(x)


def _times(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.2f}"


def _flag(met: bool | None) -> str:
    return "n/a" if met is None else ("yes" if met else "NO")


def table_body(tasks: dict) -> list[list[str]]:
    body = []
    for task, result in tasks.items():
        s = result["summary"]
        sb3 = _num(s["sb3"]) + (f" ({s['sb3_best'].rsplit('/', 1)[-1]})" if s["sb3_best"] else "")
        body.append(
            [
                task,
                str(result["num_envs"]),
                _num(s["raw"]),
                _num(s["ours"]),
                _times(s["ours_over_raw"]),
                sb3,
                _times(s["ours_over_sb3"]),
                _times(s["raw_over_sb3"]),
                _num(s["mujocoenv_parallel"]),
                _times(s["ours_over_mujocoenv"]),
                _times(s["raw_over_mujocoenv"]),
                _flag(s["meets"]["raw"]),
                _flag(s["meets"]["sb3"]),
                _flag(s["meets"]["mujocoenv"]),
            ]
        )
    return body


def aligned(header: list[str], body: list[list[str]]) -> list[str]:
    widths = [max(len(row[i]) for row in [header, *body]) for i in range(len(header))]

    def line(row):  # the task name left-aligned, the numbers right-aligned
        return "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True)))

    return [line(header), "  ".join("-" * w for w in widths), *map(line, body)]


def notes(tasks: dict) -> list[str]:
    """What each task's MujocoEnv peer is, and every row that failed."""
    out = []
    for task, result in tasks.items():
        status = result["mujocoenv"]
        if status.get("note"):
            out.append(
                f"{task}: MujocoEnv peer = {status.get('impl', '?')}; {status['note']}"
                + (f"; {status['error']}" if status.get("error") else "")
            )
        for key, row in result["rows"].items():
            if row.get("steps_per_s") is None:
                out.append(f"{task}: row {key} FAILED: {row['error']}")
    return out


def method_sentence(cfg: dict) -> str:
    return (
        f"Env steps per second under uniformly random actions, one task at a time: all its rows built, "
        f"warmed up, then best of {cfg['repeats']} repeats of ~{cfg['target_s']} s taken round-robin over "
        f"them; raw = the task's model and sensors in mujoco.batch.Batch (benchmarks/scaling.py), ours = "
        f"BatchedMujocoEnv step_and_maybe_reset, SB3 = best of {', '.join(f'{v}({k})' for v, k in SB3_VECS)} "
        f"over the task's Gymnasium env, MujocoEnv = TorchRL's MujocoEnv in ParallelEnv({MUJOCOENV_WORKERS})."
    )


def write_markdown(result: dict, path: Path) -> None:
    m = result["machine"]
    lines = [
        f"# Per-task peer throughput ({m['date']})",
        "",
        machine_summary(m, result["loadavg_end"], "rows of one task") + ".",
        "",
        method_sentence(result["settings"]) + (" **--quick run.**" if result["quick"] else ""),
        "",
        f"Rerun: `{result['command']}` (commit {result['commit']}).",
        "",
    ]
    lines += markdown_table(HEADER, table_body(result["tasks"]))
    lines += [""] + [f"- {n}" for n in notes(result["tasks"])]
    path.write_text("\n".join(lines) + "\n")


def write_outputs(result: dict, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "task_peers.json").write_text(json.dumps(result, indent=2) + "\n")
    write_markdown(result, out / "task_peers.md")
    print(f"wrote {out / 'task_peers.json'} and {out / 'task_peers.md'}")


# ---- command line -------------------------------------------------------------------------


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="3 repeats of 0.3 s")
    ap.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS))
    ap.add_argument("--num-envs", type=int, help="one num_envs for every task (default 256, kuka_grasp 64)")
    ap.add_argument("--repeats", type=int, help="timed repeats per row (default 5, quick 3)")
    ap.add_argument("--target-s", type=float, help="seconds per repeat and row (default 0.6, quick 0.3)")
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    return ap.parse_args(argv)


def settings(args) -> dict:
    repeats = args.repeats or (3 if args.quick else 5)
    target_s = args.target_s or (0.3 if args.quick else 0.6)
    return {
        "repeats": repeats,
        "target_s": target_s,
        "warm_s": target_s / 2,
        "nthread": 0,
        "torch_threads": 1,
        "sb3_vecs": [f"{v}({k})" for v, k in SB3_VECS],
        "mujocoenv_workers": MUJOCOENV_WORKERS,
        "num_envs_override": args.num_envs,
    }


def main(argv=None) -> dict:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    warnings.filterwarnings("ignore", module="gymnasium")
    warnings.filterwarnings("ignore", category=UserWarning, module="torchrl")
    # SB3's SubprocVecEnv forks its workers from a forkserver: import the tasks there once
    multiprocessing.set_forkserver_preload(["torchrl_nav"])
    import torch

    from torchrl_nav.provenance import git_commit

    torch.set_num_threads(1)
    cfg = settings(args)
    info = machine_info()
    t_start = time.perf_counter()
    setups = task_setups()
    tasks = {task: measure_task(task, setups[task], args.num_envs or setups[task].num_envs, cfg) for task in args.tasks}
    result = {
        "benchmark": "per-task peer throughput",
        "unit": "env steps per second",
        "quick": bool(args.quick),
        "command": shlex.join(["python", "-m", "benchmarks.task_peers", *argv]),
        "commit": git_commit(),
        "settings": cfg,
        "machine": info,
        "tasks": tasks,
        "seconds": time.perf_counter() - t_start,
        "loadavg_end": list(os.getloadavg()),
    }
    print()
    print(machine_summary(info, result["loadavg_end"], "rows of one task"))
    print(method_sentence(cfg))
    print()
    print("\n".join(aligned(HEADER, table_body(tasks))))
    print("\n".join(notes(tasks)))
    out = Path(args.out)
    write_outputs(result, out if out.is_absolute() else Path.cwd() / out)
    return result


if __name__ == "__main__":
    main()
