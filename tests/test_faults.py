"""Faults: SIGKILL at 20 moments across a PPO and a SAC run (12 at random times, 8 at chosen points:
while a checkpoint is staged, during an evaluation, an optimiser step and an env step), each followed by
resume=. With the sync collector the finished run's metrics.csv equals the uninterrupted run's in every
column but the wall-clock ones, and no staging folder is left. Lives run in fresh processes (a
forked child of a process that has run threads, as a test worker has, can deadlock)."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import TINY, make_cfg

ROOT = Path(__file__).resolve().parents[1]

RUNS = {
    "ppo": [
        "algo=ppo",
        "algo.frames_per_batch=512",
        "algo.minibatch_size=512",
        "algo.epochs=1",
        "algo.hidden=[16,16]",
        "total_frames=6144",
        "env.num_envs=16",
    ],
    "sac": [
        "algo=sac",
        "algo.frames_per_batch=128",
        "algo.warmup_frames=128",
        "algo.utd_ratio=0.02",
        "algo.hidden=[16,16]",
        "algo.buffer_size=2048",
        "total_frames=1536",
        "env.num_envs=16",
    ],
}
# evaluations of 5-s games (drone2d's evaluation is otherwise the 100-s game)
COMMON = [
    *TINY,
    "checkpoint.interval=1",
    "eval.interval=4",
    "eval.episodes=4",
    "+eval.env.game_seconds=5",
    "env.nthread=1",
]
# the lives of each run: a random moment, as a fraction of the uninterrupted run's own wall time (so a
# faster learner or machine does not finish the run before the lives are spent), or a point to die at,
# on its Nth passage
LIVES = {
    "ppo": [0.18, ("staging", 2), 0.14, ("evaluation", 1), 0.2, ("optimiser", 3), 0.12, ("env_step", 40), 0.16, 0.22],
    "sac": [0.16, ("optimiser", 6), 0.2, ("staging", 3), 0.14, ("env_step", 25), 0.18, ("evaluation", 1), 0.12, 0.22],
}


def metrics(run):
    with open(run / "metrics.csv") as f:
        return [{k: v for k, v in r.items() if not k.startswith(("perf/", "time/"))} for r in csv.DictReader(f)]


def _die_at(point: str, nth: int) -> None:
    """In the child: SIGKILL itself on the ``nth`` passage through ``point``."""
    import torch

    import torchrl_nav.checkpoints as checkpoints
    import torchrl_nav.train as train
    from torchrl_nav.envs.task import MujocoTask

    count = [0]

    def wrap(original):
        def dying(*args, **kwargs):
            count[0] += 1
            if count[0] == nth:
                if point == "staging":  # half the checksums' work done: the stage exists, unpublished
                    original(*args, **kwargs)
                os.kill(os.getpid(), signal.SIGKILL)
            return original(*args, **kwargs)

        return dying

    if point == "staging":
        checkpoints.write_checksums = wrap(checkpoints.write_checksums)
    elif point == "evaluation":
        train.evaluate = wrap(train.evaluate)
    elif point == "optimiser":
        torch.optim.Adam.step = wrap(torch.optim.Adam.step)
    elif point == "env_step":
        MujocoTask.step = wrap(MujocoTask.step)


def _train_life(overrides: list[str], run: Path, resume: bool, death, started: Path) -> None:
    """In the child: train (fresh or resumed), dying at ``death``'s point if it names one."""
    from torchrl_nav.app import resolve_resume
    from torchrl_nav.config import plan_run
    from torchrl_nav.train import run_training

    if isinstance(death, list):
        _die_at(*death)
    cfg = make_cfg([*overrides, f"run_dir={run}"])
    if resume:
        cfg = resolve_resume(make_cfg([*overrides, f"run_dir={run}", f"resume={run}"]), [])
    started.touch()  # the clock of a death at a moment starts here, past the interpreter's start-up
    run_training(plan_run(cfg))


def _start_life(
    run: Path, algo: str, resume: bool, death, extra: list[str] | None = None
) -> tuple[subprocess.Popen, Path]:
    """A fresh process (not a fork: a forked child of a process that has run threads can deadlock)."""
    started = run.parent / f"started-{time.monotonic_ns()}"
    overrides = json.dumps(extra or [*COMMON, *RUNS[algo]])
    cmd = [sys.executable, __file__, "--life", overrides, str(run), str(int(resume)), json.dumps(death), str(started)]
    log = open(run.parent / "lives.log", "a")  # its errors, for the assertion message
    return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=log), started


def _life(run: Path, algo: str, resume: bool, death, sig: int = signal.SIGKILL, extra=None) -> int:
    """Train in a child that dies as ``death`` says (``sig`` at a fraction of the uninterrupted run's time,
    a point, or None); return its exit code (-9: killed)."""
    child, started = _start_life(run, algo, resume, death, extra)
    if isinstance(death, float):
        while not started.exists() and child.poll() is None:
            time.sleep(0.02)
        deadline = time.time() + death
        while time.time() < deadline:
            if child.poll() is not None:
                return 0 if child.returncode == 0 else child.returncode  # finished before its moment came
            time.sleep(0.02)
        child.send_signal(sig)
    return child.wait(timeout=600)


