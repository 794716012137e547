"""Learning cost: frames and wall-clock to reach each paper's headline result on this machine, per task and algorithm.

    python -m benchmarks.learning_cost [--drone2d-run DIR ...] [--results benchmarks/results] [--out benchmarks/results]

Nothing is trained or rerun: the rows are assembled from the learning studies' JSON already in
``--results``, each row naming its source file, the command that reruns that source and the source's
own machine and date fields where it has them:

- drone2d, SAC with d = 0.003 (the paper's 66 balloons per 100-s game): ``drone2d_vs_sb3.json``, each
  agent's first periodic evaluation at or above 66, its best and its last. ``--drone2d-run DIR ...`` adds
  a row per training run folder (SAC or DQN) (its metrics.csv evaluations, config.yaml and run.json), read once here
  and stored
  in the JSON, so the table can be rendered again without the run folder;
- social_nav, PPO (the paper's 0.70 success): ``social_nav_vs_sb3.json`` where it exists, else a row
  saying it is not measured yet;
- target_follow, DDPG (the paper's 0.758 success after fine-tuning): ``target_follow_transfer_pretrain40k``
  and ``..._pretrain100k.json``, the per-seed wall-clock to their stricter 0.95;
- maze, BC + DAgger (the paper reports no rate): ``maze_student.json``, the DAgger runs' training frames
  and wall time and their exit rate on unseen mazes;
- kuka_grasp, each variant (the paper's 50% stop): ``kuka_agents.json``.

Writes ``learning_cost.json`` (the rows) and ``learning_cost.md`` (the table) to ``--out``.
benchmarks/readme_results.py renders the README's block from the JSON alone with :func:`table`.
"""

from __future__ import annotations

import argparse
import csv
import datetime as _dt
import json
import sys
from pathlib import Path

from benchmarks.harness import KUKA_PAPER

REPO = Path(__file__).resolve().parents[1]

RESULTS = REPO / "benchmarks" / "results"
STEM = "learning_cost"

# the papers' headline results (docs/papers/*.md)
DRONE2D_PAPER = {"headline": "66 balloons per 100-s game (SAC_2, d = 0.003, 5M steps)", "value": 66.0}
SOCIAL_NAV_PAPER = {"headline": "0.70 success on 20 test episodes (plain PPO, 3 people)", "value": 0.70}
TARGET_FOLLOW_PAPER = {
    "headline": "0.758 success (758 of 1000 test episodes) on the physics robot after fine-tuning",
    "value": 0.758,
}
MAZE_PAPER = {
    "headline": "no rate: its student exited its training maze (in 256 s) and one unfamiliar maze",
    "value": None,
}
KUKA_STOP = 0.5  # the paper's early stop: mean reward 0.5 over the last 100 episodes (50% success)
SOCIAL_NAV_COMMAND = "python -m benchmarks.social_nav_vs_sb3 --minutes 5"
DRONE2D_EVAL = "eval/balloons_per_100s"

VS_SB3_AGENTS = {"ours": "ours", "sb3_default": "SB3 at its defaults", "sb3_oursettings": "SB3 at our settings"}
TRANSFER_PATHS = (
    ("transfer", "kinematic pre-training + fine-tuning on wheels", "transfer_time_to_target_s"),
    ("scratch", "on wheels from scratch", "scratch_time_to_target_s"),
)
KUKA_NAMES = {
    "kuka_dqn": "DQN",
    "kuka_ppo": "PPO",
    "kuka_ppov1": "PPOv1",
    "kuka_ppov2": "PPOv2",
    "kuka_ppov3": "PPOv3",
    "kuka_ppov4": "PPOv4",
    "kuka_ppo_keypoints": "PPO, spatial-softmax keypoints",
}
HEADER = [
    "task",
    "algorithm",
    "ours",
    "paper's headline",
    "threshold used",
    "reached",
    "frames to it",
    "wall-clock to it",
    "best",
    "source",
]


