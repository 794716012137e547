"""What the benchmark scripts share: machine facts, timing, formatting, and the rows several scripts time.

Every script imports its helpers from here (and torchrl_nav), never from another script; run them from
the repository root as ``python -m benchmarks.<name>``.  Sections:

- machine facts (:func:`machine_info`, :func:`machine_summary`), formatting (:func:`fmt`,
  :func:`markdown_table`), configs (:func:`composed_config`) and the papers' numbers more than one
  script reads (:data:`KUKA_PAPER`);
- timing (:class:`Bench`, :func:`warm_up`, :func:`time_once`, :func:`bench_result`): every row is built
  first, warmed up (at least 2 calls and ``warm_s`` seconds, which also fixes the number of calls per
  repeat so that one repeat takes about ``target_s``), then that fixed number of calls is timed with
  ``time.perf_counter``, repeats taken round-robin over the rows, the best repeat kept;
- the rows: the TorchRL loop of any task (:func:`torchrl_bench`), the NumPy-level loop
  (:func:`task_loop_bench`), the peers (Stable-Baselines3 VecEnvs, TorchRL's MujocoEnv on drone2d), the
  tasks as the throughput scripts build them and their raw MuJoCo limits, and the (raw, ours) point of
  every task that benchmarks/scaling.py draws as curves and benchmarks/task_peers.py sets beside its peers.

Nothing heavy is imported at module level (torch, torchrl, mujoco and torchrl_nav are imported where they
are used): benchmarks/readme_results.py imports renderers that import this module.
"""

from __future__ import annotations

import datetime as _dt
import functools
import importlib.metadata
import math
import os
import platform
import time
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

# ---- machine facts ---------------------------------------------------------------


def machine_info() -> dict:
    versions = {}
    for pkg in ("torch", "torchrl", "tensordict", "mujoco", "gymnasium", "stable-baselines3", "numpy"):
        try:
            versions[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            versions[pkg] = None
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    cpu_model = None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu_model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "cpu_count": os.cpu_count(),
        "cpus_usable": usable,
        "cpu_model": cpu_model,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "versions": versions,
        "loadavg_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }


def machine_summary(machine: dict, loadavg_end: list, compare: str = "rows of one run") -> str:
    """The machine line of a results table: CPU, usable CPUs and the load around the run."""
    return (
        f"{machine['cpu_model']}, {machine['cpus_usable']} usable CPUs, load average "
        f"{machine['loadavg_start'][0]:.2f} at the start and {loadavg_end[0]:.2f} at the end (other jobs share "
        f"the machine: compare {compare} only)"
    )


# ---- formatting, configs, the papers' numbers ----------------------------------------


def fmt(x: float) -> str:
    return f"{x:,.0f}"


def markdown_table(header: list[str], body: list[list[str]]) -> list[str]:
    """A markdown table: the first column left-aligned, the others right-aligned."""
    return ["| " + " | ".join(header) + " |", "|---|" + "---:|" * (len(header) - 1)] + [
        "| " + " | ".join(row) + " |" for row in body
    ]


def write_results(out: Path, stem: str, record: dict, table: str) -> None:
    """A benchmark's ``<stem>.json`` (the record) and ``<stem>.md`` (its table) in ``out``; the table printed."""
    import json

    out.mkdir(parents=True, exist_ok=True)
    (out / f"{stem}.json").write_text(json.dumps(record, indent=1))
    (out / f"{stem}.md").write_text(table)
    print(table)


def scenario_study(doc: str, stem: str, run: Callable, table: Callable, argv=None, teacher: bool = False) -> dict:
    """The command line of a study over social_nav's suite cases (``run(scenarios, cases, seed)`` -> record,
    ``table(record)`` -> markdown): parse, run, record the command that reruns it, write <stem>.json/.md.
    A ``teacher`` study also takes ``--expert KEY=VALUE ...``, the teacher's keys (env.expert, checked
    where the task is built), as ``run``'s keyword ``expert`` (a dict)."""
    import argparse

    from torchrl_nav.evaluation.suite import suite_scenarios

    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1000, help="the suite's evaluation seed: its own cases")
    ap.add_argument("--scenarios", nargs="+", default=[p.stem for p in suite_scenarios("social_nav")])
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results")
    ap.add_argument("--stem", default=stem, help="the output files' name (<stem>.json, .md)")
    if teacher:
        ap.add_argument("--expert", nargs="+", default=[], metavar="KEY=VALUE", help="the teacher's env.expert keys")
    args = ap.parse_args(argv)
    extra = {}
    if teacher:
        from omegaconf import OmegaConf

        extra["expert"] = OmegaConf.to_container(OmegaConf.from_dotlist(args.expert))
    d = run(args.scenarios, args.cases, args.seed, **extra)
    d["command"] = f"python -m benchmarks.{stem} --cases {args.cases} --scenarios {' '.join(args.scenarios)}"
    if teacher and args.expert:
        d["command"] += f" --expert {' '.join(args.expert)}"
    if args.stem != stem:
        d["command"] += f" --stem {args.stem}"
    write_results(args.out, args.stem, d, table(d))
    return d


