"""Faults: SIGKILL at 20 moments across a PPO and a SAC run (12 at random times, 8 at chosen points:
while a checkpoint is staged, during an evaluation, an optimiser step and an env step), each followed by
resume=. With the sync collector the finished run's metrics.csv equals the uninterrupted run's in every
column but the wall-clock ones, and no staging folder is left. Lives run in forked children (no
interpreter start-up per kill)."""

from __future__ import annotations

import csv
import json
import os
import signal
import time
import traceback

import pytest

from conftest import TINY, make_cfg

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


def _life(run, algo: str, resume: bool, death) -> int:
    """Fork a child that trains (fresh or resumed) and dies as ``death`` says; return its status."""
    pid = os.fork()
    if pid == 0:  # the child: its errors go to lives.log beside the run, for the parent's assertion message
        code = 1
        log = os.open(run.parent / "lives.log", os.O_WRONLY | os.O_CREAT | os.O_APPEND)
        os.dup2(log, 2)
        try:
            from torchrl_nav.app import resolve_resume
            from torchrl_nav.config import plan_run
            from torchrl_nav.train import run_training

            if isinstance(death, tuple):
                _die_at(*death)
            cfg = make_cfg([*COMMON, *RUNS[algo], f"run_dir={run}"])
            if resume:
                cfg = resolve_resume(make_cfg([*COMMON, *RUNS[algo], f"run_dir={run}", f"resume={run}"]), [])
            run_training(plan_run(cfg))
            code = 0
        except BaseException:
            traceback.print_exc()
        finally:
            os._exit(code)
    if isinstance(death, float):
        deadline = time.time() + death
        while time.time() < deadline:
            if os.waitpid(pid, os.WNOHANG) != (0, 0):
                return 0  # finished before its moment came
            time.sleep(0.02)
        os.kill(pid, signal.SIGKILL)
    _, status = os.waitpid(pid, 0)
    return status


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
        status = _life(run, algo, resume=i > 0, death=death * whole if isinstance(death, float) else death)
        killed += os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL
    last = _life(run, algo, resume=True, death=None)
    assert last == 0, (tmp_path / "lives.log").read_text()[-3000:]  # the last life finishes the run
    assert killed >= 8
    assert metrics(run) == metrics(tmp_path / "reference")
    leftovers = [p.name for p in (run / "checkpoints").iterdir() if p.name.startswith(".")]
    assert leftovers == []
    starts = json.loads((run / "run.json").read_text())  # one record per life that got as far as starting
    assert not starts[0]["resumed"] and all(s["resumed"] for s in starts[1:]) and len(starts) >= 6


def test_a_second_process_on_a_live_run_is_refused_and_the_first_finishes_intact(tmp_path):
    from torchrl_nav.app import resolve_resume
    from torchrl_nav.checkpoints import resolve_verified
    from torchrl_nav.config import plan_run
    from torchrl_nav.errors import ConfigError

    run = tmp_path / "live"
    args = [*COMMON, *RUNS["ppo"], f"run_dir={run}"]
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            from torchrl_nav.train import run_training

            run_training(plan_run(make_cfg(args)))
            code = 0
        finally:
            os._exit(code)
    deadline = time.time() + 60
    while not (run / "checkpoints").is_dir() and time.time() < deadline:  # the first one is training
        time.sleep(0.05)
    before = {p: p.stat().st_mtime_ns for p in run.rglob("*") if p.is_file() and p.name != "metrics.csv"}
    with pytest.raises(ConfigError) as err:
        plan_run(resolve_resume(make_cfg([*args, f"resume={run}"]), []))
    assert f"is being written by process {pid} on " in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(ConfigError, match="already holds a run"):
        plan_run(make_cfg(args))
    assert os.waitpid(pid, 0)[1] == 0  # the first run finished
    rows = metrics(run)
    assert [int(r["iteration"]) for r in rows] == list(range(1, 13))
    resolve_verified(run / "checkpoints", "run")  # its newest checkpoint verifies
    touched = [p for p, t in before.items() if p.exists() and p.stat().st_mtime_ns != t and "checkpoint" not in str(p)]
    assert all(p.name in ("run.json", ".lock", "best.json", "curriculum.json") for p in touched) or not touched
