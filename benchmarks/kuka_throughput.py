"""kuka_grasp throughput: rendering + physics frames per second against raw MuJoCo, in one run.

    python -m benchmarks.kuka_throughput [--num-envs 1 4 16 64] [--sizes 48 84] [--nthread 1] [--out benchmarks/results]

For each batch size, uniformly random actions:

1. raw/physics: the task's own ``mujoco.batch.Batch`` (arm, tray, 5 settled objects),
   servo targets held, ``step(nstep=80)``: the physics cost of one env step, nothing else;
2. raw/render-loop: one ``mujoco.Renderer`` drawing the simulations one after another (copy
   qpos into an MjData, kinematics, ``update_scene``, ``render``): MuJoCo's renderer as the
   docs show it; at the largest batch also raw/render-default-quality, the same with
   MuJoCo's default tessellation (our MJCF's coarse one is what makes the difference);
3. ours/render: ``BatchRenderer``, the task's renderer (one context and scene for the batch,
   per-simulation object shapes written into its model);
4. alt/render-tiled: every simulation a tile of one large framebuffer, one read-back per
   batch: the alternative we measured and dropped (slower on llvmpipe);
5. ours/numpy: ``KukaGraspTask`` step + reset of the finished envs (IK, physics, the scripted
   grasps, the drop-and-settle of new episodes, rendering);
6. ours/torchrl: ``BatchedMujocoEnv`` ``step_and_maybe_reset``.

Rows 1 and 5-6 count env steps per second (one env step = one image and 1/3 s of physics);
rows 2-4 count frames per second.  A last pass with timers on the task's parts says where an
env step goes.  Timing as in benchmarks/harness.py (warm-up, then repeats taken
round-robin over rows, best repeat kept).  Writes kuka_throughput.json and .md to ``--out``, and
kuka_throughput.png: oracle episodes as the policy sees them (84 x 84, reset image then each step).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from benchmarks.harness import (  # noqa: E402
    Bench,
    bench_result,
    fmt,
    kuka_free_camera,
    kuka_raw_physics,
    kuka_render_loop,
    kuka_task,
    kuka_torchrl_bench,
    machine_info,
    machine_summary,
    time_once,
    warm_up,
)
from torchrl_nav.sim.batch_render import BatchRenderer  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def bench_render_batch(task, size: int) -> Bench:
    renderer = BatchRenderer(task.model, size, size)
    qpos, cam, n = task.qpos, task.camera, task.num_envs

    def run(k):
        for _ in range(k):
            renderer.render(qpos, cam)

    return Bench(
        f"ours/render/{size}px", f"BatchRenderer({size}x{size}): the task's renderer", n, run, n, close=renderer.close
    )


def bench_render_tiled(task, size: int) -> Bench:
    """The alternative we measured and dropped: every sim a tile of one framebuffer, one read-back."""
    n = task.num_envs
    cols = int(np.ceil(np.sqrt(n)))
    rows = int(np.ceil(n / cols))
    r = BatchRenderer(task.model, size, size)  # for its scene and camera set-up only
    model = r.model
    model.vis.global_.offwidth, model.vis.global_.offheight = cols * size, rows * size
    r.close()
    from torchrl_nav.sim.batch_render import _gl_context

    gl = _gl_context(cols * size, rows * size)
    gl.make_current()
    context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
    mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)
    data, cam = mujoco.MjData(model), kuka_free_camera(task)
    pixels = np.zeros((rows * size, cols * size, 3), np.uint8)
    qpos = task.qpos

    def run(k):
        gl.make_current()
        for _ in range(k):
            for i in range(n):
                data.qpos[:] = qpos[i]
                mujoco.mj_kinematics(model, data)
                mujoco.mj_camlight(model, data)
                mujoco.mjv_updateScene(model, data, r.option, r.perturb, cam, mujoco.mjtCatBit.mjCAT_ALL, r.scene)
                row, col = divmod(i, cols)
                mujoco.mjr_render(mujoco.MjrRect(col * size, row * size, size, size), r.scene, context)
            mujoco.mjr_readPixels(pixels, None, mujoco.MjrRect(0, 0, cols * size, rows * size), context)

    def close():
        context.free()
        gl.free()

    what = f"{cols}x{rows} tiles of {size}x{size} in one framebuffer, one read-back"
    return Bench(f"alt/render-tiled/{size}px", what, n, run, n, close=close)


def bench_task(task, label: str, key: str = "ours/numpy") -> Bench:
    """Whole episodes per call: every env of the batch grasps (and restarts) at the same step, so a
    repeat that ended between grasps would leave out the costliest step."""
    n, steps = task.num_envs, task.max_steps
    task.reset()
    rng = np.random.default_rng(0)

    def run(k):
        for _ in range(k * steps):
            r = task.step(rng.uniform(-1.0, 1.0, (n, task.action_dim)))
            done = np.flatnonzero(r.terminated | r.truncated)
            if len(done):
                task.reset(done)

    return Bench(key, label, n, run, n * steps)


def breakdown(task, steps: int) -> dict:
    """Seconds per env step in each part of the task, from timers wrapped around its methods."""
    task.reset()  # before the timers: the pass below counts its own resets only
    parts = {
        "ik": (task.ik, "solve"),
        "physics": (task, "_rollout"),
        "render": (task, "_render"),
        "reset_settle": (task, "_reset_sims"),
    }
    spent = {k: 0.0 for k in parts}
    originals = {}
    for key, (obj, name) in parts.items():
        fn = getattr(obj, name)
        originals[key] = (obj, name, fn)

        def timed(*a, _fn=fn, _key=key, **kw):
            t = time.perf_counter()
            try:
                return _fn(*a, **kw)
            finally:
                spent[_key] += time.perf_counter() - t

        setattr(obj, name, timed)
    rng = np.random.default_rng(1)
    t0 = time.perf_counter()
    for _ in range(steps):
        r = task.step(rng.uniform(-1, 1, (task.num_envs, 3)))
        done = np.flatnonzero(r.terminated | r.truncated)
        if len(done):
            task.reset(done)
    total = time.perf_counter() - t0
    for obj, name, fn in originals.values():
        setattr(obj, name, fn)
    out = {k: v / steps for k, v in spent.items()}
    out["other"] = total / steps - sum(out.values())
    out["total"] = total / steps
    return out


def save_frames(path: Path, size: int = 84, rows: int = 4) -> None:
    """What the policy sees: one oracle episode per row, the reset image then every step's."""
    import matplotlib.pyplot as plt

    from torchrl_nav.tasks.kuka_grasp.grasp_oracle import GraspOracle

    task = kuka_task(rows, size, 1)
    oracle = GraspOracle(task.p.move_step, task.p.rotate_step)
    frames = [task.reset()]
    for _ in range(task.max_steps):
        frames.append(task.step(oracle.act(task.scene_state())).obs)
    grid = np.stack(frames, axis=1).transpose(0, 3, 1, 4, 2)  # (rows, H, steps, W, 3)
    plt.imsave(path, grid.reshape(rows * size, len(frames) * size, 3))


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[1, 4, 16, 64])
    parser.add_argument("--sizes", type=int, nargs="+", default=[48, 84])
    parser.add_argument("--nthread", type=int, default=1, help="MuJoCo threads (1: comparable across machines)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--target-s", type=float, default=0.8, help="seconds per repeat and row")
    parser.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    args = parser.parse_args(argv)
    t_start = time.perf_counter()
    info = machine_info()
    benches: list[Bench] = []
    tasks = []
    for n in args.num_envs:
        task = kuka_task(n, args.sizes[0], args.nthread)
        tasks.append(task)
        benches.append(kuka_raw_physics(task))
        largest = n == max(args.num_envs)
        for size in args.sizes if largest else args.sizes[:1]:  # the other sizes and MuJoCo's default
            benches += [kuka_render_loop(task, size), bench_render_batch(task, size), bench_render_tiled(task, size)]
            if largest:  # tessellation at the largest batch only
                benches.append(kuka_render_loop(task, size, default_quality=True))
        benches.append(
            bench_task(
                kuka_task(n, args.sizes[0], args.nthread), f"KukaGraspTask({args.sizes[0]}px) step + reset(done ids)"
            )
        )
        benches.append(kuka_torchrl_bench(kuka_task(n, args.sizes[0], args.nthread)))
        if len(args.sizes) > 1 and largest:
            benches.append(
                bench_task(
                    kuka_task(n, args.sizes[1], args.nthread),
                    f"KukaGraspTask({args.sizes[1]}px) step + reset(done ids)",
                    key=f"ours/numpy/{args.sizes[1]}px",
                )
            )
    for b in benches:
        warm_up(b, args.target_s, warm_s=0.3)
    for _ in range(args.repeats):
        for b in benches:
            time_once(b)
    rows = [{"key": b.key, **bench_result(b)} for b in benches]
    for b in benches:
        b.close()
    parts = {n: breakdown(kuka_task(n, args.sizes[0], args.nthread), steps=16) for n in (max(args.num_envs),)}
    total = time.perf_counter() - t_start
    t = tasks[0]
    grasp = t.close_steps + t.lift_steps + t.hold_steps
    budget = {
        "steps": t.max_steps,
        "frame_skip": t.frame_skip,
        "grasp": grasp,
        "settle": t.settle_steps,
        "ratio": (t.max_steps * t.frame_skip + grasp + t.settle_steps) / (t.max_steps * t.frame_skip),
    }
    result = {
        "machine": info,
        "config": vars(args),
        "rows": rows,
        "breakdown_s_per_env_step": parts,
        "physics_substeps_per_episode": budget,
        "seconds": total,
        "loadavg_end": list(os.getloadavg()),
    }
    write(result, Path(args.out))
    save_frames(Path(args.out) / "kuka_throughput.png")
    return result


