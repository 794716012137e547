"""A sweep's runs in one table: per config group, the mean over seeds and its 95% interval.

    python launch/sweep_summary.py <multirun dir | run folders ...> [--metric eval/return]

Runs are the folders holding config.yaml and metrics.csv, found anywhere under the given paths.  A run's
value is its final evaluation (the last row of metrics.csv).  Runs are grouped by the config keys that
differ between them, seeds and folders aside; the interval is Student's t over the group's seeds.
Writes sweep_summary.json, .csv and .png (final values per group, and learning curves) to ``--out``.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from torchrl_nav.logging.metrics import flatten_config

# keys that differ between the runs of one config without being a choice of it
NOT_A_CHOICE = ("seed", "run_dir", "resume", "init_from", "progress")
# two-sided 95% Student t quantiles for 1..30 degrees of freedom
T95 = (
    12.706,
    4.303,
    3.182,
    2.776,
    2.571,
    2.447,
    2.365,
    2.306,
    2.262,
    2.228,
    2.201,
    2.179,
    2.160,
    2.145,
    2.131,
    2.120,
    2.110,
    2.101,
    2.093,
    2.086,
    2.080,
    2.074,
    2.069,
    2.064,
    2.060,
    2.056,
    2.052,
    2.048,
    2.045,
    2.042,
)


class SweepError(ValueError):
    """Nothing to summarise; the message is one sentence."""


@dataclass
class Run:
    path: Path
    config: dict  # flattened: "algo.lr" -> value
    rows: list[dict]  # metrics.csv as floats

    @property
    def final(self) -> dict:
        return self.rows[-1] if self.rows else {}


@dataclass
class Group:
    label: str
    choices: dict
    runs: list[Run] = field(default_factory=list)


def t95(n: int) -> float:
    """The 95% two-sided t quantile for n samples (n - 1 degrees of freedom)."""
    df = n - 1
    if df < 1:
        return math.nan
    if df <= len(T95):
        return T95[df - 1]
    z = 1.959964  # Cornish-Fisher expansion beyond the table (error < 1e-3)
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)


def mean_interval(values) -> tuple[float, float]:
    """Mean and the half-width of its 95% t interval (NaN half-width for a single value)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], np.float64)
    if v.size == 0:
        return math.nan, math.nan
    half = t95(v.size) * v.std(ddof=1) / math.sqrt(v.size) if v.size > 1 else math.nan
    return float(v.mean()), float(half)


def find_runs(paths) -> list[Path]:
    found: set[Path] = set()
    for p in map(Path, paths):
        if not p.exists():
            raise SweepError(f"{p} does not exist")
        candidates = [p] if (p / "metrics.csv").is_file() else [m.parent for m in p.rglob("metrics.csv")]
        found |= {c.resolve() for c in candidates if (c / "config.yaml").is_file()}
    return sorted(found)


def load_run(path: Path) -> Run:
    config = flatten_config(yaml.safe_load((path / "config.yaml").read_text()) or {})
    with open(path / "metrics.csv", newline="") as f:
        rows = [{k: float(v) for k, v in r.items() if v not in ("", None)} for r in csv.DictReader(f)]
    return Run(path, config, rows)


def _value_text(v) -> str:
    return json.dumps(v) if isinstance(v, (list, dict)) else str(v)


def choice_keys(runs: list[Run]) -> list[str]:
    """The config keys that differ between runs, seeds and folders aside, less those a varying group name
    explains (algo=sac,dqn changes every algo.* key: the label says algo.name)."""
    keys = sorted({k for r in runs for k in r.config})
    varying = [
        k for k in keys if k.split(".")[0] not in NOT_A_CHOICE and len({_value_text(r.config.get(k)) for r in runs}) > 1
    ]
    names = [k for k in varying if k.endswith(".name")]

    def explained(key: str) -> bool:
        for name in names:
            if key != name and key.startswith(name[:-4]):
                by_name: dict[str, set] = {}
                for r in runs:
                    by_name.setdefault(_value_text(r.config.get(name)), set()).add(_value_text(r.config.get(key)))
                if all(len(v) == 1 for v in by_name.values()):
                    return True
        return False

    return [k for k in varying if not explained(k)]


def group_runs(runs: list[Run]) -> list[Group]:
    """Groups of runs that share every config choice (seed, folders aside)."""
    varying = choice_keys(runs)
    groups: dict[tuple, Group] = {}
    for run in runs:
        choice = tuple(_value_text(run.config.get(k)) for k in varying)
        if choice not in groups:
            label = ", ".join(f"{k}={v}" for k, v in zip(varying, choice, strict=True)) or "all runs"
            groups[choice] = Group(label, {k: run.config.get(k) for k in varying})
        groups[choice].runs.append(run)
    return list(groups.values())


def optuna_best(paths) -> dict | None:
    """The Optuna sweeper's optimization_results.yaml, if one of the paths holds one."""
    for p in map(Path, paths):
        for f in [p / "optimization_results.yaml"] if p.is_dir() else []:
            if f.is_file():
                return yaml.safe_load(f.read_text())
    return None


