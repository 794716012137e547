"""Rerun for torchrl_nav: a TorchRL ``Logger`` for metrics and a task-agnostic scene recorder.

Both write ``.rrd`` files through their own ``rr.RecordingStream`` (never Rerun's global
stream), so any number of them can be open in one process.

* :class:`RerunLogger` -- ``logger.log_scalar("train/return", 12.5, step=frames)`` logs an
  ``rr.Scalars`` at entity ``metrics/train/return`` on the ``frames`` timeline, into
  ``<log_dir>/<exp_name>.rrd``.
* :class:`SceneRecorder` -- a recording on the ``step`` and ``episode`` timelines that a
  task's scene function (e.g. :func:`torchrl_nav.tasks.drone2d.scene.log_drone2d_scene`)
  draws into through ``recorder.rec``.
* :func:`find_newest_rrd` -- the newest ``.rrd`` of a run (under ``<run_dir>/rollouts/``),
  used by ``launch/view.py``; :func:`rerun_cli` -- the ``rerun`` command of this environment.

Open a file with ``rerun FILE.rrd`` or ``python launch/view.py FILE_OR_RUN_DIR [--web]``.
"""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
from torchrl.record.loggers.common import Logger

from torchrl_nav.logging.metrics import flatten_config

METRICS_ROOT = "metrics"
METRICS_TIMELINE = "frames"


def _entity(root: str, name: str) -> list[str]:
    """``root/<name split on '/'>`` as a list of parts, which Rerun escapes one by one
    (so metric names with spaces, dots or brackets stay valid entity paths)."""
    parts = [p for p in str(name).split("/") if p]
    if not parts:
        raise ValueError(f"a metric needs a non-empty name, got {name!r}")
    return [root, *parts]


def _to_float(value: Any) -> float:
    if hasattr(value, "detach"):  # torch tensors (0-d or one element)
        value = value.detach().cpu()
    return float(np.asarray(value, dtype=np.float64).reshape(()))


