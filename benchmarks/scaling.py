"""Scaling curves of env throughput per task, each point beside its raw MuJoCo limit, in one run.

    python -m benchmarks.scaling [--quick] [--tasks drone2d social_nav maze target_follow kuka_grasp]
                                 [--curves num_envs beams people image_size num_envs_wheeled]
                                 [--num-envs 1 4 16] [--repeats 5] [--target-s 0.4] [--out benchmarks/results]

For every task, env steps per second under uniformly random actions, one process, MuJoCo
nthread=0, against

* num_envs [1, 4, 16, 64, 256, 1024] (kuka_grasp [1, 4, 16, 64]: it renders an image per step;
  target_follow twice, its kinematic robot and, as ``num_envs_wheeled``, its wheeled one);
* LiDAR beams [40, 90, 180, 360] at 64 envs (social_nav and maze);
* people [0, 1, 3, 5, 8] at 64 envs (social_nav);
* image size [48, 84, 128] px at 16 envs (kuka_grasp).

``--quick`` (what ``python -m benchmarks all`` runs): num_envs [1, 16, 256] (kuka_grasp [1, 16]),
beams [40, 360], people [0, 3, 8], image size [48, 84], 2 repeats of 0.1 s.

Each point has two rows measured in the same run:

raw   the limit: the task's MJCF model in a ``mujoco.batch.Batch(nsim=num_envs, nthread=0)``, random
      ctrl over the range the task's actions reach, ``step(nstep=frame_skip)`` per env step, plus the
      same sensors (one ``Batch.ray`` of the same beams for the LiDAR tasks, one image per sim
      through ``mujoco.Renderer`` for kuka_grasp), and nothing else: no task logic, no resets
      (kuka_grasp holds its servo targets, as kuka_throughput's raw/physics row does); the maze and
      target_follow rows start from a reset's state (walls and target in place), social_nav's row
      is social_nav_throughput's;
ours  ``BatchedMujocoEnv(task).step_and_maybe_reset`` (benchmarks/harness.py's TorchRL loop);
      kuka_grasp times whole episodes, as benchmarks/kuka_throughput.py does.

ratio = ours / raw.  Timing as in benchmarks/harness.py, per curve: every row of the curve
built, then warmed up, then ``--repeats`` repeats of about ``--target-s`` s each taken round-robin
over the curve's rows (a load spike hits every point alike), best repeat kept.  A point that fails
(e.g. an image size the renderer refuses) is recorded with its error; the others go on.
Writes ``scaling.json``, ``scaling.md`` (one table per curve) and ``scaling_<task>.png`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: kuka_grasp renders headless

from benchmarks.harness import (  # noqa: E402
    SOCIAL_NAV_DEFAULTS,
    TASKS,
    Bench,
    bench_result,
    drone2d_point,
    fmt,
    kuka_point,
    machine_info,
    machine_summary,
    maze_point,
    social_nav_point,
    target_follow_point,
    time_once,
    warm_up,
)

REPO = Path(__file__).resolve().parents[1]
NUM_ENVS = {"full": [1, 4, 16, 64, 256, 1024], "quick": [1, 16, 256]}
KUKA_NUM_ENVS = {"full": [1, 4, 16, 64], "quick": [1, 16]}
BEAMS = {"full": [40, 90, 180, 360], "quick": [40, 360]}
PEOPLE = {"full": [0, 1, 3, 5, 8], "quick": [0, 3, 8]}
IMAGE_SIZES = {"full": [48, 84, 128], "quick": [48, 84]}
AT_ENVS = {"beams": 64, "people": 64, "image_size": 16}  # num_envs of the curves over something else


@dataclass
class Curve:
    """Throughput against one parameter: ``build(x)`` returns the point's (raw, ours) rows."""

    task: str
    name: str
    xlabel: str
    xs: list
    build: Callable[[object], tuple[Bench, Bench]]
    fixed: dict = field(default_factory=dict)  # what the curve holds constant
    log_x: bool = False


@dataclass
class Point:
    x: object
    raw: Bench | None = None
    ours: Bench | None = None
    error: str | None = None
    traceback: str | None = None

    def rows(self) -> list[Bench]:
        return [b for b in (self.raw, self.ours) if b is not None]


# ---- the curves --------------------------------------------------------------------


