"""The keyboard pilot of launch/play.py: key -> rotor thrusts, the hold, and the headless refusal."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks.drone2d.keyboard import (
    KEY_A,
    KEY_D,
    KEY_DOWN,
    KEY_LEFT,
    KEY_RIGHT,
    KEY_S,
    KEY_UP,
    KEY_W,
    KeyboardPilot,
)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module", params=[0.003, 0.0006], ids=["d=0.003", "d=0.0006"])
def task(request):
    return make_task(
        {"name": "drone2d", "mode": "game", "differential": request.param}, num_envs=1, seed=1000, nthread=1
    )


def rotors(task, pilot, t):
    """(left, right) thrust as a fraction of hover, through the task's own thrust formula."""
    return task.thrusts(pilot.action(t))[0] / task.hover_force


def pressed(task, key, **kw):
    pilot = KeyboardPilot(differential=task.p.differential, **kw)
    pilot.press(key, 10.0)
    return pilot


def test_up_and_down_move_both_rotors(task):
    left, right = rotors(task, pressed(task, KEY_UP), 10.1)
    assert left == pytest.approx(2.0) and right == pytest.approx(2.0)  # the paper's DQN "up": twice hover
    left, right = rotors(task, pressed(task, KEY_DOWN), 10.1)
    assert left == pytest.approx(0.0, abs=1e-12) and right == pytest.approx(0.0, abs=1e-12)
    left, right = rotors(task, pressed(task, KEY_UP, climb=0.3), 10.1)
    assert left == pytest.approx(1.3) and right == pytest.approx(1.3)


def test_left_lowers_only_the_left_rotor_and_right_the_mirror(task):
    k = task.p.differential / 0.04
    for drop in (0.03, 2.0 * k, k / 2):  # the default (the DQN tilt's turn), the most |a1| <= 1 allows, less
        pilot = pressed(task, KEY_LEFT, drop=drop)
        np.testing.assert_allclose(pilot.action(10.1), [[-drop / 2, -drop / 2 / k]])  # a0 = -x/2, a1 = -x/2 * 0.04/d
        left, right = rotors(task, pilot, 10.1)
        assert left == pytest.approx(1.0 - drop) and left < 1.0
        assert right == pytest.approx(1.0, abs=1e-12)  # the other rotor stays at hover
        pilot = pressed(task, KEY_RIGHT, drop=drop)
        np.testing.assert_allclose(pilot.action(10.1), [[-drop / 2, drop / 2 / k]])
        left, right = rotors(task, pilot, 10.1)
        assert left == pytest.approx(1.0, abs=1e-12) and right == pytest.approx(1.0 - drop)
    np.testing.assert_allclose(pressed(task, KEY_LEFT, drop=2.0 * k).action(10.1), [[-k, -1.0]])
    # the default turns as hard as the paper's DQN tilt: rotors 0.0012 apart in the paper's units
    left, right = rotors(task, pressed(task, KEY_LEFT), 10.1)
    assert (right - left) * 0.04 == pytest.approx(0.0012)


def test_turn_left_tilts_the_drone_to_the_left(task):
    """Lowering the left rotor rolls the drone so its thrust points left: it drifts to -x."""
    task.reset()
    pilot = KeyboardPilot(differential=task.p.differential, hold_seconds=0.3)
    pilot.press(KEY_LEFT, 0.0)
    for i in range(12):
        task.step(pilot.action(i / 12))
    assert task.qpos[0, 0] < 0.0


def test_the_hold_ends_at_hover_and_repeats_extend_it():
    pilot = KeyboardPilot(hold_seconds=0.25)
    np.testing.assert_array_equal(pilot.action(0.0), [[0.0, 0.0]])  # no key: hover
    assert pilot.action(0.0).shape == (1, 2)
    pilot.press(KEY_UP, 1.0)
    assert pilot.action(1.0)[0, 0] == 1.0 and pilot.action(1.24)[0, 0] == 1.0
    np.testing.assert_array_equal(pilot.action(1.25), [[0.0, 0.0]])
    pilot.press(KEY_UP, 2.0)
    pilot.press(KEY_UP, 2.2)  # a second tap (or auto repeat) extends the hold to 0.25 s after it
    assert pilot.action(2.4)[0, 0] == 1.0 and pilot.active(2.4) == ["up"]
    np.testing.assert_array_equal(pilot.action(2.46), [[0.0, 0.0]])
    pilot.press(KEY_UP, 3.0)
    pilot.press(KEY_UP, 2.9)  # a late-reported earlier press never shortens the hold
    assert pilot.action(3.2)[0, 0] == 1.0
    assert KeyboardPilot(hold_seconds=1.0).press(KEY_LEFT, 0.0)
    long = KeyboardPilot(hold_seconds=1.0)
    long.press(KEY_LEFT, 0.0)
    assert long.action(0.9)[0, 1] == pytest.approx(-0.2) and long.action(1.0)[0, 1] == 0.0


def test_wasd_aliases_and_other_keys():
    for arrow, letter in ((KEY_UP, KEY_W), (KEY_DOWN, KEY_S), (KEY_LEFT, KEY_A), (KEY_RIGHT, KEY_D)):
        a, b = KeyboardPilot(), KeyboardPilot()
        assert a.press(arrow, 0.0) and b.press(letter, 0.0)
        np.testing.assert_array_equal(a.action(0.1), b.action(0.1))
        assert np.any(a.action(0.1) != 0.0)
    other = KeyboardPilot()
    assert not other.press(32, 0.0) and not other.press(ord("Q"), 0.0)  # space, Q: not flight keys
    np.testing.assert_array_equal(other.action(0.1), [[0.0, 0.0]])


def test_keys_combine_and_opposites_cancel():
    pilot = KeyboardPilot(differential=0.003, climb=0.5, drop=0.15)
    pilot.press(KEY_UP, 0.0)
    pilot.press(KEY_LEFT, 0.0)  # climb while the left rotor gives way: left 1.5 - 0.15, right 1.5
    np.testing.assert_allclose(pilot.action(0.1), [[0.5 - 0.075, -1.0]])
    pilot.press(KEY_DOWN, 0.1)  # ends the UP hold
    pilot.press(KEY_RIGHT, 0.1)  # ends the LEFT hold
    assert pilot.active(0.2) == ["down", "right"]
    np.testing.assert_allclose(pilot.action(0.2), [[-0.5 - 0.075, 1.0]])
    clamped = KeyboardPilot()
    clamped.press(KEY_DOWN, 0.0)
    clamped.press(KEY_LEFT, 0.0)
    a = clamped.action(0.1)
    assert np.all(np.abs(a) <= 1.0) and a[0, 0] == -1.0


def test_bad_settings_are_refused():
    for kw in ({"hold_seconds": 0.0}, {"climb": 1.5}, {"climb": 0.0}, {"drop": 0.2}, {"drop": -0.1}):
        with pytest.raises(ConfigError):
            KeyboardPilot(differential=0.003, **kw)
    with pytest.raises(ConfigError, match="at most"):
        KeyboardPilot(differential=0.0006, drop=0.05)  # more than d = 0.0006 lets one rotor alone drop


@pytest.mark.slow
def test_play_without_a_display_exits_2_in_one_line():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = subprocess.run(
        [sys.executable, "launch/play.py"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "display" in lines[0] and "xvfb" in lines[0].lower()
