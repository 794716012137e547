"""The run's loggers from ``logger.backends``: TorchRL's CSVLogger and our RerunLogger."""

from __future__ import annotations

from pathlib import Path

from torchrl.record.loggers import CSVLogger, Logger

from torchrl_nav.logging.rerun import RerunLogger


def make_loggers(cfg, run_dir: Path) -> list[Logger]:
    loggers: list[Logger] = []
    name = f"{cfg.env.name}_{cfg.algo.name}_s{cfg.seed}"
    if "csv" in cfg.logger.backends:
        loggers.append(CSVLogger(exp_name=name, log_dir=str(run_dir / "logs")))
    if "rerun" in cfg.logger.backends:
        loggers.append(RerunLogger(exp_name="metrics", log_dir=str(run_dir), app_id=f"torchrl_nav_{cfg.env.name}"))
    return loggers