def task_curves(task: str, mode: str, num_envs: list[int] | None) -> list[Curve]:
    """Every curve of ``task``; ``num_envs`` replaces the num_envs curves' x values."""
    envs = num_envs or (KUKA_NUM_ENVS if task == "kuka_grasp" else NUM_ENVS)[mode]
    at = AT_ENVS
    if task == "drone2d":
        return [Curve(task, "num_envs", "num_envs", envs, drone2d_point, log_x=True)]
    if task == "social_nav":
        people, beams = SOCIAL_NAV_DEFAULTS["people"], SOCIAL_NAV_DEFAULTS["beams"]
        return [
            Curve(
                task,
                "num_envs",
                "num_envs",
                envs,
                lambda n: social_nav_point(n, people, beams),
                {"people": people, "beams": beams},
                log_x=True,
            ),
            Curve(
                task,
                "beams",
                "LiDAR beams",
                BEAMS[mode],
                lambda b: social_nav_point(at["beams"], people, b),
                {"num_envs": at["beams"], "people": people},
            ),
            Curve(
                task,
                "people",
                "people",
                PEOPLE[mode],
                lambda p: social_nav_point(at["people"], p, beams),
                {"num_envs": at["people"], "beams": beams},
            ),
        ]
    if task == "maze":
        return [
            Curve(
                task,
                "num_envs",
                "num_envs",
                envs,
                lambda n: maze_point(n, None),
                {"beams": "task default (25, forward fan)"},
                log_x=True,
            ),
            Curve(
                task,
                "beams",
                "LiDAR beams",
                BEAMS[mode],
                lambda b: maze_point(at["beams"], b),
                {"num_envs": at["beams"]},
            ),
        ]
    if task == "target_follow":
        return [
            Curve(
                task,
                "num_envs",
                "num_envs",
                envs,
                lambda n: target_follow_point(n, "kinematic"),
                {"robot": "kinematic"},
                log_x=True,
            ),
            Curve(
                task,
                "num_envs_wheeled",
                "num_envs",
                envs,
                lambda n: target_follow_point(n, "wheeled"),
                {"robot": "wheeled"},
                log_x=True,
            ),
        ]
    if task == "kuka_grasp":
        return [
            Curve(task, "num_envs", "num_envs", envs, lambda n: kuka_point(n, 48), {"image_size": 48}, log_x=True),
            Curve(
                task,
                "image_size",
                "image size (px)",
                IMAGE_SIZES[mode],
                lambda s: kuka_point(at["image_size"], s),
                {"num_envs": at["image_size"]},
            ),
        ]
    raise ValueError(f"unknown task {task}; choose from {', '.join(TASKS)}")


# ---- measuring -------------------------------------------------------------------------


def _fail(point: Point, err: Exception) -> None:
    point.error = f"{type(err).__name__}: {err}"
    point.traceback = traceback.format_exc()
    print(f"    x={point.x} FAILED: {point.error}", flush=True)


def build_point(curve: Curve, x) -> Point:
    point = Point(x)
    try:
        point.raw, point.ours = curve.build(x)
    except Exception as err:  # noqa: BLE001  (one refused point must not lose the curve)
        _fail(point, err)
    return point


def measure_curve(curve: Curve, cfg: dict) -> dict:
    """Build every point, warm every row up, then time the rows round-robin, ``repeats`` times."""
    import torch

    print(f"{curve.task} / {curve.name}: {curve.xs}", flush=True)
    points = [build_point(curve, x) for x in curve.xs]
    torch.set_num_threads(1)
    for point in points:
        try:
            for bench in point.rows():
                warm_up(bench, cfg["target_s"], cfg["warm_s"])
        except Exception as err:  # noqa: BLE001
            _fail(point, err)
    for _ in range(cfg["repeats"]):
        for point in points:
            if point.error is None:
                try:
                    for bench in point.rows():
                        time_once(bench)
                except Exception as err:  # noqa: BLE001
                    _fail(point, err)
    results = [point_result(p) for p in points]
    for point in points:
        for bench in point.rows():
            try:
                bench.close()
            except Exception:  # noqa: BLE001  (closing is tidying up, not a result)
                pass
    return {
        "xlabel": curve.xlabel,
        "fixed": curve.fixed,
        "log_x": curve.log_x,
        "x": curve.xs,
        "raw_steps_per_s": [r["raw"] for r in results],
        "ours_steps_per_s": [r["ours"] for r in results],
        "ratio": [r["ratio"] for r in results],
        "points": results,
    }


def point_result(point: Point) -> dict:
    if point.error is not None:
        return {
            "x": point.x,
            "raw": None,
            "ours": None,
            "ratio": None,
            "error": point.error,
            "traceback": point.traceback,
        }
    raw, ours = bench_result(point.raw), bench_result(point.ours)
    return {
        "x": point.x,
        "raw": raw["steps_per_s"],
        "ours": ours["steps_per_s"],
        "ratio": ours["steps_per_s"] / raw["steps_per_s"],
        "error": None,
        "raw_row": raw,
        "ours_row": ours,
    }


# ---- report --------------------------------------------------------------------------


def curve_table(task: str, name: str, curve: dict) -> list[str]:
    fixed = ", ".join(f"{k} {v}" for k, v in curve["fixed"].items())
    lines = [
        f"### {task}: against {curve['xlabel']}" + (f" ({fixed})" if fixed else ""),
        "",
        f"| {curve['xlabel']} | raw steps/s | ours steps/s | ours / raw |",
        "|---:|---:|---:|---:|",
    ]
    for p in curve["points"]:
        if p["error"] is not None:
            lines.append(f"| {p['x']} | FAILED | {p['error'][:100]} | |")
        else:
            lines.append(f"| {p['x']} | {fmt(p['raw'])} | {fmt(p['ours'])} | {p['ratio']:.2f} |")
    return lines + [""]


