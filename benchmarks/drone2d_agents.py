"""drone2d: the paper's agents' learning curves (DQN, SAC with both d, PPO) in one figure.

    python -m benchmarks.drone2d_agents [--agents drone2d_sac_d003 ...] [--frames 600000] [--seed 0]
        [--set AGENT:KEY=VALUE ...] [--runs NAME=RUN_DIR ...] [--out benchmarks/results]
        [--runs-dir outputs/drone2d_agents]

Train mode: each agent (an experiment config in conf/experiment/) trains with
``python launch/train.py experiment=<agent> total_frames=<frames> seed=<seed> run_dir=<runs-dir>/<agent>_s<seed>
progress=false`` in a subprocess, one after the other so each gets the same machine; ``--set
drone2d_ppo:total_frames=4000000`` adds (or replaces) one override of one agent, and an off-policy agent
whose replay buffer is smaller than its run gets ``algo.buffer_size=<total_frames>``. A finished run
folder of the same length is reused, an unfinished one with checkpoints is resumed.
Collect mode: ``--runs drone2d_sac_d003_5M=outputs/2026-12-14/01-41-13_drone2d_sac_s0`` reads an existing
run folder instead (an unfinished run is read as far as it got). Without --runs every agent trains;
with --runs only the --agents named train; both can mix.

From every run's metrics.csv: the evaluation curve (frames, training seconds, balloons per 100-s game
and its 95% CI), the best and the final evaluation and the first at or above the paper's 66; from
run.json its training commands, from checkpoints/best.json the kept best policy. Writes
drone2d_agents.json, drone2d_agents.md (with whether d = 0.003 beats d = 0.0006 at the same frames)
and drone2d_agents.png (balloons against env frames and against training minutes) to --out.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.harness import machine_info, machine_summary

REPO = Path(__file__).resolve().parents[1]

AGENTS = ["drone2d_sac_d003", "drone2d_sac_d0006", "drone2d_ppo", "drone2d_dqn", "drone2d_dqn_grid5"]
METRIC = "eval/balloons_per_100s"
CI = "eval/balloons_per_100s_ci95"
PAPER_SCORE = 66.0  # the paper's SAC_2 (d = 0.003): balloons in a 100-s game
PID_SCORE = 58.9  # the PID's 20-game tournament score (58.9 +- 1.4 balloons per 100 s), README's drone2d table
# the paper's result per kind of agent (docs/papers/drone2d.md)
PAPER = {
    "dqn": "mean episode reward 345 at best, unstable",
    "sac_d0006": "~950 reward per 20-s episode (~9 balloons)",
    "sac_d003": "~1200 reward per 20-s episode (~12 balloons); 66 balloons per 100-s game",
    "ppo": "-",
    "dqn_grid5": "- (not in the paper)",
}
KIND_OF_AGENT = {
    "drone2d_sac_d003": "sac_d003",
    "drone2d_sac_d0006": "sac_d0006",
    "drone2d_ppo": "ppo",
    "drone2d_dqn": "dqn",
    "drone2d_dqn_grid5": "dqn_grid5",
}


# ---------------------------------------------------------------- training


def parse_sets(items: list[str]) -> dict[str, dict[str, str]]:
    """``AGENT:KEY=VALUE`` -> {agent: {key: value}}."""
    sets: dict[str, dict[str, str]] = {}
    for item in items:
        agent, colon, override = item.partition(":")
        key, eq, value = override.partition("=")
        if not colon or not eq or not key or agent not in AGENTS:
            raise SystemExit(f"--set {item}: expected AGENT:KEY=VALUE with AGENT one of {', '.join(AGENTS)}")
        sets.setdefault(agent, {})[key] = value
    return sets


def compose(overrides: list[str]):
    """The config ``launch/train.py <overrides>`` composes (to read its run length and buffer)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    with initialize_config_dir(version_base=None, config_dir=str(REPO / "conf")):
        return hydra_compose(config_name="config", overrides=overrides)


