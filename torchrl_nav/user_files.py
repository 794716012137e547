"""Limits on the files users bring (room layouts, text mazes, target paths), checked before one is read:
a file far larger than any real scenario would otherwise take minutes and gigabytes to parse."""

from __future__ import annotations

from pathlib import Path

from torchrl_nav.errors import ConfigError

MAX_BYTES = {"layout": 1_000_000, "maze": 1_000_000, "path": 10_000_000}


def check_size(path: Path, key: str, kind: str) -> None:
    """Refuse ``path`` (the value of ``key``) if it is larger than a ``kind`` file may be."""
    size, limit = path.stat().st_size, MAX_BYTES[kind]
    if size > limit:
        raise ConfigError(key, str(path), f"it is {size / 1e6:.1f} MB; a {kind} file may be at most {limit / 1e6:g} MB")