class LearningCostError(Exception):
    """A source the table cannot be assembled from (a malformed run folder or JSON)."""


# ---- rows ------------------------------------------------------------------------------


def make_row(
    task: str,
    algorithm: str,
    agent: str,
    paper: dict,
    threshold: float | None,
    threshold_text: str,
    reached: bool | None,
    frames_to: int | None,
    seconds_to: float | None,
    best: dict | None,
    source: str,
    command: str | None,
    measured: dict | None,
    **extra,
) -> dict:
    """One row of the table. ``reached`` None: not measured (or no threshold to reach); ``best``:
    ``{"value", "ci95", "text"}``, the best result the source measured, ``text`` how it reads in the table."""
    return {
        "task": task,
        "algorithm": algorithm,
        "agent": agent,
        "paper": paper,
        "threshold": threshold,
        "threshold_text": threshold_text,
        "reached": reached,
        "frames_to": frames_to,
        "seconds_to": seconds_to,
        "best": best,
        "source": source,
        "command": command,
        "measured": measured or {},
        **extra,
    }


def source_name(path: Path) -> str:
    """A path as the rows record it: relative to the repository where it lies inside it."""
    path = Path(path).resolve()
    try:
        return path.relative_to(REPO).as_posix()
    except ValueError:
        return path.as_posix()


def load(results: Path, stem: str) -> dict | None:
    path = Path(results) / f"{stem}.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise LearningCostError(f"{path}: not JSON ({err})") from None


def scored(value: float, ci95: float | None, digits: int) -> str:
    return f"{value:.{digits}f}" + ("" if ci95 is None else f" +- {ci95:.{digits}f}")


def machine_fields(d: dict) -> dict:
    """What a source JSON records about where and when it was measured."""
    fields = {key: d[key] for key in ("machine", "torch", "date") if key in d}
    machine = fields.get("machine")
    if isinstance(machine, dict):  # benchmarks.harness.machine_info: keep the identifying part
        fields["machine"] = {
            k: machine[k] for k in ("date", "cpu_model", "cpus_usable", "platform", "versions") if k in machine
        }
    return fields


# drone2d and social_nav: ours vs SB3 under one wall-clock budget (benchmarks/vs_sb3_common.py)


def vs_sb3_keys(summary: dict) -> tuple[str, str | None]:
    """The summary's target tag (``wall_s_to_<tag>``) and the score's name in its curve points."""
    tag = next(k[len("wall_s_to_") :] for k in summary if k.startswith("wall_s_to_"))
    point = summary.get("best") or summary.get("final") or {}
    score = next((k for k in point if k not in ("wall_s", "frames", "ci95")), None)
    return tag, score


def vs_sb3_rows(
    d: dict,
    task: str,
    algorithm: str,
    paper: dict,
    threshold_text: str,
    digits: int,
    source: str,
    algorithms: dict[str, str] | None = None,
) -> list[dict]:
    """A row per agent of one ours-vs-SB3 JSON; ``algorithms`` names an agent's algorithm where it is
    not ``algorithm``."""
    rows = []
    for name, agent in d["agents"].items():
        s = agent["summary"]
        tag, score = vs_sb3_keys(s)
        best, last = s.get("best"), s.get("final")
        settings = agent.get("settings") or {}
        n_envs = settings.get("n_envs")
        label = VS_SB3_AGENTS.get(name, name)
        label += "" if n_envs is None else f", {n_envs} env{'' if n_envs == 1 else 's'}"
        label += f"; {'up to ' if '--stop-at-target' in d['command'] else ''}{d['minutes']:g}-min budget"
        if d.get("parallel", 1) > 1:
            label += f", {d['parallel']} agents at a time (a core each)"
        best_cell = None
        if best is not None:
            text = (
                f"{scored(best[score], best['ci95'], digits)} at {best['frames']:,} frames, "
                f"{best['wall_s']:.0f} s; last {last[score]:.{digits}f}"
            )
            best_cell = {
                "value": best[score],
                "ci95": best["ci95"],
                "frames": best["frames"],
                "seconds": best["wall_s"],
                "text": text,
            }
        rows.append(
            make_row(
                task,
                (algorithms or {}).get(name, algorithm),
                label,
                paper,
                d["target"],
                threshold_text,
                s[f"wall_s_to_{tag}"] is not None,
                s[f"frames_to_{tag}"],
                s[f"wall_s_to_{tag}"],
                best_cell,
                source,
                d.get("command"),
                machine_fields(d),
                last=None
                if last is None
                else {"value": last[score], "ci95": last["ci95"], "frames": last["frames"], "seconds": last["wall_s"]},
                spent={"frames": s.get("frames_total"), "seconds": s.get("wall_s_total")},
                error=agent.get("error"),
            )
        )
    return rows


