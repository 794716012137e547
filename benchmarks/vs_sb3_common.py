"""What every "ours vs Stable-Baselines3 under the same wall clock" benchmark shares (benchmarks/drone2d_vs_sb3.py,
benchmarks/social_nav_vs_sb3.py); the helpers of all the benchmarks are in benchmarks/harness.py.

A task's comparison is described once by a :class:`Comparison` (its env, the
``launch/train.py`` arguments of ours, the evaluation metric and the paper's target,
the texts of the report) and each SB3 agent by an :class:`SB3Agent` (algorithm class,
number of envs, keyword arguments, reward scale).  Then:

- :func:`run_ours` trains ours in a subprocess and reads its periodic evaluations from
  the run's metrics.csv;
- :func:`run_sb3` trains an SB3 agent in this process, scoring it every ``eval_every_s``
  seconds with :func:`make_evaluator` (``torchrl_nav.evaluation.evaluate`` on the very episodes our
  train.py evaluates on) through :class:`SB3Policy`;
- :func:`compare` runs the agents one after the other, :func:`summarize` finds the first
  evaluation at or above the target, :func:`write_outputs` writes ``<stem>.json``, ``.md``
  and ``.png``.

Curve points are ``{"wall_s", "frames", <point_key>, "ci95"}``; wall time counts
everything after an agent's start, evaluations and start-up included.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
OURS_FRAMES = 100_000_000  # "forever": ours is stopped by the wall clock, not by total_frames
SB3_FRAMES = 10**9


@dataclass(frozen=True)
class Comparison:
    """One task's ours-vs-SB3 comparison: what runs, what is scored, how it is reported."""

    stem: str  # output file names: <stem>.json / .md / .png
    env_conf: str  # the env config the evaluator is built from (relative to the repo)
    gym_id: str  # the same task as a Gymnasium env, for SB3
    train_args: tuple[str, ...]  # launch/train.py arguments that select ours (algo=..., experiment=...)
    metric: str  # the evaluation key without "eval/" (train.py logs eval/<metric>)
    point_key: str  # the score's name in the curve points of the JSON
    target: float  # the paper's headline result
    target_tag: str  # summary keys: wall_s_to_<tag>, frames_to_<tag>, reached_<tag>
    episodes: int  # evaluation episodes (one per env)
    eval_seed: int
    title: str  # markdown heading, before ", N min wall clock each"
    what: str  # markdown: what the score is and where it comes from
    target_text: str  # table header: "wall s to <target_text>"
    plot_title: str
    ylabel: str
    target_label: str  # legend of the target line
    digits: int = 1  # decimals of the score in the table and the log
    action_mode: str = "continuous"
    gym_kwargs: dict = field(default_factory=dict)  # task parameters for gymnasium.make
    env_overrides: dict = field(default_factory=dict)  # keys of env_conf the evaluation changes (e.g. discrete_set)
    notes: tuple[str, ...] = ()  # markdown bullets after the table (what SB3 cannot mirror, ...)

    @property
    def eval_key(self) -> str:
        return "eval/" + self.metric


@dataclass
class SB3Agent:
    """An SB3 learner: ``algo("MlpPolicy", DummyVecEnv of n_envs, seed=0, **kwargs)``, reward x reward_scale."""

    algo: type
    n_envs: int
    kwargs: dict = field(default_factory=dict)
    reward_scale: float | None = None  # None: the raw reward
    defaults: bool = False  # SB3 at its defaults: the settings record says only that

    def settings(self) -> dict:
        """The JSON record of this agent's settings (read after the model is built: SB3 fills
        policy_kwargs in, and the record shows what it ran with)."""
        if self.defaults:
            return {"n_envs": self.n_envs, "defaults": True}
        raw = {**self.kwargs, "n_envs": self.n_envs, "reward_scale": self.reward_scale}
        return {k: (v if isinstance(v, (int, float, str, bool, type(None), list)) else str(v)) for k, v in raw.items()}


