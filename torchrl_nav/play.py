"""The human pilot's game behind launch/play.py: one 100-s drone2d balloon game from the keyboard.

The task runs one game-mode simulation (seed 1000 by default, so the human meets
the evaluation's first balloon sequence) in real time, one env step (5 frames,
1/12 s) per tick.  After each step simulation 0's state is copied into the
MjData of MuJoCo's passive viewer, which draws it; the viewer's key presses go
to a ``KeyboardPilot`` (torchrl_nav/tasks/drone2d/keyboard.py).  Score, time left and
the acting keys are drawn as overlay text.

Keys: the arrows (W/S/A/D work too, but in MuJoCo's window W and S also switch its
wireframe and shadow rendering, shortcuts of the viewer that cannot be turned off).
The viewer reports presses and auto repeat but no releases, so each press acts
for ``hold_seconds`` (see the pilot).

Without a display the command stops before opening anything, in one sentence,
with exit code 2 (as every config error of the launch scripts does).
"""

from __future__ import annotations

import os
import re
import sys
import threading
import time

from omegaconf import DictConfig

from torchrl_nav.app import check_group_overrides, fail
from torchrl_nav.errors import ConfigError
from torchrl_nav.paths import CONF_DIR

NO_DISPLAY = (
    "the keyboard game needs a display: run it in a desktop session, or under a virtual "
    "X server with `xvfb-run -a python launch/play.py`"
)
OPEN_TIMEOUT_S = 30.0  # the viewer window should be up well within this


def display_available(environ=None) -> bool:
    environ = os.environ if environ is None else environ
    return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))


def _fail_now(message: str) -> None:
    """``fail`` for after the viewer's thread may have started: skip the exit handlers it left."""
    print(f"error: {message}", file=sys.stderr, flush=True)
    sys.stdout.flush()
    os._exit(2)


def _probe_glfw() -> str | None:
    """Why GLFW cannot start here, or None when it can (then left as it was)."""
    try:
        import glfw
    except ImportError:
        return "the Python package glfw is not installed"
    glfw.ERROR_REPORTING = "raise"
    try:
        ok = glfw.init()
    except Exception as err:  # glfw.GLFWError: "(65550) b'X11: Failed to open display :0'"
        text = str(err).strip()
        match = re.search(r"b'(.*)'", text)
        return (match.group(1) if match else text.splitlines()[0] if text else "") or "GLFW could not start"
    finally:
        glfw.ERROR_REPORTING = "ignore"  # no warnings from the viewer's thread on stderr
    if not ok:
        return "GLFW could not start"
    glfw.terminate()  # the viewer initialises GLFW again in its own thread
    return None


def open_viewer(model, data, key_callback, show_ui: bool):
    """``mujoco.viewer.launch_passive`` with a guard: if the window cannot open (the error then
    ends the viewer's thread and launch_passive would wait forever) stop with one sentence."""
    reason = _probe_glfw()
    if reason is not None:
        fail(f"{NO_DISPLAY} (the viewer could not start: {reason})")
    try:
        import mujoco.viewer
    except (ImportError, RuntimeError) as err:
        fail(f"{NO_DISPLAY} (mujoco.viewer could not load: {str(err).strip().splitlines()[0]})")

    opened: dict = {}
    errors: list[BaseException] = []
    default_hook = threading.excepthook

    def hook(args):  # an error in the viewer's thread while opening: keep it for the message
        errors.append(args.exc_value)

    def opener():
        opened["viewer"] = mujoco.viewer.launch_passive(
            model, data, key_callback=key_callback, show_left_ui=show_ui, show_right_ui=show_ui
        )

    threading.excepthook = hook
    try:
        thread = threading.Thread(target=opener, daemon=True)
        thread.start()
        deadline = time.monotonic() + OPEN_TIMEOUT_S
        while "viewer" not in opened and not errors and time.monotonic() < deadline:
            thread.join(0.05)
    finally:
        threading.excepthook = default_hook
    if "viewer" not in opened:
        why = (
            (str(errors[0]).strip().splitlines() or ["unknown error"])[0]
            if errors
            else f"no window after {OPEN_TIMEOUT_S:.0f} s"
        )
        _fail_now(f"{NO_DISPLAY} (the viewer window did not open: {why})")
    return opened["viewer"]