def summarize(paths, metric: str = "eval/return") -> dict:
    runs = [load_run(p) for p in find_runs(paths)]
    if not runs:
        raise SweepError(
            f"no runs (folders with config.yaml and metrics.csv) under {', '.join(map(str, paths))}; "
            "a multirun without a run_dir override keeps its runs in the multirun folder; otherwise "
            "pass the run folders themselves"
        )
    if not any(metric in r.final for r in runs):
        have = sorted({k for r in runs for k in r.final if k.startswith("eval/")})
        raise SweepError(f"no run has a final {metric}; choose --metric from {', '.join(have) or 'none'}")
    groups = []
    for g in group_runs(runs):
        values = [r.final.get(metric, math.nan) for r in g.runs]
        mean, half = mean_interval(values)
        groups.append(
            {
                "label": g.label,
                "choices": g.choices,
                "n": len(g.runs),
                "mean": mean,
                "ci95": half,
                "low": mean - half,
                "high": mean + half,
                "values": values,
                "seeds": [r.config.get("seed") for r in g.runs],
                "runs": [str(r.path) for r in g.runs],
                "curve": _mean_curve(g.runs, metric),
            }
        )
    groups.sort(key=lambda g: -g["mean"] if math.isfinite(g["mean"]) else math.inf)
    return {"metric": metric, "runs": len(runs), "groups": groups, "optuna": optuna_best(paths)}


def _mean_curve(runs: list[Run], metric: str) -> dict:
    """The metric over frames, averaged over the runs at the frame counts they all have."""
    curves = [{r["frames"]: r[metric] for r in run.rows if metric in r and "frames" in r} for run in runs]
    common = sorted(set.intersection(*(set(c) for c in curves))) if curves else []
    return {"frames": common, "mean": [float(np.mean([c[f] for c in curves])) for f in common]}


def format_table(summary: dict) -> str:
    m = summary["metric"]
    lines = [f"| group | seeds | {m} mean | 95% interval |", "|---|---|---|---|"]
    for g in summary["groups"]:
        ci = f"[{g['low']:.2f}, {g['high']:.2f}]" if math.isfinite(g["ci95"]) else "n/a (1 run)"
        lines.append(f"| {g['label']} | {g['n']} | {g['mean']:.2f} | {ci} |")
    best = summary.get("optuna")
    if best:
        lines += ["", f"Optuna best: {best.get('best_value')} with {best.get('best_params')}"]
    return "\n".join(lines)


def write_outputs(summary: dict, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "sweep_summary.json", out / "sweep_summary.csv", out / "sweep_summary.png"]
    paths[0].write_text(json.dumps(summary, indent=2, default=str))
    keys = sorted({k for g in summary["groups"] for k in g["choices"]})
    with open(paths[1], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["group", *keys, "n", "mean", "ci95", "low", "high", "seeds"])
        for g in summary["groups"]:
            w.writerow(
                [
                    g["label"],
                    *[_value_text(g["choices"].get(k)) for k in keys],
                    g["n"],
                    g["mean"],
                    g["ci95"],
                    g["low"],
                    g["high"],
                    " ".join(map(str, g["seeds"])),
                ]
            )
    plot(summary, paths[2])
    return paths


def plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups, metric = summary["groups"], summary["metric"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, max(3.5, 0.45 * len(groups) + 1.5)))
    y = np.arange(len(groups))
    for i, g in enumerate(groups):
        err = g["ci95"] if math.isfinite(g["ci95"]) else 0.0
        left.errorbar(g["mean"], i, xerr=err, fmt="o", color="C0", capsize=4)
        left.scatter(g["values"], [i] * len(g["values"]), s=12, color="0.5", zorder=3)
        if g["curve"]["frames"]:
            right.plot(g["curve"]["frames"], g["curve"]["mean"], "o-", ms=3, label=g["label"])
    left.set_yticks(y, [g["label"] for g in groups], fontsize=8)
    left.invert_yaxis()
    left.set_xlabel(f"final {metric} (mean, 95% t interval; dots: seeds)")
    right.set_xlabel("frames")
    right.set_ylabel(f"{metric} (mean over seeds)")
    if any(g["curve"]["frames"] for g in groups):
        right.legend(fontsize=7)
    fig.suptitle(f"{summary['runs']} runs, {len(groups)} groups")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    import argparse
    import sys

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="+", help="a multirun folder, or run folders")
    ap.add_argument("--metric", default="eval/return", help="a final metric of metrics.csv (default eval/return)")
    ap.add_argument("--out", default=None, help="where the summary files go (default: the first path)")
    args = ap.parse_args(argv)
    try:
        summary = summarize(args.paths, args.metric)
    except SweepError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path(args.paths[0] if Path(args.paths[0]).is_dir() else ".")
    print(format_table(summary))
    for p in write_outputs(summary, out):
        print(f"wrote {p}")
    return 0