class RerunLogger(Logger):
    """A TorchRL logger that writes metrics to a Rerun recording file.

    Args:
        exp_name: the experiment name; also the file name, ``<log_dir>/<exp_name>.rrd``,
            and the recording's name in the viewer.
        log_dir: the folder of the file (created if missing).
        app_id: the Rerun application id (recordings with the same id share viewer layouts).
        path: write to this ``.rrd`` file instead of ``<log_dir>/<exp_name>.rrd``.

    ``log_scalar(name, value, step)`` logs ``rr.Scalars`` at ``metrics/<name>`` with
    ``step`` on the ``frames`` timeline (when ``step`` is None, one past the last step seen).
    Videos go to ``videos/<name>`` as images on an extra ``video_frame`` timeline, histograms
    to ``histograms/<name>`` as bar charts, hyper-parameters to ``hparams`` as a static
    markdown table. ``close()`` (or leaving a ``with`` block) flushes and finishes the file;
    a logger that is never closed is finished when Python exits.
    """

    def __init__(
        self,
        exp_name: str,
        log_dir: str | os.PathLike,
        app_id: str = "torchrl_nav",
        path: str | os.PathLike | None = None,
    ) -> None:
        self.app_id = app_id
        self.path = Path(path) if path is not None else Path(log_dir) / f"{exp_name}.rrd"
        self._last_step = -1
        self._closed = False
        super().__init__(exp_name=exp_name, log_dir=str(log_dir))

    # ---- Logger API ------------------------------------------------------------
    def _create_experiment(self) -> rr.RecordingStream:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        rec = rr.RecordingStream(self.app_id, make_default=False, make_thread_default=False)
        rec.save(self.path)
        rec.send_recording_name(self.exp_name)
        return rec

    def _step(self, step: int | None) -> int:
        step = self._last_step + 1 if step is None else int(step)
        self._last_step = max(self._last_step, step)
        return step

    def log_scalar(self, name: str, value: float, step: int | None = None) -> None:
        rec = self.experiment
        rec.set_time(METRICS_TIMELINE, sequence=self._step(step))
        rec.log(_entity(METRICS_ROOT, name), rr.Scalars(_to_float(value)))

    def log_video(self, name: str, video, step: int | None = None, **kwargs) -> None:
        """``video``: (T, C, H, W) or (B, T, C, H, W) frames, uint8 or floats in [0, 1];
        the first clip of a batch is logged. ``fps`` and other kwargs are ignored."""
        frames = video.detach().cpu().numpy() if hasattr(video, "detach") else np.asarray(video)
        if frames.ndim == 5:
            frames = frames[0]
        if frames.ndim != 4:
            raise ValueError(f"log_video expects (T, C, H, W) or (B, T, C, H, W) frames, got shape {frames.shape}")
        if frames.dtype != np.uint8:
            frames = (np.clip(frames, 0.0, 1.0) * 255).astype(np.uint8)
        frames = np.moveaxis(frames, 1, -1)  # T, H, W, C
        if frames.shape[-1] == 1:
            frames = frames[..., 0]
        rec = self.experiment
        rec.set_time(METRICS_TIMELINE, sequence=self._step(step))
        entity = _entity("videos", name)
        for t, frame in enumerate(frames):
            rec.set_time("video_frame", sequence=t)
            rec.log(entity, rr.Image(frame))
        rec.disable_timeline("video_frame")

    def log_hparams(self, cfg) -> None:
        if not isinstance(cfg, Mapping):  # an OmegaConf DictConfig
            from omegaconf import OmegaConf

            cfg = OmegaConf.to_container(cfg, resolve=True)
        rows = "\n".join(f"| `{k}` | `{v}` |" for k, v in sorted(flatten_config(cfg).items()))
        text = "| parameter | value |\n| --- | --- |\n" + rows
        self.experiment.log("hparams", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)

    def log_histogram(self, name: str, data: Sequence, **kwargs) -> None:
        """A bar chart of ``np.histogram(data, bins)`` (``bins`` default 64) at ``step``."""
        values = data.detach().cpu().numpy() if hasattr(data, "detach") else np.asarray(data)
        counts, edges = np.histogram(np.ravel(values), bins=kwargs.get("bins", 64))
        rec = self.experiment
        rec.set_time(METRICS_TIMELINE, sequence=self._step(kwargs.get("step")))
        rec.log(
            _entity("histograms", name),
            rr.BarChart(counts, abscissa=0.5 * (edges[:-1] + edges[1:]), widths=np.diff(edges)),
        )

    def __repr__(self) -> str:
        return f"RerunLogger(exp_name={self.exp_name!r}, path={str(self.path)!r})"

    # ---- lifecycle -------------------------------------------------------------
    def flush(self, timeout: float | None = None) -> None:
        if not self._closed:
            self.experiment.flush(timeout_sec=1e38 if timeout is None else float(timeout))

    def shutdown(self, timeout: float | None = None) -> None:
        if self._closed:
            return
        self.flush(timeout)
        self.experiment.disconnect()  # closes the file sink, which writes the footer
        self._closed = True
        self._service_shutdown = True

    def __enter__(self) -> RerunLogger:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _checkpoint_state(self) -> dict[str, Any]:
        return {"last_step": self._last_step}

    def _load_checkpoint_state(self, state_dict: Mapping[str, Any]) -> None:
        self._last_step = int(state_dict.get("last_step", self._last_step))


