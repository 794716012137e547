"""The console scripts pyproject.toml installs start the same checked Hydra apps as launch/*.py."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
from pathlib import Path

import pytest

# what `pip install -e .` installed from pyproject.toml's [project.scripts]
SCRIPTS = sorted(
    ep.name for ep in importlib.metadata.distribution("torchrl_nav").entry_points if ep.group == "console_scripts"
)


def test_the_training_script_is_installed():
    assert "torchrl-nav-train" in SCRIPTS and "torchrl-nav-evaluate" in SCRIPTS


@pytest.mark.parametrize("name", SCRIPTS)
def test_the_console_script_prints_its_help(name):
    script = Path(sys.executable).parent / name  # installed beside the interpreter by `pip install -e .`
    assert script.is_file(), f"{name} is not installed: run make setup"
    done = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "Override anything in the config" in done.stdout or "== Config ==" in done.stdout, done.stdout[:500]


@pytest.mark.slow
def test_a_bad_override_through_the_console_script_is_one_line_and_exit_2(tmp_path):
    script = Path(sys.executable).parent / "torchrl-nav-train"
    done = subprocess.run(
        [str(script), "algo.lr=-1", f"run_dir={tmp_path / 'run'}"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert done.returncode == 2 and "algo.lr" in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()
