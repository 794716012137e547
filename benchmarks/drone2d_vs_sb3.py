"""drone2d: our TorchRL SAC vs Stable-Baselines3 SAC under the same wall-clock budget.

Each agent trains for ``--minutes`` of wall time (one after the other, so each gets
the same machine) and is scored periodically on the same 20 balloon games (seed
1000) by ``torchrl_nav.evaluate``:

1. ours: ``launch/train.py algo=sac`` (subprocess, torch_threads=1), defaults of conf/algo/sac.yaml;
2. sb3_default: ``SAC("MlpPolicy", DummyVecEnv([make]))`` at SB3's defaults, raw reward;
3. sb3_oursettings: 8 envs, batch 512, lr 1e-3, tau 0.05, net [64, 64], ent_coef auto_0.05,
   train_freq 2 / gradient_steps 1 (0.0625 updates per env step), 4096 warm-up steps,
   reward x 0.01.

Wall time counts everything after the agent's start, evaluations included (ours
evaluates inline in train.py, so SB3's evaluations are counted too).

    python benchmarks/drone2d_vs_sb3.py --minutes 6
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
RESULTS = ROOT / "benchmarks" / "results"
TARGET = 66.0  # the paper's balloons per 100 s
METRIC = "eval/balloons_per_100s"


def make_evaluator():
    from omegaconf import OmegaConf
    from torchrl_nav.evaluate import evaluate, make_eval_env

    env = make_eval_env(OmegaConf.load(ROOT / "conf/env/drone2d.yaml"), 20, 1000, "continuous")

    def score(policy) -> tuple[float, float]:
        mean, ci = evaluate(policy, env).summary()["balloons_per_100s"]
        return float(mean), float(ci)

    return score


class SB3Policy:
    """TensorDict in, TensorDict out: the SB3 model's deterministic action."""

    def __init__(self, model):
        self.model = model

    def __call__(self, td):
        obs = td["observation"].numpy()
        action, _ = self.model.predict(obs, deterministic=True)
        td["action"] = torch.as_tensor(np.asarray(action, np.float32)).reshape(obs.shape[0], -1)
        return td


def run_ours(minutes: float, eval_interval: int) -> dict:
    run_dir = Path(tempfile.mkdtemp(prefix="drone2d_vs_sb3_ours_")) / "run"
    cmd = [sys.executable, "launch/train.py", "algo=sac", "total_frames=100000000", f"run_dir={run_dir}",
           "progress=false", "logger=none", f"eval.interval={eval_interval}", "torch_threads=1"]
    print("ours:", " ".join(cmd), flush=True)
    budget = minutes * 60.0
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    metrics = run_dir / "metrics.csv"
    curve: list[dict] = []
    seen = 0
    while True:
        elapsed = time.perf_counter() - t0
        finished = proc.poll() is not None
        if metrics.exists():
            with open(metrics, newline="") as f:
                rows = [r for r in csv.DictReader(f) if r.get(METRIC) not in (None, "")]
            for r in rows[seen:]:
                ci = r.get(METRIC + "_ci95")
                curve.append({"wall_s": round(elapsed, 1), "frames": int(float(r["frames"])),
                              "balloons": float(r[METRIC]), "ci95": float(ci) if ci not in (None, "") else None})
                print(f"  ours  {elapsed:6.0f}s {curve[-1]['frames']:>9} frames  "
                      f"{curve[-1]['balloons']:.1f} balloons", flush=True)
            seen = len(rows)
        if finished or elapsed >= budget:
            break
        time.sleep(0.5)
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    elif proc.returncode != 0:
        err = proc.stderr.read().decode(errors="replace")[-3000:]
        raise RuntimeError(f"train.py failed ({proc.returncode}):\n{err}")
    return {"curve": curve, "run_dir": str(run_dir), "command": " ".join(cmd)}


def run_sb3(name: str, minutes: float, eval_every_s: float, ours_settings: bool) -> dict:
    import gymnasium as gym
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    import torchrl_nav  # noqa: F401  (registers the gym ids)

    torch.set_num_threads(1)
    budget = minutes * 60.0
    t0 = time.perf_counter()
    score = make_evaluator()

    if ours_settings:
        def make():
            return gym.wrappers.TransformReward(gym.make("torchrl_nav/Drone2D-v0"), lambda r: 0.01 * r)

        venv = DummyVecEnv([make] * 8)
        kwargs = dict(batch_size=512, learning_rate=1e-3, tau=0.05, gamma=0.99, ent_coef="auto_0.05",
                      train_freq=2, gradient_steps=1, learning_starts=4096, buffer_size=300_000,
                      policy_kwargs=dict(net_arch=[64, 64]))
        settings = {**kwargs, "n_envs": 8, "reward_scale": 0.01}
    else:
        def make():
            return gym.make("torchrl_nav/Drone2D-v0")

        venv = DummyVecEnv([make] * 1)
        kwargs = {}
        settings = {"n_envs": 1, "defaults": True}
    model = SAC("MlpPolicy", venv, seed=0, verbose=0, device="cpu", **kwargs)
    settings = {k: (str(v) if isinstance(v, dict) else v) for k, v in settings.items()}
    curve: list[dict] = []

    class Evaluate(BaseCallback):
        def __init__(self):
            super().__init__()
            self.last = time.perf_counter()

        def record(self):
            mean, ci = score(SB3Policy(self.model))
            elapsed = time.perf_counter() - t0
            curve.append({"wall_s": round(elapsed, 1), "frames": int(self.num_timesteps),
                          "balloons": mean, "ci95": ci})
            print(f"  {name}  {elapsed:6.0f}s {self.num_timesteps:>9} frames  {mean:.1f} balloons", flush=True)
            self.last = time.perf_counter()

        def _on_step(self) -> bool:
            now = time.perf_counter()
            if now - t0 >= budget:
                return False
            if now - self.last >= eval_every_s:
                self.record()
            return time.perf_counter() - t0 < budget

    cb = Evaluate()
    model.learn(total_timesteps=10**9, callback=cb)
    cb.record()  # final score at the budget
    return {"curve": curve, "settings": settings}