def composed_config(overrides: list[str]):
    """The config ``launch/train.py <overrides>`` runs, resolved."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from torchrl_nav.app import CONF_DIR

    with initialize_config_dir(version_base=None, config_dir=str(CONF_DIR)):
        cfg = compose(config_name="config", overrides=list(overrides))
    return OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))


# kuka_grasp, the paper's table (docs/papers/kuka_grasp.md): success over 1000 test episodes and training
# time to its 50% early stop, per variant (benchmarks/kuka_agents.py and benchmarks/learning_cost.py)
KUKA_PAPER = {
    "kuka_dqn": (0.478, "2.1 h"),
    "kuka_ppo": (0.497, "5.2 h"),
    "kuka_ppov1": (0.502, "1.9 h"),
    "kuka_ppov2": (0.491, "35 min"),
    "kuka_ppov3": (0.524, "9.5 min"),
    "kuka_ppov4": (0.507, "32 min"),
}


class RollingSuccess:
    """The success rate of the last ``window`` training episodes, counted in whole batches: a batch's
    episodes enter together and the oldest batches leave while the rest still hold ``window`` episodes
    (the rule kuka_grasp's paper stops training on, 50% over the last 100 episodes)."""

    def __init__(self, window: int = 100):
        self.window = window
        self.batches: list[tuple[float, float]] = []  # (episodes, successes) per batch

    def add(self, episodes: float, successes: float) -> float | None:
        """Count one batch; the rolling rate once ``window`` episodes are in, else None."""
        self.batches.append((episodes, successes))
        while sum(e for e, _ in self.batches[1:]) >= self.window:
            self.batches.pop(0)
        total = sum(e for e, _ in self.batches)
        return sum(s for _, s in self.batches) / total if total >= self.window else None


def rolling_success_rows(rows, window: int = 100):
    """(row, rolling success) for every metrics.csv row of a batch that ended episodes, once ``window``
    episodes are in (``train/episodes`` and ``train/success``, the batch's mean, as train.py logs them)."""
    rolling = RollingSuccess(window)
    for row in rows:
        if not row.get("train/episodes"):
            continue
        n = float(row["train/episodes"])
        rate = rolling.add(n, n * float(row["train/success"]))
        if rate is not None:
            yield row, rate


# ---- timing ----------------------------------------------------------------------


@dataclass
class Bench:
    """One row: ``run(k)`` runs k calls of its loop body, each ``frames_per_call`` env steps."""

    key: str
    label: str
    envs: int
    run: Callable[[int], None]
    frames_per_call: int
    close: Callable[[], None] = lambda: None
    extra: Callable[[], dict] = dict  # row-specific numbers gathered after timing
    calls: int = 0
    seconds: list = field(default_factory=list)


def warm_up(bench: Bench, target_s: float, warm_s: float) -> int:
    """Call ``run(1)`` until at least 2 calls and ``warm_s`` seconds; the rate of
    the calls after the first fixes the calls per repeat (about ``target_s``)."""
    calls, t0, t_first = 0, time.perf_counter(), None
    while True:
        bench.run(1)
        calls += 1
        now = time.perf_counter()
        if t_first is None:
            t_first = now
        if calls >= 2 and now - t0 >= warm_s:
            break
    rate = (calls - 1) / max(now - t_first, 1e-9)
    bench.calls = max(1, math.ceil(target_s * rate))
    return calls


def time_once(bench: Bench) -> None:
    t = time.perf_counter()
    bench.run(bench.calls)
    bench.seconds.append(time.perf_counter() - t)


def bench_result(bench: Bench) -> dict:
    fps = [bench.calls * bench.frames_per_call / s for s in bench.seconds]
    return {
        "label": bench.label,
        "envs": bench.envs,
        "steps_per_s": max(fps),
        "steps_per_s_repeats": fps,
        "seconds_repeats": bench.seconds,
        "calls_per_repeat": bench.calls,
        "env_steps_per_repeat": bench.calls * bench.frames_per_call,
        **bench.extra(),
    }


# ---- the loops of every task -------------------------------------------------------


def _uniform_sampler(spec):
    """Uniform actions in a bounded spec's box with one torch.rand call: TorchRL's spec.rand()
    costs about 25 us a call here, more than the raw rows spend drawing theirs with NumPy."""
    import torch
    from torchrl.data import Bounded

    if not isinstance(spec, Bounded):
        return spec.rand
    low, high = spec.space.low, spec.space.high
    return lambda: low + (high - low) * torch.rand(spec.shape, dtype=spec.dtype)


def torchrl_loop(env):
    """The loop every TorchRL row times: random action, step_and_maybe_reset."""
    state = {"td": env.reset()}
    sample = _uniform_sampler(env.action_spec)

    def run(k):
        td = state["td"]
        for _ in range(k):
            td["action"] = sample()
            _, td = env.step_and_maybe_reset(td)
        state["td"] = td

    return run


def torchrl_bench(task, key: str = "ours/torchrl", label: str | None = None) -> Bench:
    """The TorchRL row of any task: ``torchrl_loop`` over ``BatchedMujocoEnv(task)``."""
    from torchrl_nav.envs.batched import BatchedMujocoEnv

    env = BatchedMujocoEnv(task)
    bench = Bench(
        key,
        label or f"BatchedMujocoEnv({type(task).__name__}) step_and_maybe_reset",
        task.num_envs,
        torchrl_loop(env),
        task.num_envs,
        close=env.close,
    )
    bench.env = env  # for the breakdown pass
    return bench


def task_loop_bench(task, label: str) -> Bench:
    """The NumPy-level loop: uniform random actions, ``step``, then ``reset`` of the finished envs."""
    n = task.num_envs
    task.reset()
    rng = np.random.default_rng(0)
    counts = {"steps": 0, "resets": 0}

    def run(k):
        for _ in range(k):
            r = task.step(rng.uniform(-1.0, 1.0, (n, task.action_dim)))
            done = np.flatnonzero(r.terminated | r.truncated)
            if len(done):
                task.reset(done)
            counts["steps"] += 1
            counts["resets"] += len(done)

    return Bench(
        "ours/numpy",
        label,
        n,
        run,
        n,
        extra=lambda: {"env_resets_per_env_step": counts["resets"] / max(counts["steps"] * n, 1)},
    )


# ---- peers: Stable-Baselines3 VecEnvs, TorchRL's MujocoEnv on drone2d --------------------

PLAIN_GYM_ID = "peers/Drone2DPlain-v0"  # registered by benchmarks/peers/drone2d_plain_gym.py


def _gym_factory(gym_id: str):
    """Build a Gymnasium env in this or a SubprocVecEnv worker process (a forkserver child: it has
    this process's sys.path, so ``benchmarks`` imports there as here)."""
    warnings.filterwarnings("ignore", module="gymnasium")
    import gymnasium

    if gym_id == PLAIN_GYM_ID:
        import benchmarks.peers.drone2d_plain_gym  # noqa: F401
    else:
        import torchrl_nav  # noqa: F401  (registers our Gymnasium ids)
    return gymnasium.make(gym_id)


def bench_sb3(gym_id: str, tag: str, vec: str, n: int) -> Bench:
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [functools.partial(_gym_factory, gym_id) for _ in range(n)]
    venv = DummyVecEnv(fns) if vec == "DummyVecEnv" else SubprocVecEnv(fns)
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)

    def run(k):
        for _ in range(k):
            venv.step(rng.uniform(-1.0, 1.0, (n, *venv.action_space.shape)).astype(np.float32))

    return Bench(f"sb3/{tag}/{vec}x{n}", f"SB3 {vec}({n}) over gym.make('{gym_id}')", n, run, n, close=venv.close)