def write_markdown(result: dict, path: Path) -> None:
    m, cfg = result["machine"], result["settings"]
    lines = [
        f"# Env throughput scaling ({m['date']})",
        "",
        machine_summary(m, result["loadavg_end"], "rows of one curve")
        + ". One process, MuJoCo nthread=0, uniformly random actions; per curve every "
        f"row warmed up, then best of {cfg['repeats']} repeats of ~{cfg['target_s']} s taken round-robin. "
        "raw: the same model and sensors in mujoco.batch.Batch, nothing else; ours: BatchedMujocoEnv "
        "step_and_maybe_reset." + (" **--quick run.**" if result["quick"] else ""),
        "",
    ]
    for task, curves in result["tasks"].items():
        lines.append(f"## {task}")
        lines.append("")
        for name, curve in curves.items():
            lines += curve_table(task, name, curve)
    lines.append(f"Whole run: {result['seconds']:.0f} s.")
    path.write_text("\n".join(lines) + "\n")


def plot_task(task: str, curves: dict, path: Path) -> None:
    """One subplot per curve: raw and ours on a log y axis, ours / raw on a twin axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(curves), figsize=(4.8 * len(curves), 4.2), squeeze=False)
    for ax, (name, curve) in zip(axes[0], curves.items(), strict=True):
        ok = [p for p in curve["points"] if p["error"] is None]
        xs = [p["x"] for p in ok]
        ax.plot(xs, [p["raw"] for p in ok], "o-", label="raw MuJoCo")
        ax.plot(xs, [p["ours"] for p in ok], "s-", label="ours (TorchRL)")
        ax.set_yscale("log")
        if curve["log_x"]:
            ax.set_xscale("log", base=2)
        ax.set_xticks(xs, [str(x) for x in xs])
        ax.set_xlabel(curve["xlabel"])
        ax.set_ylabel("env steps/s")
        fixed = ", ".join(f"{k} {v}" for k, v in curve["fixed"].items())
        ax.set_title(f"{task}: {name}" + (f"\n({fixed})" if fixed else ""), fontsize=9)
        twin = ax.twinx()
        ratios = [p["ratio"] for p in ok]
        twin.plot(xs, ratios, "^--", color="gray", label="ours / raw")
        for x, r in zip(xs, ratios, strict=True):
            twin.annotate(f"{r:.2f}", (x, r), textcoords="offset points", xytext=(0, 5), ha="center", fontsize=7)
        twin.set_ylim(0, max([1.0, *ratios]) * 1.15)
        twin.set_ylabel("ours / raw")
        lines = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        ax.legend(
            lines, [h.get_label() for h in lines], fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.2)
        )  # below the axes: inside, it hides points
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_outputs(result: dict, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "scaling.json").write_text(json.dumps(result, indent=2) + "\n")
    write_markdown(result, out / "scaling.md")
    for task, curves in result["tasks"].items():
        plot_task(task, curves, out / f"scaling_{task}.png")
    print(f"wrote {out / 'scaling.json'}, {out / 'scaling.md'} and scaling_<task>.png")


def print_summary(result: dict) -> None:
    for task, curves in result["tasks"].items():
        for name, curve in curves.items():
            print("\n".join(curve_table(task, name, curve)))


# ---- command line --------------------------------------------------------------------


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS))
    ap.add_argument(
        "--curves", nargs="+", help="only these curves (num_envs, num_envs_wheeled, beams, people, image_size)"
    )
    ap.add_argument("--num-envs", type=int, nargs="+", help="x values of the num_envs curves")
    ap.add_argument("--quick", action="store_true", help="shorter lists, 2 repeats of 0.1 s")
    ap.add_argument("--repeats", type=int, help="timed repeats per row (default 5, quick 2)")
    ap.add_argument("--target-s", type=float, help="seconds per repeat and row (default 0.4, quick 0.1)")
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    return ap.parse_args(argv)


def settings(args) -> dict:
    repeats = args.repeats or (2 if args.quick else 5)
    target_s = args.target_s or (0.1 if args.quick else 0.4)
    return {
        "repeats": repeats,
        "target_s": target_s,
        "warm_s": target_s / 2,
        "nthread": 0,
        "torch_threads": 1,
        "mode": "quick" if args.quick else "full",
    }


def main(argv=None) -> dict:
    args = parse_args(argv)
    import torch

    torch.set_num_threads(1)
    cfg = settings(args)
    info = machine_info()
    t_start = time.perf_counter()
    tasks: dict[str, dict] = {}
    for task in args.tasks:
        curves = [c for c in task_curves(task, cfg["mode"], args.num_envs) if not args.curves or c.name in args.curves]
        measured = {c.name: measure_curve(c, cfg) for c in curves}
        if measured:
            tasks[task] = measured
    result = {
        "benchmark": "env throughput scaling",
        "unit": "env steps per second",
        "quick": bool(args.quick),
        "settings": cfg,
        "machine": info,
        "tasks": tasks,
        "seconds": time.perf_counter() - t_start,
        "loadavg_end": list(os.getloadavg()),
    }
    print_summary(result)
    out = Path(args.out)
    write_outputs(result, out if out.is_absolute() else Path.cwd() / out)
    return result


if __name__ == "__main__":
    main()