@pytest.mark.slow
@pytest.mark.parametrize("algo", sorted(RUNS))
def test_sigkill_at_ten_moments_then_resume_is_exact(algo, tmp_path):
    from torchrl_nav.config import plan_run
    from torchrl_nav.train import run_training

    started = time.time()
    run_training(plan_run(make_cfg([*COMMON, *RUNS[algo], f"run_dir={tmp_path / 'reference'}"])))
    whole = time.time() - started
    run = tmp_path / "killed"
    killed = 0
    for i, death in enumerate(LIVES[algo]):
        code = _life(run, algo, resume=i > 0, death=death * whole if isinstance(death, float) else death)
        killed += code == -signal.SIGKILL
    last = _life(run, algo, resume=True, death=None)
    assert last == 0, (tmp_path / "lives.log").read_text()[-3000:]  # the last life finishes the run
    assert killed >= 8
    assert metrics(run) == metrics(tmp_path / "reference")
    leftovers = [p.name for p in (run / "checkpoints").iterdir() if p.name.startswith(".")]
    assert leftovers == []
    starts = json.loads((run / "run.json").read_text())  # one record per life that got as far as starting
    assert not starts[0]["resumed"] and all(s["resumed"] for s in starts[1:]) and len(starts) >= 6


# moments (fractions of the uninterrupted run's time) of a SIGTERM or SIGINT, each life resuming the last
SIGNAL_LIVES = {"ppo": [0.23, 0.41, 0.17], "sac": [0.31, 0.19, 0.37]}


@pytest.mark.slow
@pytest.mark.parametrize("algo", sorted(RUNS))
def test_sigterm_and_sigint_at_any_moment_then_resume_is_exact(algo, tmp_path):
    """A signal saves a checkpoint at once, whatever the checkpoint interval, holding all an interval one
    holds (the collector's carried episodes, the sims, the streams, the early-stop window): resumed, the
    run ends with the uninterrupted run's metrics."""
    from torchrl_nav.config import plan_run
    from torchrl_nav.train import run_training

    # checkpoints every 5 iterations, so that most signals come between them; an early stop that keeps its
    # window but never fires
    window = ["early_stop.enabled=true", "early_stop.metric=return", "early_stop.threshold=1e9"]
    overrides = [*COMMON, *RUNS[algo], "checkpoint.interval=5", *window]
    started = time.time()
    run_training(plan_run(make_cfg([*overrides, f"run_dir={tmp_path / 'reference'}"])))
    whole = time.time() - started
    run, stopped = tmp_path / "signalled", 0
    for i, moment in enumerate(SIGNAL_LIVES[algo]):
        sig = (signal.SIGTERM, signal.SIGINT)[i % 2]
        code = _life(run, algo, resume=i > 0, death=moment * whole, sig=sig, extra=overrides)
        stopped += code != 0
    last = _life(run, algo, resume=True, death=None, extra=overrides)
    assert last == 0, (tmp_path / "lives.log").read_text()[-3000:]
    assert stopped >= 2
    assert metrics(run) == metrics(tmp_path / "reference")


def test_a_second_process_on_a_live_run_is_refused_and_the_first_finishes_intact(tmp_path):
    from torchrl_nav.app import resolve_resume
    from torchrl_nav.checkpoints import resolve_verified
    from torchrl_nav.config import plan_run
    from torchrl_nav.errors import ConfigError

    run = tmp_path / "live"
    args = [*COMMON, *RUNS["ppo"], f"run_dir={run}"]
    first, _ = _start_life(run, "ppo", resume=False, death=None)
    pid = first.pid
    deadline = time.time() + 60
    while not (run / "checkpoints").is_dir() and time.time() < deadline:  # the first one is training
        time.sleep(0.05)
    before = {p: p.stat().st_mtime_ns for p in run.rglob("*") if p.is_file() and p.name != "metrics.csv"}
    with pytest.raises(ConfigError) as err:
        plan_run(resolve_resume(make_cfg([*args, f"resume={run}"]), []))
    assert f"is being written by process {pid} on " in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(ConfigError, match="already holds a run"):
        plan_run(make_cfg(args))
    assert first.wait(timeout=600) == 0, (tmp_path / "lives.log").read_text()[-3000:]  # the first run finished
    rows = metrics(run)
    assert [int(r["iteration"]) for r in rows] == list(range(1, 13))
    resolve_verified(run / "checkpoints", "run")  # its newest checkpoint verifies
    touched = [p for p, t in before.items() if p.exists() and p.stat().st_mtime_ns != t and "checkpoint" not in str(p)]
    assert all(p.name in ("run.json", ".lock", "best.json", "curriculum.json") for p in touched) or not touched


if __name__ == "__main__":  # one life: --life OVERRIDES_JSON RUN RESUME DEATH_JSON STARTED_MARKER
    _, _, overrides, run, resume, death, started = sys.argv
    _train_life(json.loads(overrides), Path(run), resume == "1", json.loads(death), Path(started))


@pytest.mark.slow
def test_a_full_disk_is_one_sentence_and_the_newest_checkpoint_verifies(tmp_path):
    """A 2 MB tmpfs fills during a SAC run's checkpoints (the replay buffer): exit 2, one line, and the
    newest published checkpoint is whole."""
    from torchrl_nav.checkpoints import resolve_verified

    disk = tmp_path / "disk"
    disk.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2M", "tmpfs", str(disk)], capture_output=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {mounted.stderr.decode().strip()}")
    try:
        run = disk / "run"
        args = [*RUNS["sac"], "total_frames=8192", "progress=false", "logger=none", "eval.interval=1000"]
        args += ["eval.record_envs=0", "checkpoint.interval=1", f"run_dir={run}"]
        done = subprocess.run(
            [sys.executable, "launch/train.py", *args], cwd=ROOT, capture_output=True, text=True, timeout=600
        )
        errors = [line for line in done.stderr.splitlines() if line.startswith("error: ")]
        assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr[-2000:]
        assert len(errors) == 1 and "its disk is full" in errors[0] and errors[0].startswith("error: run_dir=")
        resolve_verified(run / "checkpoints", "run")  # the newest published checkpoint loads verified
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)