def bench_torchrl_mujoco(workers: int, status: dict) -> list[Bench]:
    """TorchRL's MujocoEnv (backend "mujoco") on drone2d: one env, and a ParallelEnv of ``workers``.

    If MujocoEnv cannot run, both rows fall back to torchrl.envs.GymEnv over the
    plain Gymnasium peer, labelled as such, and ``status`` records why.
    """
    from torchrl.envs import ParallelEnv

    from benchmarks.peers.drone2d_plain_gym import make_torchrl_gymenv, make_torchrl_mujoco_env

    status.update(impl="subclass of torchrl.envs.custom.mujoco.MujocoEnv, backend='mujoco'", error=None)
    name, factory = "MujocoEnv(backend='mujoco')", make_torchrl_mujoco_env
    try:
        single = make_torchrl_mujoco_env()
        td = single.rand_step(single.reset())
        assert td["next", "observation"].shape[-1] == 9, "unexpected observation size"
    except Exception as err:  # noqa: BLE001  (any failure means: use the fallback, and say why)
        status.update(
            error=f"MujocoEnv could not run: {type(err).__name__}: {err}",
            traceback=traceback.format_exc(),
            impl="FALLBACK: torchrl.envs.GymEnv over benchmarks/peers PlainDrone2DEnv",
        )
        name, factory = "FALLBACK GymEnv(plain gym peer)", make_torchrl_gymenv
        single = make_torchrl_gymenv()
    single.set_seed(0)
    penv = ParallelEnv(workers, factory)
    penv.set_seed(0)
    return [
        Bench("torchrl-mujocoenv/single", f"{name}, 1 env, in process", 1, torchrl_loop(single), 1, close=single.close),
        Bench(
            "torchrl-mujocoenv/parallel",
            f"ParallelEnv({workers}, {name})",
            workers,
            torchrl_loop(penv),
            workers,
            close=penv.close,
        ),
    ]