DRONE2D_DQN_ALGORITHMS = {
    "ours": "DQN, grid5 actions",
    "sb3_oursettings": "DQN, grid5 actions",
    "sb3_sac_oursettings": "SAC, d = 0.003",
}


def drone2d_rows(results: Path) -> list[dict]:
    d = load(results, "drone2d_vs_sb3")
    source = source_name(Path(results) / "drone2d_vs_sb3.json")
    if d is None:
        return [
            missing_row(
                "drone2d",
                "SAC, d = 0.003",
                DRONE2D_PAPER,
                66.0,
                "66 balloons per 100-s game",
                source,
                "python -m benchmarks.drone2d_vs_sb3 --minutes 6",
            )
        ]
    rows = vs_sb3_rows(
        d,
        "drone2d",
        "SAC, d = 0.003",
        DRONE2D_PAPER,
        f"{d['target']:g} balloons per 100-s game ({d['eval']})",
        1,
        source,
    )
    # the runs to the target (--stop-at-target) and our DQN against SB3's, where they have been run
    for stem, algorithm, algorithms in (
        ("drone2d_vs_sb3_to66", "SAC, d = 0.003", None),
        ("drone2d_vs_sb3_dqn", "DQN, grid5 actions", DRONE2D_DQN_ALGORITHMS),
    ):
        more = load(results, stem)
        if more is not None:
            rows += vs_sb3_rows(
                more,
                "drone2d",
                algorithm,
                DRONE2D_PAPER,
                f"{more['target']:g} balloons per 100-s game ({more['eval']})",
                1,
                source_name(Path(results) / f"{stem}.json"),
                algorithms,
            )
    return rows


def social_nav_rows(results: Path) -> list[dict]:
    d = load(results, "social_nav_vs_sb3")
    source = source_name(Path(results) / "social_nav_vs_sb3.json")
    if d is None:
        return [
            missing_row(
                "social_nav",
                "PPO",
                SOCIAL_NAV_PAPER,
                SOCIAL_NAV_PAPER["value"],
                f"{SOCIAL_NAV_PAPER['value']:.2f} success",
                source,
                SOCIAL_NAV_COMMAND,
            )
        ]
    return vs_sb3_rows(d, "social_nav", "PPO", SOCIAL_NAV_PAPER, f"{d['target']:.2f} success ({d['eval']})", 2, source)


def missing_row(
    task: str, algorithm: str, paper: dict, threshold: float | None, threshold_text: str, source: str, command: str
) -> dict:
    """The row of a study whose JSON is not in the results folder (yet)."""
    return make_row(
        task,
        algorithm,
        "-",
        paper,
        threshold,
        threshold_text,
        None,
        None,
        None,
        None,
        source,
        command,
        None,
        not_measured=f"not measured yet ({command})",
        source_missing=not (REPO / source).is_file(),
    )


# drone2d: one long training run's folder


