"""learning_curve.png: training return and the task's headline evaluation metric over frames."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: runs write files, never open windows
import matplotlib.pyplot as plt  # noqa: E402

from torchrl_nav.logging.metrics import MetricsTable  # noqa: E402


def plot_learning_curve(metrics: MetricsTable, path: Path, headline: str, title: str = "") -> None:
    fig, ax = plt.subplots(figsize=(7, 4))
    frames, ret = metrics.column("train/return")
    ax.plot(frames, ret, color="tab:blue", alpha=0.8, label="train/return")
    ax.set_xlabel("frames")
    ax.set_ylabel("episode return (training episodes)", color="tab:blue")
    ef, ev = metrics.column(f"eval/{headline}")
    if len(ef):
        ax2 = ax.twinx()
        _, ci = metrics.column(f"eval/{headline}_ci95")
        ax2.errorbar(
            ef,
            ev,
            yerr=ci if len(ci) == len(ev) else None,
            color="tab:red",
            marker="o",
            capsize=3,
            label=f"eval/{headline}",
        )
        ax2.set_ylabel(f"eval/{headline} (95% CI)", color="tab:red")
    _mark_stages(ax, metrics)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _mark_stages(ax, metrics: MetricsTable) -> None:
    """Curriculum runs: a dashed line and the stage number where each stage begins."""
    frames, stage = metrics.column("curriculum/stage")
    if not len(stage):
        return
    changes = [0] + [i for i in range(1, len(stage)) if stage[i] != stage[i - 1]]
    for k, i in enumerate(changes):
        x = frames[i - 1] if i else 0  # the stage took effect after the batch that decided it
        ax.axvline(x, color="gray", ls="--", lw=0.8)
        ax.text(
            x,
            0.98 - 0.06 * k,
            f" stage {int(stage[i]) + 1}",
            transform=ax.get_xaxis_transform(),
            va="top",
            fontsize=8,
            color="gray",
        )  # staggered: stages can switch a few batches apart