# ---- the tasks as the throughput scripts build them, and their raw limits ------------------

TASKS = ("drone2d", "social_nav", "maze", "target_follow", "kuka_grasp")
SOCIAL_NAV_DEFAULTS = {"people": 3, "beams": 360}  # social_nav_throughput's defaults
CORNERS = np.array([[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]])  # of a (v, w) action box


def policy_beams(beams: int) -> int:
    """Policy sectors for a beam count (they must divide it)."""
    return 40 if beams % 40 == 0 else beams


def social_nav_task(num_envs: int, people: int, beams: int, nthread: int = 0):
    from torchrl_nav.envs.builder import make_task

    params = {
        "num_people": people,
        "max_people": max(people, 1),
        "observed_people": min(people, 3),
        "lidar": {"beams": beams, "policy_beams": policy_beams(beams)},
    }
    return make_task({"name": "social_nav", **params}, num_envs=num_envs, seed=0, nthread=nthread)


def maze_task(num_envs: int, beams: int | None):
    from torchrl_nav.envs.builder import make_task

    params = {} if beams is None else {"lidar": {"beams": beams, "policy_beams": policy_beams(beams)}}
    return make_task({"name": "maze", **params}, num_envs=num_envs, seed=0, nthread=0)


def target_follow_task(num_envs: int, robot: str):
    from torchrl_nav.envs.builder import make_task

    return make_task({"name": "target_follow", "robot": robot}, num_envs=num_envs, seed=0, nthread=0)