def read_run_meta(run: Path) -> tuple[dict, list[dict]]:
    """The run's config.yaml (as a dict; {} if absent) and run.json's segments (one per start or resume)."""
    config = {}
    if (run / "config.yaml").is_file():
        import yaml

        config = yaml.safe_load((run / "config.yaml").read_text()) or {}
    segments: list[dict] = []
    if (run / "run.json").is_file():
        meta = json.loads((run / "run.json").read_text())
        segments = meta if isinstance(meta, list) else [meta]
    return config, segments


def eval_point(row: dict, metrics: Path) -> dict:
    ci = row.get(DRONE2D_EVAL + "_ci95")
    try:
        return {
            "frames": int(float(row["frames"])),
            "seconds": float(row["time/elapsed_s"]),
            "value": float(row[DRONE2D_EVAL]),
            "ci95": float(ci) if ci not in (None, "") else None,
        }
    except (KeyError, TypeError, ValueError):
        raise LearningCostError(
            f"{metrics}: an evaluation row without numeric frames, time/elapsed_s and {DRONE2D_EVAL}: {row}"
        ) from None


def read_drone2d_run(run: Path, target: float) -> dict:
    """What the table needs from a training run folder: its first evaluation at or above ``target``
    (None if none), its best and last evaluations, the frames and seconds it had run, and its command."""
    run = Path(run)
    metrics = run / "metrics.csv"
    if not metrics.is_file():
        raise LearningCostError(f"--drone2d-run {run}: no metrics.csv")
    with open(metrics, newline="") as f:
        rows = list(csv.DictReader(f))
    evals = [eval_point(r, metrics) for r in rows if r.get(DRONE2D_EVAL) not in (None, "")]
    if not evals:
        raise LearningCostError(f"--drone2d-run {run}: metrics.csv has no {DRONE2D_EVAL} rows")
    config, segments = read_run_meta(run)
    env, eval_cfg = config.get("env") or {}, config.get("eval") or {}
    if env.get("name") not in (None, "drone2d"):
        raise LearningCostError(f"--drone2d-run {run}: a {env['name']} run, not drone2d")
    mtime = _dt.datetime.fromtimestamp(metrics.stat().st_mtime, _dt.timezone.utc)
    return {
        "dir": source_name(run),
        "first_at_target": next((p for p in evals if p["value"] >= target), None),
        "best": max(evals, key=lambda p: p["value"]),  # the first of equal bests
        "last": evals[-1],
        "evals": len(evals),
        "frames_run": int(float(rows[-1]["frames"])),
        "seconds_run": float(rows[-1]["time/elapsed_s"]),
        "total_frames": config.get("total_frames"),
        "algo": (config.get("algo") or {}).get("name"),
        "differential": env.get("differential"),
        "discrete_set": env.get("discrete_set") if (config.get("algo") or {}).get("name") == "dqn" else None,
        "num_envs": env.get("num_envs"),
        "eval_episodes": eval_cfg.get("episodes"),
        "eval_seed": eval_cfg.get("seed"),
        "commands": [s.get("command") for s in segments],
        "commits": [s.get("commit") for s in segments],
        "started": segments[0].get("started") if segments else None,
        "metrics_modified": mtime.isoformat(timespec="seconds"),
    }