def write(result: dict, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "kuka_throughput.json").write_text(json.dumps(result, indent=2))
    m, cfg = result["machine"], result["config"]
    lines = [
        f"# kuka_grasp throughput ({m['date']})",
        "",
        machine_summary(m, result["loadavg_end"])
        + f"; MuJoCo nthread={cfg['nthread']}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}; uniformly random "
        f"actions; best of {cfg['repeats']} repeats taken round-robin over rows. One env step = one image and "
        "80 physics substeps (1/3 s); render rows count frames.",
        "",
        "| envs | row | what | per s | repeats |",
        "|---:|---|---|---:|---:|",
    ]
    for r in result["rows"]:
        reps = " / ".join(fmt(x) for x in r["steps_per_s_repeats"])
        lines.append(f"| {r['envs']} | {r['key']} | {r['label']} | {fmt(r['steps_per_s'])} | {reps} |")
    lines += [
        "",
        "Where an env step goes (one extra pass, 16 steps with resets), seconds per env step of the batch:",
        "",
        "| envs | IK | physics | render | reset + settle | other | total |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for n, p in result["breakdown_s_per_env_step"].items():
        lines.append(
            f"| {n} | {p['ik']:.4f} | {p['physics']:.4f} | {p['render']:.4f} | {p['reset_settle']:.4f} | "
            f"{p['other']:.4f} | {p['total']:.4f} |"
        )
    b = result["physics_substeps_per_episode"]
    lines += [
        "",
        f"Physics per episode: {b['steps']} steps x {b['frame_skip']} substeps + {b['grasp']} (close, lift, "
        f"hold) + {b['settle']} (drop and settle) = {b['ratio']:.2f} x the raw/physics row's substeps, so "
        f"raw/physics / {b['ratio']:.2f} is the most an env could do without rendering and IK.",
        "",
        f"Whole run: {result['seconds']:.0f} s.",
    ]
    (out / "kuka_throughput.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
