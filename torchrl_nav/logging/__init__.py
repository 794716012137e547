"""Rerun-based logging: a TorchRL logger for metrics and a recorder for task scenes."""

from torchrl_nav.logging.rerun import (
    RerunLogger,
    RrdNotFoundError,
    SceneRecorder,
    find_newest_rrd,
    rerun_cli,
)

__all__ = ["RerunLogger", "RrdNotFoundError", "SceneRecorder", "find_newest_rrd", "rerun_cli"]