def sb3_dqn_oursettings(algo, n_envs: int, **policy_kwargs) -> SB3Agent:
    """SB3 DQN with our DQN's numbers (``algo``: the composed config's algo section) on ``n_envs`` envs;
    ``policy_kwargs`` go to SB3's policy beside the MLP's (a features extractor, for images)."""
    from stable_baselines3 import DQN

    from torchrl_nav.models.mlp import ACTIVATIONS

    frames_per_update = round(1 / algo.utd_ratio)  # env steps per gradient step
    kwargs = dict(
        batch_size=algo.batch_size,
        learning_rate=algo.lr,
        gamma=algo.gamma,
        tau=algo.tau,
        # SB3 soft-updates every target_update_interval // n_envs vector steps: once per gradient step
        target_update_interval=frames_per_update,
        train_freq=max(1, frames_per_update // n_envs),
        gradient_steps=max(1, n_envs // frames_per_update),
        learning_starts=algo.warmup_frames,
        buffer_size=algo.buffer_size,
        exploration_initial_eps=algo.eps_start,
        exploration_final_eps=algo.eps_end,
        exploration_fraction=algo.eps_annealing_frames / SB3_FRAMES,  # of SB3's total_timesteps
        n_steps=algo.get("n_step", 1),
        max_grad_norm=algo.grad_clip,
        policy_kwargs=dict(net_arch=list(algo.hidden), activation_fn=ACTIVATIONS[algo.activation], **policy_kwargs),
    )
    return SB3Agent(DQN, n_envs=n_envs, kwargs=kwargs, reward_scale=float(algo.reward_scale))


# ---- scoring -----------------------------------------------------------------


def make_evaluator(cmp: Comparison) -> Callable[[Any], tuple[float, float]]:
    """policy -> (mean, 95% CI half width) of the metric on the comparison's evaluation episodes."""
    from omegaconf import OmegaConf

    from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env

    env_cfg = OmegaConf.merge(OmegaConf.load(ROOT / cmp.env_conf), cmp.env_overrides)
    env = make_eval_env(env_cfg, cmp.episodes, cmp.eval_seed, cmp.action_mode)

    def score(policy) -> tuple[float, float]:
        mean, ci = evaluate(policy, env).summary()[cmp.metric]
        return float(mean), float(ci)

    return score


class SB3Policy:
    """TensorDict in, TensorDict out: the SB3 model's deterministic action (one-hot for a discrete
    action space, as our batched env reads discrete actions)."""

    def __init__(self, model):
        self.model = model
        space = model.action_space
        self.n_discrete = int(space.n) if hasattr(space, "n") else None

    def __call__(self, td):
        obs = td["observation"].numpy()
        action, _ = self.model.predict(obs, deterministic=True)
        if self.n_discrete is not None:
            td["action"] = torch.nn.functional.one_hot(
                torch.as_tensor(np.asarray(action, np.int64)).reshape(-1), self.n_discrete
            )
        else:
            td["action"] = torch.as_tensor(np.asarray(action, np.float32)).reshape(obs.shape[0], -1)
        return td


def point(cmp: Comparison, wall_s: float, frames: int, value: float, ci) -> dict:
    return {
        "wall_s": round(wall_s, 1),
        "frames": int(frames),
        cmp.point_key: float(value),
        "ci95": float(ci) if ci not in (None, "") else None,
    }


def log_point(cmp: Comparison, name: str, p: dict) -> None:
    print(
        f"  {name}  {p['wall_s']:6.0f}s {p['frames']:>9} frames  {p[cmp.point_key]:.{cmp.digits}f} {cmp.point_key}",
        flush=True,
    )


# ---- ours: launch/train.py in a subprocess ------------------------------------


def ours_command(cmp: Comparison, run_dir: Path, eval_interval: int, frames: int | None, extra: list[str]) -> list[str]:
    return [
        sys.executable,
        "launch/train.py",
        *cmp.train_args,
        f"total_frames={frames or OURS_FRAMES}",
        f"run_dir={run_dir}",
        "progress=false",
        "logger=none",
        f"eval.interval={eval_interval}",
        "torch_threads=1",
        *extra,
    ]


def read_rows(metrics: Path) -> list[dict]:
    if not metrics.exists():
        return []
    with open(metrics, newline="") as f:
        return list(csv.DictReader(f))


def eval_scores(cmp: Comparison, rows: list[dict]) -> list[tuple[float, float, Any]]:
    """(frames, score, 95% CI) of every metrics.csv row that carries an evaluation (train.py evaluates
    every eval.interval iterations)."""
    key = cmp.eval_key
    return [(float(r["frames"]), float(r[key]), r.get(key + "_ci95")) for r in rows if r.get(key) not in (None, "")]


Scores = Callable[[Comparison, list[dict]], list[tuple[float, float, Any]]]


def stop(proc: subprocess.Popen) -> None:
    """SIGTERM the run's process group (train.py stops cleanly on it), SIGKILL if it hangs."""
    os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def reached(cmp: Comparison, curve: list[dict]) -> bool:
    return bool(curve) and curve[-1][cmp.point_key] >= cmp.target


def run_ours(
    cmp: Comparison,
    minutes: float,
    eval_interval: int,
    frames: int | None = None,
    extra: list[str] | None = None,
    stop_at_target: bool = False,
    scores: Scores = eval_scores,
) -> dict:
    """Train ours for ``minutes`` (or until ``frames``, or with ``stop_at_target`` until a score
    reaches the target); its curve is the run's scores (``scores`` of its metrics.csv rows: by default
    its periodic evaluations), stamped with the wall time at which this process saw them."""
    run_dir = Path(tempfile.mkdtemp(prefix=f"{cmp.stem}_ours_")) / "run"
    cmd = ours_command(cmp, run_dir, eval_interval, frames, extra or [])
    print("ours:", " ".join(cmd), flush=True)
    budget = minutes * 60.0
    t0 = time.perf_counter()
    # stderr to a file: a pipe nobody reads fills (64 KB) and blocks the run on its next write
    log = run_dir.parent / "stderr.log"
    with open(log, "wb") as err_file:
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=err_file, start_new_session=True)
    curve: list[dict] = []
    seen = 0
    while True:
        elapsed = time.perf_counter() - t0
        finished = proc.poll() is not None  # polled before reading: a finished run's last rows are read
        rows = scores(cmp, read_rows(run_dir / "metrics.csv"))
        for frames_then, value, ci95 in rows[seen:]:
            curve.append(point(cmp, elapsed, frames_then, value, ci95))
            log_point(cmp, "ours", curve[-1])
            if stop_at_target and reached(cmp, curve):
                break
        seen = len(rows)
        if finished or elapsed >= budget or (stop_at_target and reached(cmp, curve)):
            break
        time.sleep(0.5)
    if proc.poll() is None:
        stop(proc)
    elif proc.returncode != 0:
        err = log.read_text(errors="replace")[-3000:]
        raise RuntimeError(f"train.py failed ({proc.returncode}):\n{err}")
    return {"curve": curve, "run_dir": str(run_dir), "command": " ".join(cmd)}


# ---- SB3 in this process ------------------------------------------------------


def make_vec_env(cmp: Comparison, n_envs: int, reward_scale: float | None):
    import importlib

    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    importlib.import_module("torchrl_nav")  # registers the gym ids

    def make():
        env = gym.make(cmp.gym_id, **cmp.gym_kwargs)
        if reward_scale is None:
            return env
        return gym.wrappers.TransformReward(env, lambda r: reward_scale * r)

    return DummyVecEnv([make] * n_envs)


def sb3_callback(
    cmp: Comparison,
    name: str,
    score,
    t0: float,
    budget: float,
    eval_every_s: float,
    frames: int | None,
    curve: list[dict],
    stop_at_target: bool = False,
):
    """An SB3 callback that scores the model every ``eval_every_s`` and stops it at the budget
    (with ``stop_at_target``, also at the first score at or above the target)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Evaluate(BaseCallback):
        def __init__(self):
            super().__init__()
            self.last = time.perf_counter()

        def record(self):
            mean, ci = score(SB3Policy(self.model))
            curve.append(point(cmp, time.perf_counter() - t0, self.num_timesteps, mean, ci))
            log_point(cmp, name, curve[-1])
            self.last = time.perf_counter()

        def over(self) -> bool:
            return (
                time.perf_counter() - t0 >= budget
                or (frames is not None and self.num_timesteps >= frames)
                or (stop_at_target and reached(cmp, curve))
            )

        def _on_step(self) -> bool:
            if self.over():
                return False
            if time.perf_counter() - self.last >= eval_every_s:
                self.record()
            return not self.over()

    return Evaluate()


def run_sb3(
    cmp: Comparison,
    name: str,
    agent: SB3Agent,
    minutes: float,
    eval_every_s: float,
    frames: int | None = None,
    stop_at_target: bool = False,
    seed: int = 0,
) -> dict:
    """Train ``agent`` for ``minutes`` (or until ``frames``, or the target), scored periodically and
    once at the end (unless it stopped on reaching the target)."""
    torch.set_num_threads(1)  # as ours (torch_threads=1): more threads fight MuJoCo on few cores
    budget = minutes * 60.0
    t0 = time.perf_counter()
    score = make_evaluator(cmp)
    venv = make_vec_env(cmp, agent.n_envs, agent.reward_scale)
    model = agent.algo("MlpPolicy", venv, seed=seed, verbose=0, device="cpu", **agent.kwargs)
    settings = agent.settings()
    curve: list[dict] = []
    cb = sb3_callback(cmp, name, score, t0, budget, eval_every_s, frames, curve, stop_at_target)
    model.learn(total_timesteps=SB3_FRAMES, callback=cb)
    if not (stop_at_target and reached(cmp, curve)):
        cb.record()  # final score at the budget
    return {"curve": curve, "settings": settings, "seed": seed}


# ---- results ------------------------------------------------------------------


def summarize(cmp: Comparison, curve: list[dict]) -> dict:
    tag, key = cmp.target_tag, cmp.point_key
    first = next((p for p in curve if p[key] >= cmp.target), None)
    best = max(curve, key=lambda p: p[key]) if curve else None
    final = curve[-1] if curve else None
    return {
        f"wall_s_to_{tag}": first["wall_s"] if first else None,
        f"frames_to_{tag}": first["frames"] if first else None,
        f"reached_{tag}": "yes" if first else "not reached within budget",
        "best": best,
        "final": final,
        "wall_s_total": final["wall_s"] if final else None,
        "frames_total": final["frames"] if final else None,
    }


def fmt(cmp: Comparison, p) -> str:
    d = cmp.digits
    if p is None:
        return "n/a"
    value = f"{p[cmp.point_key]:.{d}f}"
    return value if p["ci95"] is None else f"{value} ± {p['ci95']:.{d}f}"  # no CI: a rolling rate, not an evaluation


def header(cmp: Comparison, minutes: float, eval_text: str, command: str) -> dict:
    """The JSON's top level; ``agents`` is filled in by :func:`compare`."""
    return {
        "minutes": minutes,
        "target": cmp.target,
        "eval": eval_text,
        "machine": f"{os.cpu_count()} CPU cores",
        "torch": torch.__version__,
        "command": command,
        "agents": {},
    }


def markdown(cmp: Comparison, out: dict) -> str:
    tag = cmp.target_tag
    lines = [
        f"# {cmp.title}, {out['minutes']} min wall clock each",
        "",
        f"{cmp.what}; {out['machine']}. Wall time includes evaluations and start-up.",
        "",
        f"| agent | frames in budget | wall s to {cmp.target_text} | frames to {cmp.target_text} | best | final |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, a in out["agents"].items():
        s = a["summary"]
        w = f"{s[f'wall_s_to_{tag}']:.0f}" if s[f"wall_s_to_{tag}"] is not None else "not reached within budget"
        fr = f"{s[f'frames_to_{tag}']:,}" if s[f"frames_to_{tag}"] is not None else "—"
        tot = f"{s['frames_total']:,}" if s["frames_total"] is not None else "—"
        lines.append(f"| {name} | {tot} | {w} | {fr} | {fmt(cmp, s['best'])} | {fmt(cmp, s['final'])} |")
    if cmp.notes:
        lines += [""] + [f"- {n}" for n in cmp.notes]
    lines += ["", f"Command: `{out['command']}`", ""]
    return "\n".join(lines)


def plot(cmp: Comparison, out: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name, a in out["agents"].items():
        c = a["curve"]
        if not c:
            continue
        x = np.array([p["wall_s"] for p in c]) / 60.0
        y = np.array([p[cmp.point_key] for p in c])
        e = np.array([p["ci95"] or 0.0 for p in c])
        ax.plot(x, y, marker=".", label=name)
        ax.fill_between(x, y - e, y + e, alpha=0.15)
    ax.axhline(cmp.target, ls="--", color="k", lw=1, label=cmp.target_label)
    ax.set_xlabel("wall-clock minutes")
    ax.set_ylabel(cmp.ylabel)
    ax.set_title(cmp.plot_title)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_outputs(cmp: Comparison, out: dict, out_dir: Path = RESULTS) -> str:
    """<stem>.json, .md and .png in ``out_dir``; returns the markdown."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / f"{cmp.stem}.json").write_text(json.dumps(out, indent=2))
    table = markdown(cmp, out)
    (out_dir / f"{cmp.stem}.md").write_text(table)
    plot(cmp, out, out_dir / f"{cmp.stem}.png")
    return table


_RUNNERS: dict[str, Callable[[], dict]] = {}  # what a forked worker of compare(parallel > 1) runs


def run_agent(name: str) -> dict:
    """One agent's result; a failure is recorded, not raised (the other agents' results are kept)."""
    print(f"== {name}", flush=True)
    try:
        if name not in _RUNNERS:
            raise SystemExit(f"unknown agent {name}")
        return _RUNNERS[name]()
    except Exception as exc:
        print(f"{name} failed: {exc!r}", flush=True)
        return {"curve": [], "error": repr(exc)}


def compare(
    cmp: Comparison,
    out: dict,
    names: list[str],
    runners: dict[str, Callable[[], dict]],
    out_dir: Path = RESULTS,
    parallel: int = 1,
) -> str:
    """Run the named agents into ``out["agents"]``, one after the other or ``parallel`` at a time (each
    in a forked process; every agent is single-threaded, so on a 2-core machine 2 at a time give each
    a core), writing the results after each (partial results survive an interrupted run); returns the
    markdown."""
    import concurrent.futures
    import multiprocessing

    _RUNNERS.clear()
    _RUNNERS.update(runners)
    if parallel > 1:
        out["parallel"] = parallel  # the agents' wall clocks were measured two (or more) at a time

    def keep(name: str, a: dict) -> None:
        a["summary"] = summarize(cmp, a["curve"])
        out["agents"][name] = a
        write_outputs(cmp, out, out_dir)

    if parallel <= 1:
        for name in names:
            keep(name, run_agent(name))
    else:
        with concurrent.futures.ProcessPoolExecutor(parallel, mp_context=multiprocessing.get_context("fork")) as pool:
            futures = {name: pool.submit(run_agent, name) for name in names}
            for name in names:  # in the order asked for, so the JSON's order does not depend on timing
                keep(name, futures[name].result())
    return write_outputs(cmp, out, out_dir)