def train_overrides(agent: str, frames: int, seed: int, run_dir: Path, sets: dict[str, str]) -> tuple[list[str], int]:
    """The overrides of one agent's run (ours, then --set's, then a buffer that holds the whole run) and
    the run's total_frames."""
    chosen = {
        "experiment": agent,
        "total_frames": str(frames),
        "seed": str(seed),
        "run_dir": str(run_dir),
        "progress": "false",
        **sets,
    }
    overrides = [f"{k}={v}" for k, v in chosen.items()]
    cfg = compose(overrides)
    buffer = cfg.algo.get("buffer_size")
    if "algo.buffer_size" not in chosen and buffer is not None and int(buffer) < int(cfg.total_frames):
        overrides.append(f"algo.buffer_size={int(cfg.total_frames)}")
    return overrides, int(cfg.total_frames)


def finished(run_dir: Path) -> bool:
    """The run's final evaluation is its last row: it recorded rollouts/eval_<last iteration>.rrd and
    filled that row's evaluation (an earlier segment of a resumed run has its own .rrd).  The study's runs
    keep eval.record_envs > 0: with 0 a run writes no recording and would never count as finished."""
    path = run_dir / "metrics.csv"
    if not path.is_file():
        return False
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or not rows[-1].get(METRIC) or not rows[-1].get("iteration"):
        return False
    return (run_dir / "rollouts" / f"eval_{int(float(rows[-1]['iteration'])):06d}.rrd").is_file()


def saved_config(run_dir: Path) -> dict:
    path = run_dir / "config.yaml"
    if not path.is_file():
        return {}
    from omegaconf import OmegaConf

    return OmegaConf.to_container(OmegaConf.load(path))


def train(agent: str, frames: int, seed: int, runs_dir: Path, sets: dict[str, str]) -> dict:
    """Train one agent in a subprocess (or reuse / resume its folder); what ran and its wall time."""
    run_dir = (runs_dir / f"{agent}_s{seed}").resolve()
    overrides, wanted = train_overrides(agent, frames, seed, run_dir, sets)
    have = saved_config(run_dir).get("total_frames")
    if run_dir.exists() and have != wanted:
        raise SystemExit(
            f"{run_dir} holds a run of {have} frames, not {wanted}: remove it or choose another --runs-dir"
        )
    if finished(run_dir) and (eval_curve(run_dir)[1]["frames"] or 0) >= wanted:
        print(f"== {agent}: reusing the finished run {run_dir}", flush=True)
        return {"run_dir": run_dir, "source": "reused", "launched": None, "wall_s": None}
    if run_dir.exists():  # unfinished, or stopped by a signal before its total_frames
        if not any((run_dir / "checkpoints").glob("checkpoint-*")):
            raise SystemExit(f"{run_dir} exists without a checkpoint to resume: remove it or choose another --runs-dir")
        source, cmd = "resumed", ["launch/train.py", f"resume={run_dir}", "progress=false"]
    else:
        source, cmd = "trained", ["launch/train.py", *overrides]
    print(f"== {agent}: python {' '.join(cmd)}", flush=True)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, *cmd], check=True, cwd=REPO, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    print(f"   {agent}: {wall:.0f} s", flush=True)
    return {"run_dir": run_dir, "source": source, "launched": "python " + " ".join(cmd), "wall_s": round(wall, 1)}


# ---------------------------------------------------------------- reading a run


def _float(value) -> float | None:
    return None if value in (None, "") else float(value)