def kuka_task(num_envs: int, size: int, nthread: int):
    from torchrl_nav.envs.builder import make_task

    return make_task({"name": "kuka_grasp", "image_size": size}, num_envs=num_envs, seed=0, nthread=nthread)


def bench_raw_batch(num_envs: int, nthread: int) -> Bench:
    """drone2d's raw limit: ``mujoco.batch.Batch``, random thrusts, ``step(nstep=5)``."""
    import mujoco.batch

    from torchrl_nav.envs.task import load_mjcf

    batch = mujoco.batch.Batch(load_mjcf("drone2d.xml"), nsim=num_envs, nthread=nthread)
    ctrl = batch.bind("ctrl")
    rng = np.random.default_rng(0)
    hover = 4.905

    def run(k):
        for _ in range(k):
            ctrl[:] = rng.uniform(0.0, 2.0 * hover, (num_envs, 2))  # random thrusts over the action range
            batch.step(nstep=5)

    return Bench(
        f"raw/nthread={nthread}",
        f"mujoco.batch.Batch({num_envs}, nthread={nthread}) ctrl + step(nstep=5)",
        num_envs,
        run,
        num_envs,
    )


def social_nav_raw(num_envs: int, people: int, beams: int, nthread: int) -> Bench:
    """social_nav's physical limit: step the same model and cast the same beams, nothing else."""
    import mujoco.batch

    task = social_nav_task(1, people, beams)
    batch = mujoco.batch.Batch(task.model, nsim=num_envs, nthread=nthread)
    ctrl, qpos = batch.bind("ctrl"), batch.bind("qpos")
    rng = np.random.default_rng(0)
    angles = task.lidar.angles
    vec = np.zeros((num_envs, len(angles), 3))
    vec[:, :, 0], vec[:, :, 1] = np.cos(angles), np.sin(angles)
    pnt = np.zeros((num_envs, len(angles), 3))
    pnt[:, :, 2] = task.lidar.height
    groups = task.lidar.geomgroup
    low, high = np.array([0.0, 0.0, -1.82]), np.array([0.26, 0.0, 1.82])

    def run(k):
        for _ in range(k):
            ctrl[:] = rng.uniform(low, high, (num_envs, 3))
            batch.step(nstep=task.frame_skip)
            pnt[:, :, :2] = qpos[:, None, :2]
            batch.ray(pnt, vec, geomgroup=groups)

    return Bench(
        f"raw/nthread={nthread}",
        f"Batch({num_envs}, nthread={nthread}) step(nstep={task.frame_skip}) + ray({beams} beams)",
        num_envs,
        run,
        num_envs,
    )


def kuka_raw_physics(task) -> Bench:
    """kuka_grasp's physics cost of one env step: the task's own Batch, servo targets held."""
    task.reset()
    n, nstep = task.num_envs, task.frame_skip

    def run(k):
        for _ in range(k):
            task.batch.step(nstep=nstep)

    return Bench("raw/physics", f"task.batch.step(nstep={nstep}), servo targets held", n, run, n)


def kuka_free_camera(task):
    """A ``mujoco.MjvCamera`` at the task's nominal view."""
    import mujoco

    cam, nominal = mujoco.MjvCamera(), task.camera_nominal
    cam.lookat[:], cam.distance = nominal["lookat"], float(nominal["distance"])
    cam.azimuth, cam.elevation = float(nominal["azimuth"]), float(nominal["elevation"])
    return cam