def summarize(curve: list[dict]) -> dict:
    first = next((p for p in curve if p["balloons"] >= TARGET), None)
    best = max(curve, key=lambda p: p["balloons"]) if curve else None
    final = curve[-1] if curve else None
    return {
        "wall_s_to_66": first["wall_s"] if first else None,
        "frames_to_66": first["frames"] if first else None,
        "reached_66": "yes" if first else "not reached within budget",
        "best": best, "final": final,
        "wall_s_total": final["wall_s"] if final else None,
        "frames_total": final["frames"] if final else None,
    }


def fmt(p) -> str:
    return "n/a" if p is None else f"{p['balloons']:.1f} ± {p['ci95'] or 0:.1f}"


def write_outputs(out: dict) -> str:
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "drone2d_vs_sb3.json").write_text(json.dumps(out, indent=2))
    lines = [f"# drone2d: ours vs SB3 SAC, {out['minutes']} min wall clock each", "",
             f"Balloons per 100-s game on the same 20 games (seed 1000), 95% CI; {out['machine']}. "
             "Wall time includes evaluations and start-up.", "",
             "| agent | frames in budget | wall s to 66 | frames to 66 | best | final |",
             "|---|---:|---:|---:|---:|---:|"]
    for name, a in out["agents"].items():
        s = a["summary"]
        w = f"{s['wall_s_to_66']:.0f}" if s["wall_s_to_66"] is not None else "not reached within budget"
        fr = f"{s['frames_to_66']:,}" if s["frames_to_66"] is not None else "—"
        tot = f"{s['frames_total']:,}" if s["frames_total"] is not None else "—"
        lines.append(f"| {name} | {tot} | {w} | {fr} | {fmt(s['best'])} | {fmt(s['final'])} |")
    lines += ["", f"Command: `{out['command']}`", ""]
    table = "\n".join(lines)
    (RESULTS / "drone2d_vs_sb3.md").write_text(table)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name, a in out["agents"].items():
        c = a["curve"]
        if not c:
            continue
        x = np.array([p["wall_s"] for p in c]) / 60.0
        y = np.array([p["balloons"] for p in c])
        e = np.array([p["ci95"] or 0.0 for p in c])
        ax.plot(x, y, marker=".", label=name)
        ax.fill_between(x, y - e, y + e, alpha=0.15)
    ax.axhline(TARGET, ls="--", color="k", lw=1, label="paper (66)")
    ax.set_xlabel("wall-clock minutes")
    ax.set_ylabel("balloons per 100 s (20 games)")
    ax.set_title("drone2d: TorchRL SAC (ours) vs SB3 SAC")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(RESULTS / "drone2d_vs_sb3.png", dpi=120)
    return table


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=6.0, help="wall-clock budget per agent")
    p.add_argument("--eval-every", type=float, default=25.0, help="SB3: seconds between evaluations")
    p.add_argument("--ours-eval-interval", type=int, default=10, help="ours: iterations (2048 frames) between evals")
    p.add_argument("--agents", default="ours,sb3_default,sb3_oursettings")
    args = p.parse_args()
    out = {"minutes": args.minutes, "target": TARGET, "eval": "20 games, seed 1000, deterministic policy",
           "machine": f"{os.cpu_count()} CPU cores", "torch": torch.__version__,
           "command": "python benchmarks/drone2d_vs_sb3.py " + " ".join(sys.argv[1:]), "agents": {}}
    for name in args.agents.split(","):
        print(f"== {name} ({args.minutes} min)", flush=True)
        try:
            if name == "ours":
                a = run_ours(args.minutes, args.ours_eval_interval)
            elif name == "sb3_default":
                a = run_sb3(name, args.minutes, args.eval_every, ours_settings=False)
            elif name == "sb3_oursettings":
                a = run_sb3(name, args.minutes, args.eval_every, ours_settings=True)
            else:
                raise SystemExit(f"unknown agent {name}")
        except Exception as exc:  # keep the other agents' results
            print(f"{name} failed: {exc!r}", flush=True)
            a = {"curve": [], "error": repr(exc)}
        a["summary"] = summarize(a["curve"])
        out["agents"][name] = a
        write_outputs(out)  # partial results survive an interrupted run
    print(write_outputs(out))


if __name__ == "__main__":
    main()
