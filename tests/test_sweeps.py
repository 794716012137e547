"""Hydra sweeps of launch/train.py: the joblib and submitit_local launchers, the Optuna sweeper with the
declared SAC search space, the Slurm launcher config, and the summary table over a sweep's runs."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_dir

from torchrl_nav.app import CONF_DIR
from torchrl_nav.sweeps import SweepError, mean_interval, summarize, t95
from torchrl_nav.sweeps import main as summary_main

# one worker runs the whole module, so its module fixture (the slow part) is built once under pytest -n
pytestmark = pytest.mark.xdist_group("sweeps")

ROOT = Path(__file__).resolve().parents[1]
PLUGINS = (
    "hydra_plugins.hydra_joblib_launcher",
    "hydra_plugins.hydra_submitit_launcher",
    "hydra_plugins.hydra_optuna_sweeper",
)


def _installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:  # not even the hydra_plugins namespace
        return False


needs_plugins = pytest.mark.skipif(
    not all(map(_installed, PLUGINS)),
    reason="the sweeps need Hydra's joblib, submitit and optuna plugins: pip install -e '.[sweeps]'",
)

# tiny runs (2 iterations of 256 frames, a 10-s evaluation game) that every algorithm accepts
TINY = [
    "env.num_envs=32",
    "env.game_seconds=10",
    "algo.frames_per_batch=256",
    "algo.hidden=[16,16]",
    "total_frames=512",
    "eval.episodes=4",
    "eval.record_envs=0",
    "eval.interval=1000",
    "progress=false",
    "logger=none",
]
SWEEPS = {
    "joblib": [
        "-m",
        "env=drone2d",
        "algo=sac,dqn",
        "seed=0",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        *TINY,
    ],
    "submitit": [
        "-m",
        "hydra/launcher=submitit_local",
        "seed=3",
        "hydra.launcher.timeout_min=5",
        "algo.minibatch_size=256",
        "algo.epochs=1",
        *TINY,
    ],
    "optuna": [
        "-m",
        "experiment=drone2d_sac_optuna",
        "hydra.sweeper.n_trials=2",
        "algo.warmup_frames=256",
        "algo.utd_ratio=0.02",
        *TINY,
    ],
}


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    """The three sweeps, started together (most of their time is start-up: Python, torch, worker processes)."""
    root = tmp_path_factory.mktemp("sweeps")
    env = {**os.environ, "HYDRA_FULL_ERROR": "1"}
    procs = {}
    for name, args in SWEEPS.items():
        log = open(root / f"{name}.log", "w")
        procs[name] = (
            subprocess.Popen(
                [sys.executable, str(ROOT / "launch" / "train.py"), *args, f"hydra.sweep.dir={root / name}"],
                cwd=root,
                env=env,
                stdout=log,
                stderr=subprocess.STDOUT,
            ),
            log,
        )
    results, deadline = {}, time.monotonic() + 240
    for name, (proc, log) in procs.items():
        try:
            proc.wait(timeout=max(1.0, deadline - time.monotonic()))
        finally:
            if proc.poll() is None:
                proc.kill()
            log.close()
        results[name] = (proc.returncode, (root / f"{name}.log").read_text(), root / name)
    return results


def finished(sweeps, name) -> Path:
    rc, log, folder = sweeps[name]
    assert rc == 0, log[-3000:]
    return folder


def run_folders(folder: Path) -> list[Path]:
    return sorted(p.parent for p in folder.glob("*/metrics.csv"))


def final_row(run: Path) -> dict:
    return list(csv.DictReader(open(run / "metrics.csv")))[-1]


@pytest.mark.slow
@needs_plugins
def test_a_joblib_sweep_runs_every_combination(sweeps):
    folder = finished(sweeps, "joblib")
    runs = run_folders(folder)
    assert len(runs) == 2
    assert sorted(yaml.safe_load((r / "config.yaml").read_text())["algo"]["name"] for r in runs) == ["dqn", "sac"]
    assert all(math.isfinite(float(final_row(r)["eval/return"])) for r in runs)


@pytest.mark.slow
@needs_plugins
def test_a_submitit_local_sweep_runs_its_jobs_through_submitit(sweeps):
    folder = finished(sweeps, "submitit")
    runs = run_folders(folder)
    assert [yaml.safe_load((r / "config.yaml").read_text())["seed"] for r in runs] == [3]
    assert len(list((folder / ".submitit").glob("*/*_result.pkl"))) == 1  # submitit ran the job and returned


@pytest.mark.slow
@needs_plugins
def test_an_optuna_sweep_searches_the_declared_space_and_writes_the_best_trial(sweeps):
    folder = finished(sweeps, "optuna")
    best = yaml.safe_load((folder / "optimization_results.yaml").read_text())
    assert set(best["best_params"]) == {"algo.actor_lr", "algo.critic_lr", "algo.batch_size"}
    assert 1e-4 <= best["best_params"]["algo.actor_lr"] <= 3e-3 and best["best_params"]["algo.batch_size"] in (
        256,
        512,
        1024,
    )
    trials = run_folders(folder)
    assert len(trials) == 2
    returns = [float(final_row(r)["eval/return"]) for r in trials]
    assert best["best_value"] == pytest.approx(max(returns), rel=1e-5)  # the objective is the run's eval/return


@needs_plugins
def test_the_slurm_launcher_config_declares_partition_cpus_and_time():
    with initialize_config_dir(version_base=None, config_dir=str(CONF_DIR)):
        cfg = compose(
            config_name="config",
            overrides=["hydra/launcher=slurm", "hydra.launcher.partition=cpu"],
            return_hydra_config=True,
        )
    launcher = cfg.hydra.launcher
    assert launcher._target_.endswith("SlurmLauncher")
    assert (launcher.partition, launcher.cpus_per_task, launcher.timeout_min) == ("cpu", 4, 60)


@pytest.mark.slow
@needs_plugins
def test_the_summary_tables_a_sweep_and_writes_json_csv_and_a_plot(sweeps, capsys):
    folder = finished(sweeps, "joblib")
    assert summary_main([str(folder)]) == 0
    table = capsys.readouterr().out
    assert "| algo.name=sac | 1 |" in table and "| algo.name=dqn | 1 |" in table
    summary = json.loads((folder / "sweep_summary.json").read_text())
    assert {g["label"] for g in summary["groups"]} == {"algo.name=sac", "algo.name=dqn"}
    assert [r["group"] for r in csv.DictReader(open(folder / "sweep_summary.csv"))] == [
        g["label"] for g in summary["groups"]
    ]
    assert (folder / "sweep_summary.png").stat().st_size > 10_000


# ---- the summary's arithmetic, on made-up runs ------------------------------------------------------


def fake_run(path: Path, algo: str, lr: float, seed: int, final: float) -> None:
    path.mkdir(parents=True)
    config = {
        "seed": seed,
        "run_dir": str(path),
        "algo": {"name": algo, "lr": lr, "hidden": [16, 16]},
        "env": {"name": "drone2d"},
    }
    (path / "config.yaml").write_text(yaml.safe_dump(config))
    (path / "metrics.csv").write_text(f"iteration,frames,eval/return\n1,100,{final - 1}\n2,200,{final}\n")


def test_runs_group_by_their_choices_with_a_t_interval_over_seeds(tmp_path):
    values = {("sac", 1e-3): [10.0, 12.0, 14.0], ("sac", 3e-4): [5.0, 6.0], ("dqn", 1e-3): [1.0]}
    for (algo, lr), finals in values.items():
        for seed, v in enumerate(finals):
            fake_run(tmp_path / f"{algo}_{lr}_{seed}", algo, lr, seed, v)
    summary = summarize([tmp_path])
    groups = {g["label"]: g for g in summary["groups"]}
    assert list(groups) == [
        "algo.lr=0.001, algo.name=sac",
        "algo.lr=0.0003, algo.name=sac",
        "algo.lr=0.001, algo.name=dqn",
    ]  # best mean first
    best = groups["algo.lr=0.001, algo.name=sac"]
    assert best["n"] == 3 and best["mean"] == pytest.approx(12.0)
    assert best["ci95"] == pytest.approx(4.303 * 2.0 / math.sqrt(3), rel=1e-3)  # t(0.975, 2 df) * s / sqrt(n)
    assert best["curve"] == {"frames": [100.0, 200.0], "mean": [11.0, 12.0]}
    assert math.isnan(groups["algo.lr=0.001, algo.name=dqn"]["ci95"])  # one seed: no interval


def test_t_quantiles_and_the_one_sentence_errors(tmp_path):
    assert t95(2) == 12.706 and t95(31) == 2.042 and abs(t95(61) - 2.000) < 2e-3 and abs(t95(1001) - 1.962) < 1e-3
    mean, half = mean_interval([3.0])
    assert mean == 3.0 and math.isnan(half)
    with pytest.raises(SweepError, match=r"no runs .* without a run_dir override"):
        summarize([tmp_path])
    fake_run(tmp_path / "a", "sac", 1e-3, 0, 1.0)
    with pytest.raises(SweepError, match="choose --metric from eval/return"):
        summarize([tmp_path], metric="eval/success")