class SceneRecorder:
    """A recording of a task's scene, saved to an ``.rrd`` file.

    ``set_time(step, episode)`` sets the ``step`` (and ``episode``) timelines; a task's
    scene function then logs through ``recorder.rec``. ``recorder.scratch`` is a dict where
    scene functions keep what must survive between calls (trails, what static content was
    already logged); the recorder itself knows nothing about tasks.

    Args:
        path: the ``.rrd`` file (its folder is created).
        app_id: the Rerun application id.
        blueprint: an optional default blueprint (e.g. ``drone2d_blueprint()``), stored in
            the file so the viewer opens with that layout.
        name: the recording's name in the viewer (default: the file's stem).
    """

    def __init__(
        self, path: str | os.PathLike, app_id: str = "torchrl_nav", blueprint=None, name: str | None = None
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = rr.RecordingStream(app_id, make_default=False, make_thread_default=False)
        self.rec.save(self.path, default_blueprint=blueprint)
        self.rec.send_recording_name(name or self.path.stem)
        self.scratch: dict[str, Any] = {}
        self.step: int | None = None
        self.episode: int | None = None
        self._closed = False

    def set_time(self, step: int, episode: int | None = None) -> None:
        self.step = int(step)
        self.rec.set_time("step", sequence=self.step)
        if episode is not None:
            self.episode = int(episode)
            self.rec.set_time("episode", sequence=self.episode)

    def flush(self) -> None:
        if not self._closed:
            self.rec.flush()

    def close(self) -> None:
        if self._closed:
            return
        self.rec.flush()
        self.rec.disconnect()
        self._closed = True

    def __enter__(self) -> SceneRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"SceneRecorder(path={str(self.path)!r})"


# ---- finding and opening recordings --------------------------------------------------
class RrdNotFoundError(FileNotFoundError):
    """No recording where one was asked for; the message is one sentence for the user."""


def find_newest_rrd(target: str | os.PathLike) -> Path:
    """The ``.rrd`` to open for ``target``.

    * an ``.rrd`` file: itself;
    * a run directory with a ``rollouts/`` folder: the newest ``.rrd`` anywhere under it;
    * any other directory (e.g. a ``rollouts/`` or logger folder itself): its newest ``.rrd``.

    "Newest" is the latest modification time (ties broken by path). Raises
    :class:`RrdNotFoundError` when the path does not exist or holds no recording.
    """
    target = Path(target)
    if not target.exists():
        raise RrdNotFoundError(f"No run directory or .rrd file at {target}.")
    if target.is_file():
        if target.suffix != ".rrd":
            raise RrdNotFoundError(f"{target} is not an .rrd file.")
        return target
    folder = target / "rollouts" if (target / "rollouts").is_dir() else target
    files = [p for p in folder.rglob("*.rrd") if p.is_file()]
    if not files:
        raise RrdNotFoundError(f"No .rrd recording under {folder}.")
    return max(files, key=lambda p: (p.stat().st_mtime_ns, str(p)))


def rerun_cli() -> str:
    """The ``rerun`` command installed beside this Python (the venv's), else the one on PATH."""
    here = Path(sys.executable).parent / ("rerun.exe" if os.name == "nt" else "rerun")
    if here.exists():
        return str(here)
    found = shutil.which("rerun")
    if found is None:
        raise RrdNotFoundError("The rerun command is not installed (pip install rerun-sdk).")
    return found


def viewer_command(
    rrd: str | os.PathLike, web: bool = False, port: int = 9090, grpc_port: int = 9876, bind: str = "127.0.0.1"
) -> list[str]:
    """The ``rerun`` command line that opens ``rrd`` natively, or serves it to a web viewer (web
    viewer on ``port``, the recording over gRPC on ``grpc_port``). Either listens on ``bind`` only
    (the native viewer's own server would otherwise listen on every interface)."""
    cmd = [rerun_cli(), "--bind", bind, "--port", str(grpc_port)]
    if web:
        cmd += ["--serve-web", "--web-viewer-port", str(port)]
    return cmd + [str(rrd)]


RRD_MAGIC = b"RRF"  # every .rrd starts with it (then the format's version digit)


def verify_rrd(rrd: str | os.PathLike) -> str | None:
    """None if ``rerun rrd verify`` accepts the file and found a recording in it, else what is wrong: the
    CLI passes an empty file, or one cut inside its first message, as "0 files verified"."""
    import subprocess

    with open(rrd, "rb") as f:
        head = f.read(4)
    if not head:
        return "the file is empty"
    if not head.startswith(RRD_MAGIC):
        return "it does not start with a Rerun header"
    done = subprocess.run([rerun_cli(), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=300)
    if done.returncode == 0 and "0 files verified" in done.stdout + done.stderr:
        return "no complete recording in it (truncated?)"
    if done.returncode == 0:
        return None
    lines = [ln.strip() for ln in (done.stderr + done.stdout).splitlines() if ln.strip()]
    return (lines[-1] if lines else f"exit code {done.returncode}")[:200]


def web_viewer_url(port: int = 9090, grpc_port: int = 9876, host: str = "127.0.0.1") -> str:
    """The address of a web viewer started by ``viewer_command(..., web=True)``, reached at ``host``."""
    return f"http://{host}:{port}/?url=rerun%2Bhttp%3A%2F%2F{host}%3A{grpc_port}%2Fproxy"


def free_port(bind: str) -> int:
    """A port the system has free on ``bind`` now (what ``--port 0`` asks for)."""
    import socket

    with socket.socket(socket.AF_INET6 if ":" in bind else socket.AF_INET) as s:
        s.bind((bind, 0))
        return int(s.getsockname()[1])


def reachable_address(bind: str) -> str:
    """The address others reach a server listening on ``bind`` at: the machine's own for every interface."""
    import socket

    if bind in ("0.0.0.0", "::", ""):
        try:
            return socket.gethostbyname(socket.gethostname())
        except OSError:
            return bind
    return bind


def scene_layout(scene, side):
    """A task scene's blueprint: the scene view beside its time series, panels folded away."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(scene, side, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline="step", state="collapsed"),
    )


def agent_names(agents, n: int, caller: str) -> list[str]:
    """One entity name per env row (default env0, env1, ...); a wrong count is a clear error."""
    names = [f"env{i}" for i in range(n)] if agents is None else [str(a) for a in agents]
    if len(names) != n:
        raise ValueError(f"{caller} got {len(names)} agent names for {n} env rows")
    return names
