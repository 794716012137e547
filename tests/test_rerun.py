"""Rerun logging: the TorchRL logger, the scene recorder with the drone2d scene, and the
newest-.rrd finder behind launch/view.py. Files are checked with `rerun rrd verify`."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import types
from pathlib import Path

import numpy as np
import pytest
import torch
from torchrl.record.loggers.common import Logger

from torchrl_nav.envs.builder import make_task
from torchrl_nav.logging.rerun import (
    RerunLogger,
    RrdNotFoundError,
    SceneRecorder,
    find_newest_rrd,
    rerun_cli,
    verify_rrd,
    viewer_command,
    web_viewer_url,
)
from torchrl_nav.tasks.drone2d.scene import drone2d_blueprint, log_drone2d_scene

ROOT = Path(__file__).resolve().parents[1]


def _rerun(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([rerun_cli(), *args], capture_output=True, text=True, timeout=60)


def _verify(path: Path) -> None:
    done = _rerun("rrd", "verify", str(path))
    assert done.returncode == 0, done.stdout + done.stderr


def _entities(path: Path) -> str:
    done = _rerun("rrd", "stats", str(path))
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout + done.stderr


def test_logger_writes_verifiable_rrd(tmp_path):
    a = RerunLogger("exp_a", tmp_path / "logs")
    b = RerunLogger("exp_b", tmp_path / "logs", app_id="other")  # two loggers in one process
    assert isinstance(a, Logger) and a.path == tmp_path / "logs" / "exp_a.rrd"
    for step in range(0, 500, 50):
        a.log_scalar("train/return", torch.tensor(step * 0.1), step=step)
        a.log_metrics({"eval/balloons_per_100s": 3.0, "loss/actor": 0.25}, step=step)
        b.log_scalar("curriculum/stage", step // 200, step=step)
    a.log_scalar("train/return", 1.0)  # no step: one past the last one
    a.log_hparams({"algo": {"lr": 3e-4}, "seed": 0})
    a.log_histogram("actions", np.random.default_rng(0).normal(size=200), step=500)
    a.log_video("rollout", torch.zeros(2, 3, 8, 8, dtype=torch.uint8), step=500)
    a.flush()
    assert a.state_dict()["local"]["last_step"] == 500
    a.close()
    b.close()
    a.close()  # closing twice is fine
    for path in (a.path, b.path):
        _verify(path)
    stats = _entities(a.path)
    for entity in ("/metrics/train/return", "/metrics/eval/balloons_per_100s", "/metrics/loss/actor"):
        assert entity in stats
    assert "frames" in stats
    assert "/metrics/curriculum/stage" in _entities(b.path)


def test_scene_recorder_drone2d_game(tmp_path):
    agents = ["pid", "sac", "random"]
    task = make_task({"name": "drone2d", "mode": "game"}, num_envs=3, seed=0, nthread=1)
    task.reset()
    rng = np.random.default_rng(0)
    path = tmp_path / "rollouts" / "game.rrd"
    with SceneRecorder(path, "torchrl_nav", blueprint=drone2d_blueprint()) as rec:
        for step in range(30):
            action = np.zeros((3, 2))
            action[2] = rng.uniform(-1.0, 1.0, 2)
            task.step(action)
            rec.set_time(step, episode=0)
            log_drone2d_scene(rec, task.scene_state(), agents)
        state = task.scene_state()
        state["out"] = np.array([False, False, True])  # an out-of-game drone: faded, no thrust arrows
        rec.set_time(30, episode=0)
        log_drone2d_scene(rec, state, agents)
        log_drone2d_scene(rec, state, agents, static=True)
        with pytest.raises(ValueError, match="agent names"):
            log_drone2d_scene(rec, state, ["only_one"])
        assert rec.step == 30 and rec.episode == 0
    _verify(path)
    stats = _entities(path)
    for entity in (
        "/arena/bounds",
        "/agents/pid/body",
        "/agents/sac/thrust",
        "/agents/random/path",
        "/agents/pid/balloon",
        "/scores/sac",
    ):
        assert entity in stats
    assert "step" in stats and "episode" in stats


def test_find_newest_rrd(tmp_path):
    rollouts = tmp_path / "run" / "rollouts"
    (rollouts / "eval").mkdir(parents=True)
    old, new = rollouts / "a.rrd", rollouts / "eval" / "b.rrd"
    for i, p in enumerate((old, new)):
        p.write_bytes(b"")
        os.utime(p, (1_000_000 + i, 1_000_000 + i))
    (tmp_path / "run" / "metrics.rrd").write_bytes(b"")  # outside rollouts/: not a candidate
    assert find_newest_rrd(tmp_path / "run") == new
    os.utime(old, (2_000_000, 2_000_000))
    assert find_newest_rrd(tmp_path / "run") == old
    assert find_newest_rrd(old) == old
    assert find_newest_rrd(rollouts / "eval") == new

    (tmp_path / "empty" / "rollouts").mkdir(parents=True)
    with pytest.raises(RrdNotFoundError, match="No .rrd recording under"):
        find_newest_rrd(tmp_path / "empty")
    with pytest.raises(RrdNotFoundError, match="No run directory or .rrd file at"):
        find_newest_rrd(tmp_path / "missing")
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(RrdNotFoundError, match="is not an .rrd file"):
        find_newest_rrd(tmp_path / "notes.txt")


def test_view_script_errors_and_commands(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("launch_view", ROOT / "launch" / "view.py")
    view = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(view)
    assert view.main([str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: No run directory") and "\n" not in err
    assert view.main([str(tmp_path)]) == 2
    assert capsys.readouterr().err.startswith("error: No .rrd recording")
    damaged = tmp_path / "damaged.rrd"
    damaged.write_bytes(b"RRF2" + bytes(range(256)) * 4)  # not a recording: refused before any viewer starts
    assert view.main([str(damaged)]) == 2
    err = capsys.readouterr().err.strip()
    assert "is not a readable Rerun recording" in err and "\n" not in err

    cmd = viewer_command(tmp_path / "x.rrd", web=True, port=9191, grpc_port=9877)
    assert cmd[0] == rerun_cli() and cmd[-1] == str(tmp_path / "x.rrd")
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1" and "--serve-web" in cmd
    assert cmd[cmd.index("--web-viewer-port") + 1] == "9191" and cmd[cmd.index("--port") + 1] == "9877"
    assert viewer_command("f.rrd") == [rerun_cli(), "--bind", "127.0.0.1", "--port", "9876", "f.rrd"]  # native too
    assert viewer_command("f.rrd", bind="0.0.0.0")[2] == "0.0.0.0"
    assert web_viewer_url(9191, 9877).startswith("http://127.0.0.1:9191/?url=")


def test_drone2d_trails_break_and_cap():
    from torchrl_nav.tasks.drone2d.scene import _Trails

    trails = _Trails(1, max_points=6)
    for x in (0.0, 0.1, 0.2):
        trails.add(0, np.array([x, 0.0]), out=False)
    trails.add(0, np.array([0.0, 0.0]), out=True)  # out of the game: the path breaks
    trails.add(0, np.array([0.0, 0.1]), out=False)
    trails.add(0, np.array([10.0, 0.1]), out=False)  # a teleport (reset): breaks too
    trails.add(0, np.array([10.1, 0.1]), out=False)
    assert [len(s) for s in trails.segments[0]] == [3, 1, 2]
    assert [len(s) for s in trails.strips(0)] == [3, 2]  # single points draw nothing
    trails.add(0, np.array([10.2, 0.1]), out=False)  # over the cap: the oldest point goes
    assert trails.count[0] == 6 and len(trails.segments[0][0]) == 2
    assert trails.strips(0)[0][0, 1] == -0.0 and trails.strips(0)[-1][-1, 0] == 10.2


def test_an_empty_or_cut_recording_is_refused(tmp_path):
    """``rerun rrd verify`` passes an empty file and one cut inside its first message ("0 files verified")."""
    logger = RerunLogger("whole", tmp_path)
    for step in range(20):
        logger.log_scalar("train/return", float(step), step=step)
    logger.close()
    whole = logger.path.read_bytes()
    assert verify_rrd(logger.path) is None
    for size, problem in ((0, "empty"), (3, "truncated"), (5, "truncated"), (100, "truncated")):
        cut = tmp_path / f"cut{size}.rrd"
        cut.write_bytes(whole[:size])
        assert problem in verify_rrd(cut), size
    half = tmp_path / "half.rrd"
    half.write_bytes(whole[: len(whole) // 2])
    assert verify_rrd(half) is not None
    (tmp_path / "text.rrd").write_text("not a recording at all")
    assert "Rerun header" in verify_rrd(tmp_path / "text.rrd")


def test_the_viewer_says_where_it_listens(tmp_path, capsys, monkeypatch):
    """--port 0 picks a free port and prints it; a bind beyond loopback is warned about with its address;
    a port out of range is one line, exit 2."""
    spec = importlib.util.spec_from_file_location("launch_view", ROOT / "launch" / "view.py")
    view = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(view)
    logger = RerunLogger("whole", tmp_path)
    logger.log_scalar("train/return", 1.0, step=0)
    logger.close()
    started = []

    class Viewer:  # stands in for the viewer process: what it was asked to serve is the test
        pid = -1

        def __init__(self, cmd, **_):
            started.append(cmd)

        def wait(self):
            return 0

    monkeypatch.setattr(view, "subprocess", types.SimpleNamespace(Popen=Viewer))
    assert view.main([str(logger.path), "--web", "--port", "0", "--grpc-port", "0"]) == 0
    out = capsys.readouterr().out
    port = int(started[0][started[0].index("--web-viewer-port") + 1])
    grpc = int(started[0][started[0].index("--port") + 1])
    assert port > 0 and grpc > 0 and f"http://127.0.0.1:{port}/" in out and f"127.0.0.1%3A{grpc}" in out
    assert view.main([str(logger.path), "--bind", "0.0.0.0"]) == 0
    captured = capsys.readouterr()
    assert captured.err.startswith("warning: the viewer listens on 0.0.0.0 (reached at ")
    assert "viewer's gRPC server: " in captured.out and "0.0.0.0:" not in captured.out
    assert view.main([str(logger.path), "--port", "70000"]) == 2
    assert capsys.readouterr().err.strip() == (
        "error: --port=70000 is not allowed: a port is 0 (any free one) to 65535."
    )
