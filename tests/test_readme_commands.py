"""Every shell command in README.md is run by this module (each command in it run by a test).

The README's ```sh blocks are parsed line by line (a ``#`` starts a comment). ``python launch/...`` and
``python -m ...`` commands run in a subprocess from the repository root and must exit 0; training and
evaluation get tiny extra overrides so they finish in seconds, and the README's evaluation scores the
README's training run (``<run_dir>`` in the README stands for its folder). ``make train`` / ``make test``
are not run (minutes, and they install): the Makefile
target must exist and ``make -n`` must name the command the README says it runs. ``launch/view.py``
opens a viewer or a browser, which a test has not got: its ``--help`` must exit 0 and list the flags the
README passes. Also: README.md is at most 300 lines, and no file of the repository points outside it
(at the papers' old folder beside the checkout)."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

pytestmark = pytest.mark.xdist_group("readme_commands")  # the evaluation scores this module's training run

# tiny settings appended to the README's commands (a key the README sets is replaced, not repeated)
TINY_TRAIN = [
    "total_frames=256",
    "env.num_envs=8",
    "progress=false",
    "logger=none",
    "eval.episodes=2",
    "eval.record_envs=0",
    "checkpoint.interval=1",
]
TINY_ALGO = {"ppo": ["algo.frames_per_batch=256", "algo.minibatch_size=128", "algo.epochs=1"]}
TINY_EVALUATE = ["episodes=2", "record_envs=0"]
# what each make target's recipe runs: the fast tier leaves the slow tests out, the full tier runs them all
MAKE_RUNS = {
    "train": "launch/train.py",
    "test": '-m pytest -n 2 --dist loadgroup -m "not slow"',
    "test-all": "-m pytest",
}
NEEDS_A_DISPLAY = {"launch/view.py"}  # a native viewer or a web viewer with a browser
TIMEOUT_S = 240


def fenced_blocks(text: str) -> list[tuple[str, str]]:
    """(language tag, body) of every fenced code block."""
    return re.findall(r"^```(\w*)\n(.*?)^```", text, flags=re.M | re.S)


def readme_commands() -> list[list[str]]:
    """The words of every command in the README's sh blocks."""
    commands = []
    for lang, body in fenced_blocks(README.read_text()):
        if lang in ("sh", "bash", "shell"):
            commands += [words for line in body.splitlines() if (words := shlex.split(line, comments=True))]
    return commands


def with_overrides(words: list[str], extra: list[str]) -> list[str]:
    """The command with ``extra`` Hydra overrides, each replacing an override of the same key."""
    keys = {e.split("=", 1)[0] for e in extra}
    return [w for w in words if w.split("=", 1)[0] not in keys] + extra


def run(words: list[str]) -> subprocess.CompletedProcess:
    cmd = [sys.executable if words[0] == "python" else words[0], *words[1:]]
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT_S, env=env)


def failure(words: list[str], done: subprocess.CompletedProcess) -> str:
    return f"{shlex.join(words)} exited {done.returncode}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"


def kind(words: list[str]) -> str:
    """How this module runs a README command; a command of no known kind fails test_every_command_is_covered."""
    if words[0] == "make":
        return "make"
    if words[0] == "python" and len(words) > 1:
        if words[1] in NEEDS_A_DISPLAY:
            return "help_only"
        if words[1] == "launch/train.py":
            return "as_is" if "--help" in words else "train"
        if words[1] == "launch/evaluate.py":
            return "evaluate"
        if words[1] == "-m" or words[1].startswith("launch/"):
            return "as_is"
    return "unknown"


COMMANDS = readme_commands()
IDS = [shlex.join(w)[:80] for w in COMMANDS]


def test_the_readme_is_at_most_300_lines():
    assert len(README.read_text().splitlines()) <= 300


def test_no_file_of_the_repo_points_outside_it():
    """The papers used to be read from a folder beside the checkout, which a clone lacks (now docs/papers/)."""
    outside = "../" + "shared/"
    listed = (
        subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
            cwd=ROOT,
            capture_output=True,
            check=True,
        )
        .stdout.decode()
        .split("\0")
    )
    offenders = []
    for name in filter(None, listed):
        path = ROOT / name
        if path.is_file() and not name.startswith((".git/", ".venv/")):
            try:
                if outside in path.read_text(errors="ignore"):
                    offenders.append(name)
            except OSError:
                continue
    assert not offenders, f"files that refer to {outside}: {offenders}"


def test_every_fenced_block_says_what_it_holds():
    """Commands go in sh blocks (so this module finds them), anything else in a text block."""
    tags = [lang for lang, _ in fenced_blocks(README.read_text())]
    assert tags and set(tags) <= {"sh", "text"}, tags


def test_every_command_is_covered():
    assert COMMANDS, "no commands found in README.md's sh blocks"
    unknown = [shlex.join(w) for w in COMMANDS if kind(w) == "unknown"]
    assert not unknown, f"README commands this module does not know how to run: {unknown}"
    assert [w for w in COMMANDS if kind(w) == "train"], "the README shows no training command"


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """The README's first training command, tiny; its run folder and its process."""
    words = next(w for w in COMMANDS if kind(w) == "train")
    algo = next((w.split("=", 1)[1] for w in words if w.startswith("algo=")), "ppo")
    assert algo in TINY_ALGO, f"add tiny settings for algo={algo} to TINY_ALGO"
    run_dir = tmp_path_factory.mktemp("readme") / "run"
    full = with_overrides(words, [*TINY_TRAIN, *TINY_ALGO[algo], f"run_dir={run_dir}"])
    return run_dir, full, run(full)


@pytest.mark.slow
@pytest.mark.parametrize("words", COMMANDS, ids=IDS)
def test_readme_command(words, trained, tmp_path):
    how = kind(words)
    if how == "make":
        target = words[1]
        assert re.search(rf"^{re.escape(target)}:", (ROOT / "Makefile").read_text(), flags=re.M), target
        dry = subprocess.run(["make", "-n", target], cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert dry.returncode == 0, dry.stderr
        assert MAKE_RUNS[target] in dry.stdout, dry.stdout
    elif how == "train":
        run_dir, full, done = trained
        if words != next(w for w in COMMANDS if kind(w) == "train"):  # another training command: its own run
            full = with_overrides(words, [*TINY_TRAIN, *TINY_ALGO["ppo"], f"run_dir={tmp_path / 'run'}"])
            done = run(full)
        assert done.returncode == 0, failure(full, done)
    elif how == "evaluate":
        run_dir, train_words, done = trained
        assert done.returncode == 0, failure(train_words, done)
        filled = [w.replace("<run_dir>", str(run_dir)) for w in words]
        full = with_overrides(filled, TINY_EVALUATE)
        result = run(full)
        assert result.returncode == 0, failure(full, result)
        assert "checkpoint-" in result.stdout  # it scored the run's checkpoint
    elif how == "help_only":  # no display or browser here: the command must parse and know its flags
        result = run([words[0], words[1], "--help"])
        assert result.returncode == 0, failure(words, result)
        for flag in (w for w in words[2:] if w.startswith("--")):
            assert flag in result.stdout, f"{words[1]} --help does not list {flag}"
    else:
        result = run(words)
        assert result.returncode == 0, failure(words, result)
