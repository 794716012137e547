"""Checkpoints prove themselves: every file's size and SHA-256 are checked before a load; each kind of
damage to each kind of file is refused in one sentence naming it (or skipped with fallback), reading
changes no file, and a killed save's staging folder is cleaned at the next start."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pytest

from torchrl_nav.checkpoints import (
    CHECKSUMS,
    VerifiedCheckpoint,
    clean_staging,
    resolve_verified,
    resume_checkpoint,
    rotated,
    verify,
)
from torchrl_nav.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def run(tiny_sac_run):
    return tiny_sac_run.run_dir


def _digest(root: Path) -> dict:
    return {
        str(p): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def _kinds(checkpoint: Path) -> dict[str, Path]:
    """One file of each kind in a checkpoint."""
    files = [p for p in checkpoint.rglob("*") if p.is_file()]
    return {
        "manifest": checkpoint / "manifest.json",
        "checksums": checkpoint / CHECKSUMS,
        "schema": next(p for p in files if p.name == "state.json"),
        "meta": next(p for p in files if p.name == "meta.json"),
        "tensor": max((p for p in files if p.suffix == ".memmap"), key=lambda p: p.stat().st_size),
    }


DAMAGE = {
    "truncate": lambda p: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]),
    "flip": lambda p: p.write_bytes(p.read_bytes()[:-1] + bytes([p.read_bytes()[-1] ^ 0x01])),
    "delete": lambda p: p.unlink(),
}


@pytest.mark.parametrize("kind", ["manifest", "checksums", "schema", "meta", "tensor"])
@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_every_damage_to_every_kind_of_file_is_refused_then_skipped_with_fallback(run, tmp_path, kind, damage):
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    newest, older = rotated(copy / "checkpoints")[:2]
    DAMAGE[damage](_kinds(newest)[kind])
    before = _digest(copy)
    for key, read in (
        ("run", lambda: resolve_verified(copy / "checkpoints", "run")),
        ("resume", lambda: resume_checkpoint(copy, fallback=False)),
    ):
        with pytest.raises(ConfigError) as err:
            read()
        message = str(err.value)
        assert message.startswith(f"{key}=") and newest.name in message and "\n" not in message
    assert resume_checkpoint(copy, fallback=True) == (older, [newest])
    assert _digest(copy) == before  # reading changed nothing


def test_loading_a_verified_checkpoint_writes_nothing():
    """Reading a shipped policy: same bytes and modification times after (memory maps opened by
    TorchRL's loader do not extend or touch intact files)."""
    from omegaconf import OmegaConf

    from torchrl_nav.algos import make_agent
    from torchrl_nav.evaluation.evaluate import make_eval_env

    shipped = ROOT / "pretrained" / "drone2d_sac_d003"
    before = _digest(shipped)
    cfg = OmegaConf.load(shipped / "config.yaml")
    agent = make_agent(cfg.algo, make_eval_env(cfg.env, 1, 0, "continuous"))
    VerifiedCheckpoint(loss=agent.loss).load(resolve_verified(shipped / "checkpoints", "run"), components={"loss"})
    assert _digest(shipped) == before


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "pretrained").iterdir() if p.is_dir()))
def test_every_shipped_checkpoint_verifies(name):
    for checkpoint in rotated(ROOT / "pretrained" / name / "checkpoints"):
        verify(checkpoint)


def test_a_killed_save_leaves_a_stage_that_the_next_start_removes(run, tmp_path):
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    ckpts = copy / "checkpoints"
    stage = ckpts / ".checkpoint-000000000009.stage-0123abcd"
    stage.mkdir()
    (stage / "half.memmap").write_bytes(b"\0" * 10)
    newest = rotated(ckpts)[0]
    backup = ckpts / f".{newest.name}.backup-0123abcd"  # killed between moving the old one aside and publishing
    newest.rename(backup)
    assert sorted(clean_staging(ckpts)) == sorted([stage.name, backup.name])
    assert not stage.exists() and newest.is_dir() and verify(newest)
