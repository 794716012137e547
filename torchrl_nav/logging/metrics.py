"""metrics.csv: one row per training iteration, rewritten atomically so a kill never corrupts it."""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np


def mean_ci95(values) -> tuple[float, float]:
    """Mean and the half-width of its 95% confidence interval (normal approximation), over the
    values that are not NaN (a NaN marks an episode a metric does not apply to, e.g. the time to
    goal of a failed episode)."""
    v = np.asarray(values, np.float64)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return float("nan"), float("nan")
    half = 1.96 * v.std(ddof=1) / math.sqrt(v.size) if v.size > 1 else float("nan")
    return float(v.mean()), float(half)


def _number(text: str) -> int | float:
    """A cell as it was written: an int stays an int, so rewriting the file (a resume) changes no text."""
    try:
        return int(text)
    except ValueError:
        return float(text)


class MetricsTable:
    """Rows of scalars keyed by ``iteration``; new metric names become new columns."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.rows: list[dict[str, float]] = []
        if self.path.exists():
            with open(self.path, newline="") as f:
                self.rows = [{k: _number(v) for k, v in row.items() if v != ""} for row in csv.DictReader(f)]

    def truncate(self, iteration: int) -> None:
        """Drop rows after ``iteration`` (a resumed run repeats them from its checkpoint)."""
        self.rows = [r for r in self.rows if r["iteration"] <= iteration]
        self._write()

    def append(self, row: dict[str, float]) -> None:
        self.rows.append(dict(row))
        self._write()

    def update_last(self, values: dict[str, float]) -> None:
        """Add values (the final evaluation) to the last row."""
        if self.rows:
            self.rows[-1].update(values)
            self._write()

    def column(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(frames, values) of the rows that have ``name``."""
        pairs = [(r["frames"], r[name]) for r in self.rows if name in r]
        if not pairs:
            return np.zeros(0), np.zeros(0)
        f, v = zip(*pairs, strict=True)
        return np.asarray(f), np.asarray(v)

    def _write(self) -> None:
        columns: list[str] = []
        for r in self.rows:
            columns += [k for k in r if k not in columns]
        tmp = self.path.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            writer.writeheader()
            for r in self.rows:
                writer.writerow({k: (int(v) if k in ("iteration", "frames") else v) for k, v in r.items()})
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)


def flatten_config(cfg: Mapping, prefix: str = "") -> dict[str, Any]:
    """{"algo": {"lr": 1e-3}} -> {"algo.lr": 1e-3} (dotted keys, as on the command line)."""
    out: dict[str, Any] = {}
    for key, value in cfg.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten_config(value, name + "."))
        else:
            out[name] = value
    return out
