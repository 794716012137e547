"""A human pilot for drone2d: arrow keys (or W/S/A/D) to the task's (a0, a1) action.

The paper's human flies from the keyboard: "up/down change both rotors,
left/right lower one rotor".  This module holds only the mapping and the key
timing, with no window, so it can be tested headless; ``torchrl_nav/play.py``
feeds it the key presses of MuJoCo's passive viewer.

Thrust formula of the task (``Drone2DTask.thrusts``), with H the hover thrust
per rotor and k = d / 0.04 (d the env's ``differential``, 0.04 the paper's hover):

    Tl = H (1 + a0) + H k a1,        Tr = H (1 + a0) - H k a1.

Write each rotor's thrust as a change from hover, Tl = H (1 + dl) and
Tr = H (1 + dr).  Inverting the formula gives

    a0 = (dl + dr) / 2,              a1 = (dl - dr) / (2 k).

The keys set dl and dr:

* UP (or W):    dl = dr = +climb           -> a0 = +climb, a1 = 0
* DOWN (or S):  dl = dr = -climb           -> a0 = -climb, a1 = 0
* LEFT (or A):  dl = -drop, dr = 0         -> a0 = -drop / 2, a1 = -drop / (2 k)
* RIGHT (or D): dl = 0, dr = -drop         -> a0 = -drop / 2, a1 = +drop / (2 k)

so LEFT lowers the left rotor alone and leaves the right one at hover (and
RIGHT the mirror).  ``climb`` and ``drop`` are fractions of hover.  The default
climb of 1 is the paper's DQN "up" and "down" actions (twice hover, and zero).
The default drop, 3 % of hover (0.0012 in the paper's units), turns the drone
as hard as the paper's DQN tilt actions (0.0406, 0.0394) do, whose rotors differ
by the same 0.0012: with d = 0.003 (k = 0.075) that is LEFT = (-0.015, -0.2)
and RIGHT = (-0.015, +0.2).  The game has no angular damping, so the drone keeps
the spin a turn gave it until the other key takes it back; a 0.25-s tap at this
drop leaves it turning at about 27 deg/s.  |a1| <= 1 caps the drop of one rotor at
2 k of hover (15 % for d = 0.003, where LEFT = (-k, -1); 3 % for d = 0.0006);
a larger drop cannot lower one rotor alone and is refused.

Keys held together add up in (dl, dr) (UP and LEFT: climb while the left rotor
gives way), and the result is clamped to [-1, 1]; only DOWN together with a
turn can reach the clamp (when climb > 1 - drop / 2, as with the default climb).
Opposite keys do not add: pressing DOWN ends an UP hold and LEFT ends a RIGHT
hold (the last press wins).

Timing.  MuJoCo's passive viewer reports key presses (and the keyboard's auto
repeat while a key is held) but never releases, so a press acts for
``hold_seconds`` and then the rotors return to hover.  A further press of the
same key (a tap, or auto repeat) extends the hold to ``hold_seconds`` after
that press.  Times are plain seconds of any clock the caller uses throughout.
"""

from __future__ import annotations

import threading

import numpy as np

from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks.drone2d.task import PAPER_HOVER

# GLFW key codes (what mujoco.viewer's key_callback receives)
KEY_RIGHT, KEY_LEFT, KEY_DOWN, KEY_UP = 262, 263, 264, 265
KEY_A, KEY_D, KEY_S, KEY_W = 65, 68, 83, 87

KEYMAP = {
    KEY_UP: "up",
    KEY_W: "up",
    KEY_DOWN: "down",
    KEY_S: "down",
    KEY_LEFT: "left",
    KEY_A: "left",
    KEY_RIGHT: "right",
    KEY_D: "right",
}
OPPOSITE = {"up": "down", "down": "up", "left": "right", "right": "left"}
COMMANDS = ("up", "down", "left", "right")
# the paper's DQN tilt actions (0.0406, 0.0394) differ by 2 x 0.0006: the same turn from one rotor
DQN_TILT_DROP = 2 * 0.0006 / PAPER_HOVER  # 0.03 of hover

HELP = "UP/W: both rotors up   DOWN/S: both down   LEFT/A: left rotor down   RIGHT/D: right rotor down"


class KeyboardPilot:
    """Maps key presses to drone2d's (a0, a1) action; thread-safe (the viewer calls ``press``
    from its own thread).

    differential: the env's d (paper: 0.003); hold_seconds: how long one press acts;
    climb: UP/DOWN change of both rotors, as a fraction of hover (0 < climb <= 1);
    drop: LEFT/RIGHT drop of one rotor, as a fraction of hover (default: the DQN tilt's
    3 %; at most 2 d / 0.04).
    """

    def __init__(
        self, differential: float = 0.003, hold_seconds: float = 0.25, climb: float = 1.0, drop: float = DQN_TILT_DROP
    ):
        if not differential > 0:
            raise ConfigError("env.differential", differential, "the keyboard pilot needs d > 0")
        if not hold_seconds > 0:
            raise ConfigError("hold_seconds", hold_seconds, "it must be > 0 seconds")
        if not 0 < climb <= 1:
            raise ConfigError("climb", climb, "it must lie in (0, 1] (a fraction of hover thrust; a0 is capped at 1)")
        self.k = differential / PAPER_HOVER
        max_drop = 2.0 * self.k
        if not 0 < drop <= max_drop + 1e-12:
            raise ConfigError(
                "drop",
                drop,
                f"it must lie in (0, {max_drop:.4g}]: with d = {differential:g}, "
                f"|a1| <= 1 lets one rotor alone drop by at most 2 d / 0.04 of hover",
            )
        self.hold_seconds = float(hold_seconds)
        self.climb = float(climb)
        self.drop = float(drop)
        self._until = dict.fromkeys(COMMANDS, -np.inf)
        self._lock = threading.Lock()

    def press(self, keycode: int, now_seconds: float) -> bool:
        """Register a key press at ``now_seconds``; False for a key that does not fly the drone."""
        command = KEYMAP.get(int(keycode))
        if command is None:
            return False
        with self._lock:
            self._until[command] = max(self._until[command], now_seconds + self.hold_seconds)
            self._until[OPPOSITE[command]] = -np.inf
        return True

    def active(self, now_seconds: float) -> list[str]:
        """The commands acting at ``now_seconds`` (up, down, left, right)."""
        with self._lock:
            return [c for c in COMMANDS if self._until[c] > now_seconds]

    def release_all(self) -> None:
        with self._lock:
            self._until = dict.fromkeys(COMMANDS, -np.inf)

    def action(self, now_seconds: float) -> np.ndarray:
        """The (1, 2) action (a0, a1) for the keys acting at ``now_seconds``; hover is (0, 0)."""
        on = set(self.active(now_seconds))
        common = self.climb * (("up" in on) - ("down" in on))
        dl = common - self.drop * ("left" in on)
        dr = common - self.drop * ("right" in on)
        a0 = 0.5 * (dl + dr)
        a1 = (dl - dr) / (2.0 * self.k)
        return np.clip(np.array([[a0, a1]], np.float64), -1.0, 1.0)
