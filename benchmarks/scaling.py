"""Scaling curves of env throughput per task, each point beside its raw MuJoCo limit, in one run.

    python benchmarks/scaling.py [--quick] [--tasks drone2d social_nav maze target_follow kuka_grasp]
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
ours  ``BatchedMujocoEnv(task).step_and_maybe_reset`` (benchmarks/env_throughput.py's TorchRL loop);
      kuka_grasp times whole episodes, as benchmarks/kuka_throughput.py does.

ratio = ours / raw.  Timing as in benchmarks/env_throughput.py, per curve: every row of the curve
built, then warmed up, then ``--repeats`` repeats of about ``--target-s`` s each taken round-robin
over the curve's rows (a load spike hits every point alike), best repeat kept.  A point that fails
(e.g. an image size the renderer refuses) is recorded with its error; the others go on.
Writes ``scaling.json``, ``scaling.md`` (one table per curve) and ``scaling_<task>.png`` to ``--out``.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: kuka_grasp renders headless

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402

from benchmarks.env_throughput import (Bench, bench_raw_batch, bench_result, fmt, machine_info,  # noqa: E402
                                       machine_summary, time_once, torchrl_bench, warm_up)
from benchmarks.social_nav_throughput import _task as social_nav_task  # noqa: E402
from benchmarks.social_nav_throughput import bench_raw as social_nav_raw  # noqa: E402

TASKS = ("drone2d", "social_nav", "maze", "target_follow", "kuka_grasp")
NUM_ENVS = {"full": [1, 4, 16, 64, 256, 1024], "quick": [1, 16, 256]}
KUKA_NUM_ENVS = {"full": [1, 4, 16, 64], "quick": [1, 16]}
BEAMS = {"full": [40, 90, 180, 360], "quick": [40, 360]}
PEOPLE = {"full": [0, 1, 3, 5, 8], "quick": [0, 3, 8]}
IMAGE_SIZES = {"full": [48, 84, 128], "quick": [48, 84]}
AT_ENVS = {"beams": 64, "people": 64, "image_size": 16}  # num_envs of the curves over something else
SOCIAL_NAV_DEFAULTS = {"people": 3, "beams": 360}  # social_nav_throughput's defaults
CORNERS = np.array([[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]])  # of a (v, w) action box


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


# ---- rows shared by the tasks --------------------------------------------------------

def _copy_reset_state(task, batch) -> None:
    """Start every raw sim where a reset of ``task`` puts its sim: walls, targets and robot in place,
    so the raw rays hit what the task's rays hit (parked walls would be misses).  That includes the
    model fields the task gives per-simulation values (the maze's wall positions)."""
    import mujoco.batch

    task.reset()
    source = task.batch
    fields = ["qpos"] + (["mocap_pos", "mocap_quat"] if task.model.nmocap else [])
    for name in fields:
        batch.bind(name)[:] = source.bind(name)[0]
    for name in mujoco.batch.MODEL_FIELDS:
        per_sim = source.expanded(name)
        if per_sim is not None:
            batch.expand(name)[:] = per_sim[0]


def raw_batch_bench(task, num_envs: int, ctrl_box: tuple[np.ndarray, np.ndarray],
                    sensor: Callable | None = None, what: str = "") -> Bench:
    """The raw limit of one point: ``task``'s model (task of 1 env, read only) in a fresh Batch of
    ``num_envs``, random ctrl in ``ctrl_box``, ``frame_skip`` substeps per env step, then
    ``sensor(batch)``'s per-step call if given."""
    import mujoco.batch

    batch = mujoco.batch.Batch(task.model, nsim=num_envs, nthread=0)
    _copy_reset_state(task, batch)
    ctrl = batch.bind("ctrl")
    low, high = ctrl_box
    rng = np.random.default_rng(0)
    sense = sensor(batch) if sensor is not None else None
    nstep = task.frame_skip

    def run(k):
        for _ in range(k):
            ctrl[:] = rng.uniform(low, high, (num_envs, len(low)))
            batch.step(nstep=nstep)
            if sense is not None:
                sense()

    return Bench("raw", f"Batch({num_envs}, nthread=0) random ctrl + step(nstep={nstep}){what}", num_envs, run,
                 num_envs)


def command_ctrl_box(task, columns) -> tuple[np.ndarray, np.ndarray]:
    """The ctrl range the task's (v, w) commands reach on a planar base: forward and turn servos in
    ``columns`` (forward, lateral, turn), the lateral one held at 0 as the task holds it."""
    cmd = task.commands(CORNERS)
    ctrl = np.zeros((len(CORNERS), task.model.nu))
    forward, lateral, turn = columns
    ctrl[:, forward], ctrl[:, turn] = cmd[:, 0], cmd[:, 1]
    return ctrl.min(axis=0), ctrl.max(axis=0)


def wheel_ctrl_box(task) -> tuple[np.ndarray, np.ndarray]:
    """The wheel speeds the wheeled robot's (v, w) commands reach."""
    ctrl = np.zeros((len(CORNERS), task.model.nu))
    ctrl[:, task._act] = task.wheel_speeds(task.commands(CORNERS))
    return ctrl.min(axis=0), ctrl.max(axis=0)


def lidar_rays(task) -> Callable:
    """The task's beams as one Batch.ray call per env step from every robot.  The fan stays fixed in
    the world: turning it with the heading is task math and does not change what a ray costs."""
    lidar = task.lidar

    def attach(batch):
        qpos, n = batch.bind("qpos"), batch.nsim
        pnt = np.zeros((n, len(lidar.angles), 3))
        pnt[:, :, 2] = lidar.height
        vec = np.zeros((n, len(lidar.angles), 3))
        vec[:, :, 0], vec[:, :, 1] = np.cos(lidar.angles), np.sin(lidar.angles)

        def sense():
            pnt[:, :, :2] = qpos[:, None, :2]  # the planar base's x, y joints
            batch.ray(pnt, vec, geomgroup=lidar.geomgroup, bodyexclude=lidar.exclude)

        return sense

    return attach


def policy_beams(beams: int) -> int:
    """Policy sectors for a beam count, as social_nav_throughput._task picks them (they must divide it)."""
    return 40 if beams % 40 == 0 else beams


# ---- per task: the (raw, ours) rows of one point -----------------------------------------

def drone2d_point(num_envs: int) -> tuple[Bench, Bench]:
    from torchrl_nav.envs.builder import make_task

    return bench_raw_batch(num_envs, 0), torchrl_bench(make_task({"name": "drone2d"}, num_envs=num_envs, seed=0, nthread=0))


def social_nav_point(num_envs: int, people: int, beams: int) -> tuple[Bench, Bench]:
    return social_nav_raw(num_envs, people, beams, 0), torchrl_bench(social_nav_task(num_envs, people, beams))


def _maze_task(num_envs: int, beams: int | None):
    from torchrl_nav.envs.builder import make_task

    params = {} if beams is None else {"lidar": {"beams": beams, "policy_beams": policy_beams(beams)}}
    return make_task({"name": "maze", **params}, num_envs=num_envs, seed=0, nthread=0)


def maze_point(num_envs: int, beams: int | None) -> tuple[Bench, Bench]:
    """beams None: the task's own LiDAR (a 25-beam forward fan)."""
    probe = _maze_task(1, beams)
    raw = raw_batch_bench(probe, num_envs, command_ctrl_box(probe, (0, 1, 2)), lidar_rays(probe),
                          f" + ray({len(probe.lidar.angles)} beams)")
    return raw, torchrl_bench(_maze_task(num_envs, beams))


def _target_follow_task(num_envs: int, robot: str):
    from torchrl_nav.envs.builder import make_task

    return make_task({"name": "target_follow", "robot": robot}, num_envs=num_envs, seed=0, nthread=0)


def target_follow_point(num_envs: int, robot: str) -> tuple[Bench, Bench]:
    probe = _target_follow_task(1, robot)
    box = command_ctrl_box(probe, probe._act) if robot == "kinematic" else wheel_ctrl_box(probe)
    return raw_batch_bench(probe, num_envs, box, what=f" ({robot})"), torchrl_bench(_target_follow_task(num_envs, robot))


def kuka_point(num_envs: int, size: int) -> tuple[Bench, Bench]:
    """Raw: kuka_throughput's raw/physics (the task's own Batch, servo targets held: random joint
    targets would swing the arm through the tray, another physics load than the IK's small moves)
    followed by its raw/render-loop (mujoco.Renderer, one image per sim); ours: whole episodes."""
    from benchmarks.kuka_throughput import _task, bench_raw_physics, bench_render_loop, bench_torchrl

    task = _task(num_envs, size, 0)
    physics, render = bench_raw_physics(task), bench_render_loop(task, size)

    def run(k):
        for _ in range(k):
            physics.run(1)
            render.run(1)

    raw = Bench("raw", f"{physics.label} + mujoco.Renderer({size}x{size}) per sim", num_envs, run, num_envs,
                close=render.close)
    return raw, bench_torchrl(_task(num_envs, size, 0))


# ---- the curves --------------------------------------------------------------------

def task_curves(task: str, mode: str, num_envs: list[int] | None) -> list[Curve]:
    """Every curve of ``task``; ``num_envs`` replaces the num_envs curves' x values."""
    envs = num_envs or (KUKA_NUM_ENVS if task == "kuka_grasp" else NUM_ENVS)[mode]
    at = AT_ENVS
    if task == "drone2d":
        return [Curve(task, "num_envs", "num_envs", envs, drone2d_point, log_x=True)]
    if task == "social_nav":
        people, beams = SOCIAL_NAV_DEFAULTS["people"], SOCIAL_NAV_DEFAULTS["beams"]
        return [Curve(task, "num_envs", "num_envs", envs, lambda n: social_nav_point(n, people, beams),
                      {"people": people, "beams": beams}, log_x=True),
                Curve(task, "beams", "LiDAR beams", BEAMS[mode], lambda b: social_nav_point(at["beams"], people, b),
                      {"num_envs": at["beams"], "people": people}),
                Curve(task, "people", "people", PEOPLE[mode], lambda p: social_nav_point(at["people"], p, beams),
                      {"num_envs": at["people"], "beams": beams})]
    if task == "maze":
        return [Curve(task, "num_envs", "num_envs", envs, lambda n: maze_point(n, None),
                      {"beams": "task default (25, forward fan)"}, log_x=True),
                Curve(task, "beams", "LiDAR beams", BEAMS[mode], lambda b: maze_point(at["beams"], b),
                      {"num_envs": at["beams"]})]
    if task == "target_follow":
        return [Curve(task, "num_envs", "num_envs", envs,
                      lambda n: target_follow_point(n, "kinematic"), {"robot": "kinematic"}, log_x=True),
                Curve(task, "num_envs_wheeled", "num_envs", envs,
                      lambda n: target_follow_point(n, "wheeled"), {"robot": "wheeled"}, log_x=True)]
    if task == "kuka_grasp":
        return [Curve(task, "num_envs", "num_envs", envs, lambda n: kuka_point(n, 48), {"image_size": 48},
                      log_x=True),
                Curve(task, "image_size", "image size (px)", IMAGE_SIZES[mode],
                      lambda s: kuka_point(at["image_size"], s), {"num_envs": at["image_size"]})]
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
    return {"xlabel": curve.xlabel, "fixed": curve.fixed, "log_x": curve.log_x, "x": curve.xs,
            "raw_steps_per_s": [r["raw"] for r in results], "ours_steps_per_s": [r["ours"] for r in results],
            "ratio": [r["ratio"] for r in results], "points": results}


def point_result(point: Point) -> dict:
    if point.error is not None:
        return {"x": point.x, "raw": None, "ours": None, "ratio": None, "error": point.error,
                "traceback": point.traceback}
    raw, ours = bench_result(point.raw), bench_result(point.ours)
    return {"x": point.x, "raw": raw["steps_per_s"], "ours": ours["steps_per_s"],
            "ratio": ours["steps_per_s"] / raw["steps_per_s"], "error": None, "raw_row": raw, "ours_row": ours}


# ---- report --------------------------------------------------------------------------

def curve_table(task: str, name: str, curve: dict) -> list[str]:
    fixed = ", ".join(f"{k} {v}" for k, v in curve["fixed"].items())
    lines = [f"### {task}: against {curve['xlabel']}" + (f" ({fixed})" if fixed else ""), "",
             f"| {curve['xlabel']} | raw steps/s | ours steps/s | ours / raw |", "|---:|---:|---:|---:|"]
    for p in curve["points"]:
        if p["error"] is not None:
            lines.append(f"| {p['x']} | FAILED | {p['error'][:100]} | |")
        else:
            lines.append(f"| {p['x']} | {fmt(p['raw'])} | {fmt(p['ours'])} | {p['ratio']:.2f} |")
    return lines + [""]


def write_markdown(result: dict, path: Path) -> None:
    m, cfg = result["machine"], result["settings"]
    lines = [f"# Env throughput scaling ({m['date']})", "",
             machine_summary(m, result["loadavg_end"], "rows of one curve")
             + ". One process, MuJoCo nthread=0, uniformly random actions; per curve every "
             f"row warmed up, then best of {cfg['repeats']} repeats of ~{cfg['target_s']} s taken round-robin. "
             "raw: the same model and sensors in mujoco.batch.Batch, nothing else; ours: BatchedMujocoEnv "
             "step_and_maybe_reset." + (" **--quick run.**" if result["quick"] else ""), ""]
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
    for ax, (name, curve) in zip(axes[0], curves.items()):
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
        for x, r in zip(xs, ratios):
            twin.annotate(f"{r:.2f}", (x, r), textcoords="offset points", xytext=(0, 5), ha="center", fontsize=7)
        twin.set_ylim(0, max([1.0, *ratios]) * 1.15)
        twin.set_ylabel("ours / raw")
        lines = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        ax.legend(lines, [h.get_label() for h in lines], fontsize=7, ncol=3, loc="upper center",
                  bbox_to_anchor=(0.5, -0.2))  # below the axes: inside, it hides points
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
    ap.add_argument("--curves", nargs="+", help="only these curves (num_envs, num_envs_wheeled, beams, people, "
                                                "image_size)")
    ap.add_argument("--num-envs", type=int, nargs="+", help="x values of the num_envs curves")
    ap.add_argument("--quick", action="store_true", help="shorter lists, 2 repeats of 0.1 s")
    ap.add_argument("--repeats", type=int, help="timed repeats per row (default 5, quick 2)")
    ap.add_argument("--target-s", type=float, help="seconds per repeat and row (default 0.4, quick 0.1)")
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    return ap.parse_args(argv)


def settings(args) -> dict:
    repeats = args.repeats or (2 if args.quick else 5)
    target_s = args.target_s or (0.1 if args.quick else 0.4)
    return {"repeats": repeats, "target_s": target_s, "warm_s": target_s / 2, "nthread": 0,
            "torch_threads": 1, "mode": "quick" if args.quick else "full"}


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
    result = {"benchmark": "env throughput scaling", "unit": "env steps per second", "quick": bool(args.quick),
              "settings": cfg, "machine": info, "tasks": tasks, "seconds": time.perf_counter() - t_start,
              "loadavg_end": list(os.getloadavg())}
    print_summary(result)
    out = Path(args.out)
    write_outputs(result, out if out.is_absolute() else Path.cwd() / out)
    return result


if __name__ == "__main__":
    main()