def drone2d_run_row(run: dict, target: float = DRONE2D_PAPER["value"]) -> dict:
    first, best, last = run["first_at_target"], run["best"], run["last"]
    algo = (run["algo"] or "?").upper()
    if run.get("discrete_set"):  # a DQN's actions: the paper's 5 or the 5 x 5 grid of the continuous formula
        algorithm = f"{algo}, {run['discrete_set']} actions"
    else:
        algorithm = algo + ("" if run["differential"] is None else f", d = {run['differential']:g}")
    agent = "ours, one long run"
    if run["num_envs"]:
        agent += f", {run['num_envs']} batched envs"
    if run["total_frames"] and run["frames_run"] > 1.01 * run["total_frames"]:  # resumed with a larger total_frames=
        agent += (
            f"; {run['frames_run']:,} frames when read (resumed past its first total_frames, {run['total_frames']:,})"
        )
    elif run["total_frames"]:
        agent += f"; {run['frames_run']:,} of {run['total_frames']:,} frames when read"
    episodes = run["eval_episodes"]
    threshold_text = f"{target:g} balloons per 100-s game" + (
        "" if episodes is None else f" ({episodes} games, seed {run['eval_seed']}, deterministic policy)"
    )
    text = (
        f"{scored(best['value'], best['ci95'], 1)} at {best['frames']:,} frames, {best['seconds']:.0f} s; "
        f"last {last['value']:.1f}"
    )
    return make_row(
        "drone2d",
        algorithm,
        agent,
        DRONE2D_PAPER,
        target,
        threshold_text,
        first is not None,
        None if first is None else first["frames"],
        None if first is None else first["seconds"],
        {
            "value": best["value"],
            "ci95": best["ci95"],
            "frames": best["frames"],
            "seconds": best["seconds"],
            "text": text,
        },
        run["dir"] + "/metrics.csv",
        run["commands"][0] if run["commands"] else None,
        {"started": run["started"], "metrics_modified": run["metrics_modified"], "commits": run["commits"]},
        last=last,
        spent={"frames": run["frames_run"], "seconds": run["seconds_run"]},
        run=run,
    )


# target_follow: kinematic pre-training + fine-tuning against training on wheels from scratch


def seconds_list(values: list) -> str:
    return ", ".join("-" if v is None else f"{v:.0f}" for v in values)


def target_follow_rows(results: Path) -> list[dict]:
    rows = []
    for stem in ("target_follow_transfer_pretrain40k", "target_follow_transfer_pretrain100k"):
        d = load(results, stem)
        if d is None:
            continue
        cfg, seeds = d["config"], d["seeds"]
        scratch_frames = cfg.get("scratch_frames") or cfg["pretrain_frames"] + cfg["finetune_frames"]
        # the 40k study scores its pre-training on wheels too; the earlier 100k one did not
        wheels_in_pretraining = all("reached_in_pretraining" in e for e in seeds.values())
        for path, what, key in TRANSFER_PATHS:
            times = [e[key] for e in seeds.values()]
            reached = [t for t in times if t is not None]
            if path == "transfer":
                agent = (
                    f"{what}: {cfg['pretrain_frames'] // 1000}k + {cfg['finetune_frames'] // 1000}k frames, "
                    f"seeds {', '.join(map(str, seeds))}"
                )
                success = [e["finetuned"] for e in seeds.values()]
            else:
                agent = f"{what}: {scratch_frames // 1000}k frames, seeds {', '.join(map(str, seeds))}"
                success = [e["scratch"] for e in seeds.values()]
            mean_success = sum(s[0] for s in success) / len(success)
            worst_ci = max(s[1] for s in success)
            best = {
                "value": mean_success,
                "ci95": worst_ci,
                "per_seed": success,
                "text": f"{scored(mean_success, worst_ci, 3)} ({cfg['episodes']} test episodes on wheels, "
                f"mean of {len(success)} seeds)",
            }
            note = (
                None
                if path != "transfer"
                else (
                    "the pre-training's own evaluations ran on wheels: its time to the target where it got there, "
                    "else the whole pre-training plus the fine-tuning's time"
                    if wheels_in_pretraining
                    else "its pre-training was not scored on wheels: the whole pre-training plus the fine-tuning's time"
                )
            )
            rows.append(
                make_row(
                    "target_follow",
                    "DDPG",
                    agent,
                    TARGET_FOLLOW_PAPER,
                    cfg["target"],
                    f"{cfg['target']:.2f} success on wheels (stricter than the paper's "
                    f"{TARGET_FOLLOW_PAPER['value']:.3f})",
                    len(reached) == len(times),
                    None,
                    sum(reached) / len(reached) if reached else None,
                    best,
                    source_name(Path(results) / f"{stem}.json"),
                    transfer_command(cfg),
                    machine_fields(d),
                    seconds_to_per_seed=times,
                    seeds_reached=len(reached),
                    seeds=len(times),
                    frames_to_note="not recorded in the source",
                    note=note,
                )
            )
    return rows


