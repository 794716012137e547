"""Checkpoints that prove themselves: TorchRL's Checkpoint with every file's size and SHA-256.

TorchRL stages a checkpoint in a hidden folder and renames it into place. ``VerifiedCheckpoint``
writes ``checksums.json`` into that staged folder just before the rename, so a published
checkpoint always carries its checksums, and ``verify`` checks every file against them before
anything is loaded: a truncated tensor file (which a memory map would silently zero-fill and
extend on disk), a flipped byte or a missing file is refused in one sentence naming the file.
Verification only reads.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path

from torchrl.checkpoint import Checkpoint

from torchrl_nav.errors import ConfigError

CHECKSUMS = "checksums.json"
STAGING_MARKS = (".stage-", ".archive-", ".delete-", ".backup-", ".partial")  # TorchRL's in-flight names


class DamagedCheckpoint(ConfigError):
    """A checkpoint whose files do not match their checksums (or that has none)."""

    def __init__(self, key: str, path: Path, problem: str):
        self.path = path
        super().__init__(key, str(path), f"checkpoint {path.name} {problem}")


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_checksums(folder: Path) -> None:
    """``folder/checksums.json``: {relative path: {size, sha256}} of every other file, flushed to disk."""
    records = {}
    for path in sorted(p for p in folder.rglob("*") if p.is_file() and p.name != CHECKSUMS):
        with path.open("rb") as f:
            os.fsync(f.fileno())
        records[path.relative_to(folder).as_posix()] = {"size": path.stat().st_size, "sha256": _sha256(path)}
    target = folder / CHECKSUMS
    with target.open("w") as f:
        json.dump(records, f, indent=1, sort_keys=True)
        f.flush()
        os.fsync(f.fileno())


def verify(path: str | Path, key: str = "checkpoint") -> Path:
    """Check every file of checkpoint folder ``path`` against its checksums; return the path.
    Raises DamagedCheckpoint naming the first file that differs (``key`` is the config key the
    user gave)."""
    path = Path(path)
    sums = path / CHECKSUMS
    if not path.is_dir():
        raise DamagedCheckpoint(key, path, "is not a checkpoint folder")
    if not sums.is_file():
        raise DamagedCheckpoint(key, path, f"has no {CHECKSUMS}, so its files cannot be verified")
    try:
        records = json.loads(sums.read_text())
        if not isinstance(records, dict) or not records:
            raise ValueError
    except (ValueError, UnicodeDecodeError):
        raise DamagedCheckpoint(key, path, f"has an unreadable {CHECKSUMS}") from None
    for name, record in records.items():
        file = path / name
        if not file.is_file():
            raise DamagedCheckpoint(key, path, f"is missing its file {name}")
        size = file.stat().st_size
        if size != record.get("size"):
            raise DamagedCheckpoint(
                key, path, f"has a damaged file {name}: {size} bytes, {record.get('size')} were saved"
            )
        if _sha256(file) != record.get("sha256"):
            raise DamagedCheckpoint(key, path, f"has a damaged file {name}: its SHA-256 differs from the saved one")
    listed = set(records)
    for file in path.rglob("*"):
        if file.is_file() and file.name != CHECKSUMS and file.relative_to(path).as_posix() not in listed:
            raise DamagedCheckpoint(
                key, path, f"holds a file its checksums do not list: {file.relative_to(path).as_posix()}"
            )
    return path


class VerifiedCheckpoint(Checkpoint):
    """TorchRL's Checkpoint: checksums written into the staged folder before it is published,
    verified before every load."""

    @staticmethod
    def _publish_path(source: Path, destination: Path) -> None:
        if source.is_dir():
            write_checksums(source)
        Checkpoint._publish_path(source, destination)

    def load(self, path, **kwargs):
        verify(path)
        return super().load(path, **kwargs)


def resolve_verified(path: str | Path, key: str) -> Path:
    """``path`` as a checkpoint folder, or the newest checkpoint of a rotation folder (a run's
    checkpoints/), verified. Found by name, not by reading manifests, so a damaged newest
    checkpoint is reported as damaged rather than skipped."""
    path = Path(path)
    if (path / CHECKSUMS).exists() or (path / "manifest.json").exists():
        return verify(path, key)
    candidates = rotated(path) if path.is_dir() else []
    if not candidates:
        raise ConfigError(key, str(path), "it must be a checkpoint folder (or a run with checkpoints/)")
    return verify(candidates[0], key)


def rotated(checkpoints: Path) -> list[Path]:
    """The rotated checkpoints of a run, newest first."""
    return sorted((p for p in checkpoints.glob("checkpoint-*") if p.is_dir()), reverse=True)


def clean_staging(checkpoints: Path) -> list[str]:
    """Remove what a save killed mid-way left (TorchRL's hidden stage, archive, tombstone folders; a
    backup whose checkpoint is gone is put back); return the names handled. Only the run's writer
    calls this, under the run lock."""
    handled: list[str] = []
    if not checkpoints.is_dir():
        return handled
    for path in sorted(checkpoints.iterdir()):
        if not path.name.startswith(".") or not any(m in path.name for m in STAGING_MARKS):
            continue
        if ".backup-" in path.name:  # killed between moving the old checkpoint aside and publishing the new
            original = checkpoints / path.name[1:].split(".backup-")[0]
            if not original.exists():
                path.rename(original)
                handled.append(path.name)
                continue
        shutil.rmtree(path, ignore_errors=True) if path.is_dir() else path.unlink(missing_ok=True)
        handled.append(path.name)
    return handled


def quarantine(path: Path) -> Path:
    """Move a damaged checkpoint out of the rotation (to checkpoints/damaged/), so rotation can never
    prefer it to a verified one; nothing is deleted."""
    target = path.parent / "damaged" / path.name
    target.parent.mkdir(exist_ok=True)
    if target.exists():
        shutil.rmtree(target)
    path.rename(target)
    return target


def resume_checkpoint(run_dir: Path, fallback: bool) -> tuple[Path | None, list[Path]]:
    """The checkpoint a resume continues from: the newest one, verified, or with ``fallback`` the
    newest verified one (returned with the damaged newer ones); None for a run stopped before its
    first checkpoint (it starts over in its folder). Only reads."""
    ckpts = Path(run_dir) / "checkpoints"
    if not (Path(run_dir) / "config.yaml").is_file():
        raise ConfigError("resume", str(run_dir), "it must be a training run folder (config.yaml, checkpoints/)")
    candidates = rotated(ckpts) if ckpts.is_dir() else []
    if not candidates:
        return None, []
    damaged: list[tuple[Path, DamagedCheckpoint]] = []
    for path in candidates:
        try:
            verify(path, "resume")
        except DamagedCheckpoint as err:
            damaged.append((path, err))
            continue
        if damaged and not fallback:
            first = damaged[0][1]
            raise ConfigError(
                "resume",
                str(run_dir),
                f"{first.allowed}; checkpoint.fallback=true continues from {path.name}, the newest verified one",
            )
        return path, [p for p, _ in damaged]
    raise ConfigError("resume", str(run_dir), f"{damaged[0][1].allowed}, and no older checkpoint verifies either")