def _overlay(viewer, lines_left: list[tuple[str, str]], help_text: str) -> None:
    import mujoco

    titles = "\n".join(t for t, _ in lines_left)
    values = "\n".join(v for _, v in lines_left)
    viewer.set_texts(
        [
            (mujoco.mjtFontScale.mjFONTSCALE_200, mujoco.mjtGridPos.mjGRID_TOPLEFT, titles, values),
            (mujoco.mjtFontScale.mjFONTSCALE_100, mujoco.mjtGridPos.mjGRID_BOTTOMLEFT, help_text, ""),
        ]
    )


def play_main(cfg: DictConfig) -> int | None:
    from torchrl_nav.config import check_env
    from torchrl_nav.tasks.drone2d.keyboard import HELP, KeyboardPilot
    from torchrl_nav.tasks.drone2d.task import PAPER_HOVER

    env_name = cfg.env.get("name")
    if env_name != "drone2d":
        fail(f"env.name={env_name!r} has no human pilot: only drone2d has one (python launch/play.py env=drone2d)")
    try:
        check_env(cfg.env)
        drop = cfg.drop if cfg.drop is not None else 2.0 * cfg.env.discrete_differential / PAPER_HOVER
        pilot = KeyboardPilot(
            differential=cfg.env.differential, hold_seconds=cfg.hold_seconds, climb=cfg.climb, drop=drop
        )
        for key in ("countdown_seconds", "end_seconds"):
            if not cfg[key] >= 0:
                raise ConfigError(key, cfg[key], "it must be >= 0 seconds")
    except ConfigError as err:
        fail(str(err))
    if not display_available():
        fail(NO_DISPLAY)

    import mujoco

    from torchrl_nav.envs.builder import make_task, plain_mapping

    task = make_task({**plain_mapping(cfg.env), "mode": "game"}, 1, int(cfg.seed), nthread=1)
    model = task.model
    data = mujoco.MjData(model)
    task.reset()
    task.batch.get_data(0, data)
    mujoco.mj_forward(model, data)

    clock = time.monotonic
    viewer = open_viewer(model, data, lambda key: pilot.press(key, clock()), bool(cfg.show_ui))
    with viewer.lock():
        viewer.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        viewer.cam.lookat[:] = (0.0, 0.0, 0.0)
        viewer.cam.azimuth, viewer.cam.elevation = 90.0, 0.0  # look along +y at the x-z plane
        viewer.cam.distance = float(cfg.camera_distance)

    step_s = task.frame_skip * model.opt.timestep  # 1/12 s
    game_s = task.max_steps * step_s
    print(f"drone2d balloon game, seed {cfg.seed}: {game_s:.0f} s; {HELP}", flush=True)

    start = clock() + float(cfg.countdown_seconds)
    while viewer.is_running() and clock() < start:  # get ready: the drone hovers at the start
        _overlay(
            viewer, [("Get ready", f"{start - clock():.0f}"), ("Score", "0"), ("Time left", f"{game_s:.0f} s")], HELP
        )
        viewer.sync()
        time.sleep(0.05)
    pilot.release_all()  # keys pressed during the countdown do not carry into the game

    score, steps, out = 0, 0, False
    while viewer.is_running() and steps < task.max_steps:
        action = pilot.action(clock())
        result = task.step(action)
        steps += 1
        score = int(result.info["score"][0])
        out = bool(task.scene_state()["out"][0])
        with viewer.lock():
            task.batch.get_data(0, data)
            mujoco.mj_forward(model, data)
        keys = " ".join(pilot.active(clock())).upper() or "-"
        _overlay(
            viewer,
            [
                ("Score", str(score)),
                ("Time left", f"{game_s - steps * step_s:.1f} s"),
                ("Keys", keys),
                ("Drone", "OUT (respawn)" if out else "flying"),
            ],
            HELP,
        )
        viewer.sync()
        if result.truncated[0]:
            break
        delay = start + steps * step_s - clock()
        if delay > 0:
            time.sleep(delay)

    if steps >= task.max_steps:
        print(f"final score: {score} balloons in {game_s:.0f} s", flush=True)
        end = clock() + float(cfg.end_seconds)
        while viewer.is_running() and clock() < end:
            _overlay(viewer, [("Game over", ""), ("Score", str(score))], "close the window to quit")
            viewer.sync()
            time.sleep(0.05)
    else:
        print(f"game stopped after {steps * step_s:.1f} s (window closed): score {score} balloons", flush=True)
    viewer.close()
    return score


def play_cli() -> None:
    """``python launch/play.py ...`` and the ``torchrl-nav-play`` console script."""
    import hydra

    check_group_overrides(sys.argv[1:])
    hydra.main(version_base=None, config_path=str(CONF_DIR), config_name="play")(play_main)()