def transfer_command(cfg: dict) -> str:
    parts = ["python -m benchmarks.target_follow_transfer"]
    for name in ("seeds", "pretrain_frames", "finetune_frames", "scratch_frames", "episodes", "target"):
        value = cfg.get(name)
        if value is not None:
            parts.append(
                f"--{name.replace('_', '-')} " + (" ".join(map(str, value)) if isinstance(value, list) else str(value))
            )
    return " ".join(parts)


# maze: behaviour cloning + DAgger


def maze_rows(results: Path) -> list[dict]:
    d = load(results, "maze_student")
    source = source_name(Path(results) / "maze_student.json")
    runs = [] if d is None else [r for r in d["runs"] if r["method"] == "dagger"]
    if not runs:
        return [
            missing_row(
                "maze",
                "BC + DAgger",
                MAZE_PAPER,
                None,
                "none (the paper reports no rate)",
                source,
                "python -m benchmarks.maze_student --seeds 0 1 2 --paper-seeds 0",
            )
        ]
    sizes = list(runs[0]["solo"])
    per_size = {size: [r["solo"][size]["success"] for r in runs] for size in sizes}
    mazes = {size: sum(r["solo"][size]["episodes"] for r in runs) for size in sizes}
    exits = {size: sum(r["solo"][size]["success"] * r["solo"][size]["episodes"] for r in runs) for size in sizes}
    pooled = sum(exits.values()) / sum(mazes.values())
    text = "; ".join(f"{size}: exits {', '.join(f'{v:.2f}' for v in per_size[size])}" for size in sizes)
    walls = [r["train_wall_s"] for r in runs]
    frames = sorted({r["frames"] for r in runs})
    seeds = [r["seed"] for r in runs]
    papers = sorted({r["seed"] for r in d["runs"] if r["method"] == "paper"})
    command = (
        f"python -m benchmarks.maze_student --seeds {' '.join(map(str, sorted(set(seeds))))}"
        + (f" --paper-seeds {' '.join(map(str, papers))}" if papers else "")
        + f" --episodes {d['episodes']}"
    )
    return [
        make_row(
            "maze",
            "BC + DAgger",
            f"ours, seeds {', '.join(map(str, seeds))}",
            MAZE_PAPER,
            None,
            f"none (the paper reports no rate); reached: exits unseen mazes of every size ({d['episodes']} per "
            "size and seed)",
            all(exits.values()),
            frames[0] if len(frames) == 1 else None,
            sum(walls) / len(walls),
            {
                "value": pooled,
                "ci95": None,
                "per_size": per_size,
                "text": f"{pooled:.3f} of {sum(mazes.values())} unseen mazes ({text})",
            },
            source,
            command,
            machine_fields(d),
            seconds_to_per_seed=walls,
            frames_per_seed=[r["frames"] for r in runs],
            note="the whole training's frames and wall time: the exit rate is measured only after it",
        )
    ]


# kuka_grasp: every variant's time to 50% rolling training success