def eval_curve(run_dir: Path) -> tuple[list[dict], dict]:
    """The evaluation rows of metrics.csv as points, and the last row's frames and training seconds."""
    with open(run_dir / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    curve = [
        {
            "frames": int(float(r["frames"])),
            "elapsed_s": _float(r.get("time/elapsed_s")),
            "balloons": float(r[METRIC]),
            "ci95": _float(r.get(CI)),
        }
        for r in rows
        if r.get(METRIC)
    ]
    last = rows[-1] if rows else {}
    return curve, {
        "frames": int(float(last["frames"])) if last.get("frames") else None,
        "elapsed_s": _float(last.get("time/elapsed_s")),
    }


def kind_of(name: str, config: dict) -> str | None:
    """Which of the paper's agents a run is: from its saved config, else from its name."""
    algo, env = config.get("algo", {}).get("name"), config.get("env", {})
    if algo == "sac" and env.get("differential") is not None:
        return {0.003: "sac_d003", 0.0006: "sac_d0006"}.get(round(float(env["differential"]), 6))
    if algo == "dqn":
        return "dqn_grid5" if env.get("discrete_set") == "grid5" else "dqn"
    if algo == "ppo":
        return "ppo"
    for agent in sorted(AGENTS, key=len, reverse=True):  # drone2d_dqn_grid5 before drone2d_dqn
        if name.startswith(agent):
            return KIND_OF_AGENT[agent]
    return None


def read_run(name: str, run_dir: Path) -> dict:
    run_dir = Path(run_dir)
    if not (run_dir / "metrics.csv").is_file():
        raise SystemExit(f"{name}: {run_dir} holds no metrics.csv")
    curve, last = eval_curve(run_dir)
    config = saved_config(run_dir)
    run_json = run_dir / "run.json"
    commands = [e.get("command") for e in json.loads(run_json.read_text())] if run_json.is_file() else []
    best_json = run_dir / "checkpoints" / "best.json"
    best = max(curve, key=lambda p: p["balloons"]) if curve else None  # the first of equal bests
    first = next((p for p in curve if p["balloons"] >= PAPER_SCORE), None)
    kind = kind_of(name, config)
    try:
        shown = str(run_dir.resolve().relative_to(REPO))
    except ValueError:
        shown = str(run_dir)
    return {
        "run_dir": shown,
        "kind": kind,
        "paper": PAPER.get(kind, "-"),
        "algo": config.get("algo", {}).get("name"),
        "differential": config.get("env", {}).get("differential"),
        "total_frames": config.get("total_frames"),
        "finished": finished(run_dir),
        "frames": last["frames"],
        "train_elapsed_s": last["elapsed_s"],
        "commands": commands,
        "best": best,
        "final": curve[-1] if curve else None,
        "first_66": None if first is None else {"frames": first["frames"], "elapsed_s": first["elapsed_s"]},
        "best_json": json.loads(best_json.read_text()) if best_json.is_file() else None,
        "curve": curve,
    }


# ---------------------------------------------------------------- d = 0.003 against d = 0.0006


def compare_d(name_a: str, a: dict, name_b: str, b: dict) -> dict:
    """d = 0.003 (a) against d = 0.0006 (b) at the largest frame count both curves reached: the latest
    evaluation of each at or before it. ``beats`` when the 95% CIs do not overlap and a is higher."""
    ca, cb = a["curve"], b["curve"]
    frames = min(ca[-1]["frames"], cb[-1]["frames"]) if ca and cb else None
    pa = [p for p in ca if p["frames"] <= frames] if frames is not None else []
    pb = [p for p in cb if p["frames"] <= frames] if frames is not None else []
    out = {"d003": name_a, "d0006": name_b, "frames": frames, "verdict": None}
    if not pa or not pb:
        out["sentence"] = (
            f"{name_a} (d = 0.003) and {name_b} (d = 0.0006) share no evaluated frame count, so they are not compared."
        )
        return out
    x, y = pa[-1], pb[-1]
    ex, ey = x["ci95"] or 0.0, y["ci95"] or 0.0
    bx, by = max(p["balloons"] for p in pa), max(p["balloons"] for p in pb)
    if x["balloons"] - ex > y["balloons"] + ey:
        verdict, text = "beats", "d = 0.003 beats d = 0.0006, as in the paper"
    elif y["balloons"] - ey > x["balloons"] + ex:
        verdict, text = "loses", "d = 0.0006 beats d = 0.003: measured otherwise than the paper"
    else:
        verdict, text = (
            "overlaps",
            (
                "their 95% CIs overlap, so d = 0.003 does not clearly beat d = 0.0006 here "
                "(the paper: ~12 against ~9 balloons per 20-s episode)"
            ),
        )
    out.update(verdict=verdict, d003_point=x, d0006_point=y, d003_best=bx, d0006_best=by)
    out["sentence"] = (
        f"At {frames:,} frames, the most both {name_a} (d = 0.003) and {name_b} (d = 0.0006) "
        f"reached, their latest evaluations score {x['balloons']:.1f} +- {ex:.1f} "
        f"(at {x['frames']:,} frames) against {y['balloons']:.1f} +- {ey:.1f} (at {y['frames']:,}), "
        f"best so far {bx:.1f} against {by:.1f}: {text}."
    )
    return out


def d_comparisons(agents: dict) -> list[dict]:
    big = [n for n, a in agents.items() if a["kind"] == "sac_d003"]
    small = [n for n, a in agents.items() if a["kind"] == "sac_d0006"]
    return [compare_d(a, agents[a], b, agents[b]) for a in big for b in small]


# ---------------------------------------------------------------- outputs


def _minutes(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    return f"{seconds:.0f} s" if seconds < 60 else f"{seconds / 60:.1f} min"


def _point(p: dict | None, where: bool = True) -> str:
    if p is None:
        return "no evaluation"
    text = f"{p['balloons']:.1f} +- {p['ci95'] or 0.0:.1f}"
    return f"{text} at {p['frames']:,} frames, {_minutes(p['elapsed_s'])}" if where else text


def table(results: dict) -> str:
    m = results["machine"]
    lines = [
        "# drone2d: the paper's agents, balloons per 100-s game",
        "",
        "Periodic evaluations of train.py (20 balloon games of 100 s, evaluation seed 1000, deterministic "
        "policy, 95% CI) against env frames (steps of 5 frames) and training wall clock (time/elapsed_s: "
        "training and its periodic evaluations, resumes included; start-up and the final evaluation not). "
        f"{machine_summary(m, results['loadavg_end'], 'runs made one after the other')}.",
        "",
        "| agent | frames | wall-clock | best | final | time to 66 | paper's result |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    for name, a in results["agents"].items():
        wall = _minutes(a["train_elapsed_s"])
        if a.get("wall_s") is not None:
            wall += f" ({_minutes(a['wall_s'])} in all)"
        final = _point(a["final"], where=False)
        if not a["finished"]:
            final += " (latest: the run had not finished)"
        elif a["total_frames"] and a["frames"] is not None and a["frames"] < a["total_frames"]:
            final += f" (stopped at {a['frames']:,} of its {a['total_frames']:,} frames)"
        t66 = (
            "not reached"
            if a["first_66"] is None
            else f"{_minutes(a['first_66']['elapsed_s'])}, {a['first_66']['frames']:,} frames"
        )
        frames = "-" if a["frames"] is None else f"{a['frames']:,}"
        lines.append(f"| {name} | {frames} | {wall} | {_point(a['best'])} | {final} | {t66} | {a['paper']} |")
    lines += [""]
    lines += [c["sentence"] for c in results["d_comparison"]] or [
        "No comparison of d = 0.003 with d = 0.0006: the runs lack one of them."
    ]
    lines += [
        "",
        f"Dashed lines: the paper's SAC_2 ({PAPER_SCORE:g}) and the PID ({PID_SCORE}, its 20-game tournament score).",
        "",
        "![learning curves](drone2d_agents.png)",
        "",
        "Runs:",
        "",
    ]
    for name, a in results["agents"].items():
        for cmd in a["commands"] or [a.get("launched") or "-"]:
            lines.append(f"- {name} (`{a['run_dir']}`): `{cmd}`")
    lines += ["", f"Command: `{results['settings']['command']}`", ""]
    return "\n".join(lines)


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), sharey=True)
    for i, (name, a) in enumerate(results["agents"].items()):
        c = a["curve"]
        if not c:
            continue
        y = np.array([p["balloons"] for p in c])
        e = np.array([p["ci95"] or 0.0 for p in c])
        xs = (
            np.array([p["frames"] for p in c]) / 1e6,
            np.array([p["elapsed_s"] if p["elapsed_s"] is not None else np.nan for p in c]) / 60.0,
        )
        for ax, x in zip(axes, xs, strict=True):
            ax.plot(x, y, marker=".", ms=3, color=f"C{i}", label=name)
            ax.fill_between(x, y - e, y + e, color=f"C{i}", alpha=0.15)
    for ax, xlabel in zip(axes, ["env frames (millions of steps)", "training wall-clock minutes"], strict=True):
        ax.axhline(PAPER_SCORE, ls="--", color="k", lw=1, label=f"paper's SAC_2 ({PAPER_SCORE:g})")
        ax.axhline(PID_SCORE, ls="--", color="0.5", lw=1, label=f"PID ({PID_SCORE})")
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("balloons per 100 s (20 games, 95% CI)")
    axes[1].legend(fontsize=8, loc="lower right")
    fig.suptitle("drone2d: the paper's agents")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--agents",
        nargs="*",
        choices=AGENTS,
        default=None,
        help="agents to train (default: all, or none when --runs is given)",
    )
    ap.add_argument("--frames", type=int, default=600_000, help="total_frames of every trained agent")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--set",
        nargs="+",
        action="extend",
        default=[],
        metavar="AGENT:KEY=VALUE",
        help="an extra override of one agent's training, e.g. drone2d_ppo:total_frames=4000000",
    )
    ap.add_argument(
        "--runs",
        nargs="+",
        action="extend",
        default=[],
        metavar="NAME=RUN_DIR",
        help="existing run folders to read instead of training",
    )
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results")
    ap.add_argument("--runs-dir", type=Path, default=REPO / "outputs" / "drone2d_agents")
    args = ap.parse_args(argv)
    agents = args.agents if args.agents is not None else ([] if args.runs else list(AGENTS))
    sets = parse_sets(args.set)
    given: dict[str, Path] = {}
    for item in args.runs:
        name, eq, path = item.partition("=")
        if not eq or not name or not path:
            raise SystemExit(f"--runs {item}: expected NAME=RUN_DIR")
        given[name] = Path(path)
    if set(given) & set(agents) or len(given) != len(args.runs):
        raise SystemExit("every run needs its own name (--runs names repeat, or name an agent being trained)")
    argv_used = sys.argv[1:] if argv is None else list(argv)
    results = {
        "machine": machine_info(),
        "settings": {
            "agents": agents,
            "frames": args.frames,
            "seed": args.seed,
            "sets": sets,
            "runs": {k: str(v) for k, v in given.items()},
            "runs_dir": str(args.runs_dir),
            "command": " ".join(["python -m benchmarks.drone2d_agents", *argv_used]),
        },
        "paper_score": PAPER_SCORE,
        "pid_score": PID_SCORE,
        "agents": {},
    }
    for agent in agents:
        ran = train(agent, args.frames, args.seed, args.runs_dir, sets.get(agent, {}))
        results["agents"][agent] = {
            **read_run(agent, ran["run_dir"]),
            "source": ran["source"],
            "launched": ran["launched"],
            "wall_s": ran["wall_s"],
        }
    for name, path in given.items():
        results["agents"][name] = {**read_run(name, path), "source": "collected", "launched": None, "wall_s": None}
    results["d_comparison"] = d_comparisons(results["agents"])
    results["loadavg_end"] = list(os.getloadavg())
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "drone2d_agents.json").write_text(json.dumps(results, indent=2))
    md = table(results)
    (args.out / "drone2d_agents.md").write_text(md)
    plot(results, args.out / "drone2d_agents.png")
    print(md)
    return results


if __name__ == "__main__":
    main()
