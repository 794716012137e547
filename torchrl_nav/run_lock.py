"""One writer per run folder: an OS lock on ``<run>/.lock``, held for the life of the process.

The lock is ``fcntl.flock`` on an open file: the kernel drops it when the process ends however it
ends (SIGKILL included), so a lock left by a killed run is simply taken by the next start. The
file names the holder (pid, host, start time) for the refusal message.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import time
from pathlib import Path

from torchrl_nav.errors import ConfigError

LOCK_NAME = ".lock"


class RunLock:
    def __init__(self, run_dir: Path, key: str):
        self.path = Path(run_dir) / LOCK_NAME
        self.key, self.run_dir = key, Path(run_dir)
        self._fd: int | None = None

    @staticmethod
    def holder(run_dir: Path) -> dict | None:
        """Who holds the lock of ``run_dir`` now (pid, host, since), or None; only reads."""
        path = Path(run_dir) / LOCK_NAME
        if not path.is_file():
            return None
        fd = os.open(path, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                return json.loads(path.read_text() or "{}")
            except ValueError:
                return {}
        finally:
            os.close(fd)
        return None

    def acquire(self) -> RunLock:
        """Take the lock or refuse in one sentence naming the live holder."""
        self.run_dir.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise ConfigError(self.key, str(self.run_dir), self.busy_message(self.run_dir)) from None
        os.ftruncate(fd, 0)
        os.write(
            fd,
            json.dumps(
                {"pid": os.getpid(), "host": socket.gethostname(), "since": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
            ).encode(),
        )
        os.fsync(fd)
        self._fd = fd
        return self

    @classmethod
    def busy_message(cls, run_dir: Path) -> str:
        try:
            info = json.loads((Path(run_dir) / LOCK_NAME).read_text() or "{}")
        except (OSError, ValueError):
            info = {}
        return (
            f"that run is being written by process {info.get('pid', '?')} on {info.get('host', '?')} "
            f"(since {info.get('since', '?')}); wait for it to end or stop it first"
        )

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