def kuka_rows(results: Path) -> list[dict]:
    d = load(results, "kuka_agents")
    source = source_name(Path(results) / "kuka_agents.json")
    runs = [] if d is None else d["runs"]
    order = list(KUKA_NAMES)
    rows = []
    for r in sorted(runs, key=lambda r: order.index(r["variant"]) if r["variant"] in order else len(order)):
        rows.append(
            make_row(
                "kuka_grasp",
                KUKA_NAMES.get(r["variant"], r["variant"]),
                f"`experiment={r['variant']}`, seed {r['seed']}",
                kuka_paper(r["variant"]),
                KUKA_STOP,
                "0.5 rolling success (last 100 training episodes), the paper's stop",
                r["time_to_50_s"] is not None,
                r["frames_to_50"],
                r["time_to_50_s"],
                {
                    "value": r["success"],
                    "ci95": r["success_ci95"],
                    "text": f"{scored(r['success'], r['success_ci95'], 3)} ({d['episodes']} test-object episodes after "
                    f"{r['train_wall_s'] / 60:.1f} min)",
                },
                source,
                kuka_command(d),
                machine_fields(d),
                spent={"frames": None, "seconds": r["train_wall_s"]},
                train_command=r.get("command"),
            )
        )
    for variant in KUKA_PAPER:  # a variant the paper has and the source does not
        if not any(r["variant"] == variant for r in runs):
            rows.append(
                make_row(
                    "kuka_grasp",
                    KUKA_NAMES.get(variant, variant),
                    f"`experiment={variant}`",
                    kuka_paper(variant),
                    KUKA_STOP,
                    "0.5 rolling success (last 100 training episodes), the paper's stop",
                    None,
                    None,
                    None,
                    None,
                    source,
                    None if d is None else kuka_command(d),
                    None if d is None else machine_fields(d),
                    not_measured=f"no run in {Path(source).name}",
                )
            )
    return rows


def kuka_paper(variant: str) -> dict:
    success, time = KUKA_PAPER.get(variant, (None, None))
    headline = "-" if success is None else f"{success:.3f} success at its 50% stop after {time} (20-thread workstation)"
    return {"headline": headline, "value": success, "time": time}


def kuka_command(d: dict) -> str:
    return (
        f"python -m benchmarks.kuka_agents --variants {' '.join(r['variant'] for r in d['runs'])} "
        f"--seed {' '.join(sorted({str(r['seed']) for r in d['runs']}))} --episodes {d['episodes']}"
    )


# ---- the table -------------------------------------------------------------------------


def stored_runs(previous: dict | None) -> list[dict]:
    """The run-folder reads a previous learning_cost.json stored (its ``--drone2d-run`` rows)."""
    return [r["run"] for r in (previous or {}).get("rows", []) if "run" in r]


def build(results: Path = RESULTS, drone2d_runs: list[Path] | None = None, kept_runs: list[dict] | None = None) -> dict:
    """Every row, from the JSON in ``results``, the run folders if given, and ``kept_runs``: run reads
    stored by an earlier build (their folders need not exist any more)."""
    drone2d_runs = drone2d_runs or []
    runs = [*(kept_runs or []), *(read_drone2d_run(run, DRONE2D_PAPER["value"]) for run in drone2d_runs)]
    drone2d = drone2d_rows(results) + [drone2d_run_row(run) for run in runs]
    rows = [*drone2d, *social_nav_rows(results), *target_follow_rows(results), *maze_rows(results), *kuka_rows(results)]
    command = "python -m benchmarks.learning_cost"
    if kept_runs:
        command += " --keep-stored-runs"
    if drone2d_runs:
        command += " --drone2d-run " + " ".join(source_name(run) for run in drone2d_runs)
    if Path(results).resolve() != RESULTS.resolve():
        command += f" --results {source_name(results)}"
    return {"command": command, "rows": rows}


def frames_cell(row: dict) -> str:
    if row["frames_to"] is not None:
        return f"{row['frames_to']:,}"
    return "not recorded" if row.get("frames_to_note") and row["reached"] else "-"


def duration(seconds: float) -> str:
    return f"{seconds:.0f} s" + (f" ({seconds / 60:.1f} min)" if seconds >= 120 else "")