def kuka_render_loop(task, size: int, default_quality: bool = False) -> Bench:
    """MuJoCo's Renderer, one simulation at a time, same model (or with MuJoCo's default
    tessellation), same free camera."""
    import mujoco

    model = task.model
    if default_quality:
        model = model.__copy__()
        model.vis.quality.numslices, model.vis.quality.numstacks, model.vis.quality.numquads = 28, 16, 4
    renderer = mujoco.Renderer(model, size, size)
    for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
        renderer.scene.flags[flag] = 0
    data, cam = mujoco.MjData(model), kuka_free_camera(task)
    qpos, n = task.qpos, task.num_envs

    def run(k):
        for _ in range(k):
            for i in range(n):
                data.qpos[:] = qpos[i]
                mujoco.mj_kinematics(model, data)
                mujoco.mj_camlight(model, data)
                renderer.update_scene(data, cam)
                renderer.render()

    tag = "default-quality" if default_quality else "loop"
    what = "MuJoCo's default tessellation" if default_quality else "the MJCF's coarse tessellation"
    return Bench(
        f"raw/render-{tag}/{size}px",
        f"mujoco.Renderer({size}x{size}), one sim after another, {what}",
        n,
        run,
        n,
        close=renderer.close,
    )


def kuka_torchrl_bench(task) -> Bench:
    """kuka_grasp's TorchRL row: whole episodes per call (every env of the batch grasps, and restarts, at
    the same step, so a repeat that ended between grasps would leave out the costliest step)."""
    from torchrl_nav.envs.batched import BatchedMujocoEnv

    env = BatchedMujocoEnv(task)
    loop = torchrl_loop(env)
    return Bench(
        "ours/torchrl",
        "BatchedMujocoEnv(KukaGraspTask) step_and_maybe_reset",
        task.num_envs,
        lambda k: loop(k * task.max_steps),
        task.num_envs * task.max_steps,
    )


# ---- the (raw, ours) point of every task: scaling.py's curves, task_peers.py's rows ------------------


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


def raw_batch_bench(
    task, num_envs: int, ctrl_box: tuple[np.ndarray, np.ndarray], sensor: Callable | None = None, what: str = ""
) -> Bench:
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

    return Bench(
        "raw", f"Batch({num_envs}, nthread=0) random ctrl + step(nstep={nstep}){what}", num_envs, run, num_envs
    )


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


def drone2d_point(num_envs: int) -> tuple[Bench, Bench]:
    from torchrl_nav.envs.builder import make_task

    return bench_raw_batch(num_envs, 0), torchrl_bench(
        make_task({"name": "drone2d"}, num_envs=num_envs, seed=0, nthread=0)
    )


def social_nav_point(num_envs: int, people: int, beams: int) -> tuple[Bench, Bench]:
    return social_nav_raw(num_envs, people, beams, 0), torchrl_bench(social_nav_task(num_envs, people, beams))


def maze_point(num_envs: int, beams: int | None) -> tuple[Bench, Bench]:
    """beams None: the task's own LiDAR (a 25-beam forward fan)."""
    probe = maze_task(1, beams)
    raw = raw_batch_bench(
        probe,
        num_envs,
        command_ctrl_box(probe, (0, 1, 2)),
        lidar_rays(probe),
        f" + ray({len(probe.lidar.angles)} beams)",
    )
    return raw, torchrl_bench(maze_task(num_envs, beams))


def target_follow_point(num_envs: int, robot: str) -> tuple[Bench, Bench]:
    probe = target_follow_task(1, robot)
    box = command_ctrl_box(probe, probe._act) if robot == "kinematic" else wheel_ctrl_box(probe)
    return raw_batch_bench(probe, num_envs, box, what=f" ({robot})"), torchrl_bench(target_follow_task(num_envs, robot))


def kuka_point(num_envs: int, size: int) -> tuple[Bench, Bench]:
    """Raw: kuka_throughput's raw/physics (the task's own Batch, servo targets held: random joint
    targets would swing the arm through the tray, another physics load than the IK's small moves)
    followed by its raw/render-loop (mujoco.Renderer, one image per sim); ours: whole episodes."""
    task = kuka_task(num_envs, size, 0)
    physics, render = kuka_raw_physics(task), kuka_render_loop(task, size)

    def run(k):
        for _ in range(k):
            physics.run(1)
            render.run(1)

    raw = Bench(
        "raw", f"{physics.label} + mujoco.Renderer({size}x{size}) per sim", num_envs, run, num_envs, close=render.close
    )
    return raw, kuka_torchrl_bench(kuka_task(num_envs, size, 0))