def seconds_cell(row: dict) -> str:
    s, per_seed = row["seconds_to"], row.get("seconds_to_per_seed")
    if s is None:
        return "-"
    if per_seed and len(per_seed) > 1:
        return f"mean {duration(s)}; per seed {seconds_list(per_seed)} s"
    return duration(s)


def reached_cell(row: dict) -> str:
    if row.get("not_measured"):
        return row["not_measured"]
    if row["reached"] is None:
        return "-"
    text = "yes" if row["reached"] else "no"
    if "seeds" in row:
        text += f", {row['seeds_reached']} of {row['seeds']} seeds"
    if row.get("error"):
        return text + " (the run failed: see the source)"
    spent = row.get("spent") or {}
    done = [
        f"{spent['frames']:,} frames" if spent.get("frames") is not None else None,
        duration(spent["seconds"]) if spent.get("seconds") is not None else None,
    ]
    if not row["reached"] and any(done):
        text += ", in " + ", ".join(x for x in done if x)
    return text


def cells(row: dict) -> list[str]:
    return [
        row["task"],
        row["algorithm"],
        row["agent"],
        row["paper"]["headline"],
        row["threshold_text"],
        reached_cell(row),
        frames_cell(row),
        seconds_cell(row),
        "-" if row["best"] is None else row["best"]["text"],
        source_label(row),
    ]


def source_label(row: dict) -> str:
    """The source's file name; a training run's folder name with it."""
    if "run" in row:
        return f"`{Path(row['run']['dir']).name}/metrics.csv`"
    return f"`{Path(row['source']).name}`" + (" (not written yet)" if row.get("source_missing") else "")


def table(doc: dict) -> list[str]:
    """The markdown table of a learning_cost.json document (also rendered into the README)."""
    align = "llllllrlll"
    rule = ["---:" if a == "r" else "---" for a in align]
    return ["| " + " | ".join(r) + " |" for r in (HEADER, rule, *(cells(row) for row in doc["rows"]))]


HOW = (
    "assembled by benchmarks/learning_cost.py from the learning studies' JSON in benchmarks/results/ "
    "(nothing rerun; each row's source, its rerun command and its machine fields are in learning_cost.json); "
    "frames and wall-clock to a threshold are those of the first periodic evaluation (drone2d, social_nav, "
    "target_follow) or rolling training success (kuka_grasp) at or above it, wall-clock counting what each "
    "source counts; maze: the whole training's cost, its exit rate measured after it"
)


def how(doc: dict) -> str:
    """One sentence (no final period) on how the table was assembled."""
    runs = [r["run"]["dir"] for r in doc["rows"] if "run" in r]
    return HOW + "".join(f"; the long drone2d run: {d}/metrics.csv, read once and stored" for d in runs)


def markdown(doc: dict) -> str:
    title = "# Learning cost: frames and wall-clock to each paper's headline result on this machine"
    sentence = how(doc)
    return "\n".join(
        [title, "", *table(doc), "", sentence[0].upper() + sentence[1:] + ".", "", f"Command: `{doc['command']}`", ""]
    )


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--drone2d-run",
        type=Path,
        nargs="+",
        default=None,
        help="drone2d training run folders (metrics.csv, config.yaml, run.json), a row each",
    )
    ap.add_argument(
        "--keep-stored-runs",
        action="store_true",
        help="keep the --drone2d-run rows the existing learning_cost.json in --out stored",
    )
    ap.add_argument("--results", type=Path, default=RESULTS, help="where the learning studies' JSON is")
    ap.add_argument("--out", type=Path, default=RESULTS, help="folder for learning_cost.{json,md}")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        kept = stored_runs(load(args.out, STEM)) if args.keep_stored_runs else None
        doc = build(args.results, args.drone2d_run, kept)
    except LearningCostError as err:
        print(f"learning_cost: {err}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"{STEM}.json").write_text(json.dumps(doc, indent=2) + "\n")
    text = markdown(doc)
    (args.out / f"{STEM}.md").write_text(text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
