"""Camera images of many simulations from one OpenGL context (MuJoCo's renderer, headless).

``BatchRenderer.render`` draws the simulations one after another into one small offscreen
framebuffer and reads each image back: one GL context, one MuJoCo rendering context and
one scene for the whole batch, and no per-call set-up.  We also tried drawing every
simulation into its own tile of one large framebuffer with a single read-back per batch;
on Mesa's llvmpipe (``MUJOCO_GL=egl`` here) that was 7% (48 px) to 24% (84 px) slower than
reading each small image back (benchmarks/kuka_throughput.py measures both, and
``mujoco.Renderer`` as the reference, which is within a few % of this).  What does matter
on a software rasteriser is the tessellation of spheres, capsules and boxes
(``<visual><quality>`` in the MJCF): kuka_iiwa.xml's coarse settings render 3.3x as many
frames per second as MuJoCo's defaults at 48 and at 84 px.

A simulation's state reaches the renderer as its ``qpos`` (one MjData is reused: its
kinematics are recomputed per image) plus optional per-simulation model fields
(``overrides``), e.g. the object shapes of kuka_grasp's slots.  The camera is a free
camera (look-at point, distance, azimuth, elevation) per simulation, so that a small
per-episode perturbation costs nothing; ``free_camera_of`` converts a model camera.
"""

from __future__ import annotations

import math
import os
import sys

import mujoco
import numpy as np

from torchrl_nav.sim.portable_math import dot


def _gl_context(width: int, height: int):
    """An offscreen OpenGL context from the backend MUJOCO_GL names now (MuJoCo itself reads it
    only when it is imported, which may be before a test or a script set it); EGL when nothing
    is named and there is no display (glfw, MuJoCo's default, needs one)."""
    backend = os.environ.get("MUJOCO_GL", "").lower()
    if not backend and not os.environ.get("DISPLAY") and sys.platform.startswith("linux"):
        backend = "egl"
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        GLContext = mujoco.GLContext
    return GLContext(width, height)


def free_camera_of(model: mujoco.MjModel, camera: str, towards: np.ndarray) -> dict[str, np.ndarray]:
    """The free-camera parameters (lookat, distance, azimuth, elevation in degrees) that see what
    the model's fixed camera ``camera`` sees, looking at the point of its axis nearest ``towards``
    (a perturbation of the look-at point then moves the view about that point).  Only cameras
    without roll (a horizontal image x axis) convert exactly."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = model.camera(camera).id
    pos, mat = data.cam_xpos[cam].copy(), data.cam_xmat[cam].reshape(3, 3)
    forward = -mat[:, 2]
    distance = float(dot(np.asarray(towards, np.float64) - pos, forward))
    return {
        "lookat": pos + forward * distance,
        "distance": np.float64(distance),
        "azimuth": np.float64(math.degrees(math.atan2(forward[1], forward[0]))),
        "elevation": np.float64(math.degrees(math.asin(np.clip(forward[2], -1.0, 1.0)))),
    }


class BatchRenderer:
    """RGB images (m, 3, height, width) uint8 of any number of simulations of ``model``."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int, geomgroups=(0, 1, 2)):
        self.width, self.height = int(width), int(height)
        self.model = model.__copy__()  # the renderer's own copy: overrides are written into it
        self.model.vis.global_.offwidth = self.width
        self.model.vis.global_.offheight = self.height
        self.data = mujoco.MjData(self.model)
        self.gl = _gl_context(self.width, self.height)
        self.gl.make_current()
        self.context = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.context)
        self.scene = mujoco.MjvScene(self.model, maxgeom=max(1000, 2 * self.model.ngeom))
        for flag in (
            mujoco.mjtRndFlag.mjRND_SHADOW,
            mujoco.mjtRndFlag.mjRND_REFLECTION,
            mujoco.mjtRndFlag.mjRND_SKYBOX,
        ):
            self.scene.flags[flag] = 0  # not visible at these sizes, and each costs a pass
        self.option = mujoco.MjvOption()
        self.option.geomgroup[:] = 0
        self.option.geomgroup[list(geomgroups)] = 1
        self.option.sitegroup[:] = 0
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.perturb = mujoco.MjvPerturb()
        self.viewport = mujoco.MjrRect(0, 0, self.width, self.height)
        self._pixels = np.zeros((self.height, self.width, 3), np.uint8)

    def render(
        self,
        qpos: np.ndarray,
        camera: dict[str, np.ndarray],
        overrides: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """Images of ``len(qpos)`` simulations.

        Args:
            qpos: (m, nq) joint positions, one row per image.
            camera: free-camera ``lookat`` (m, 3) or (3,), ``distance``, ``azimuth``, ``elevation``
                (degrees), each (m,) or a scalar.
            overrides: model field name -> (indices, values (m, len(indices), ...)): row i is drawn
                with ``model.<field>[indices] = values[i]``.
            out: (m, 3, height, width) uint8 to write into.
        """
        m = len(qpos)
        out = np.empty((m, 3, self.height, self.width), np.uint8) if out is None else out
        cam = {
            k: np.broadcast_to(np.asarray(v, np.float64), (m, 3) if k == "lookat" else (m,)) for k, v in camera.items()
        }
        overrides = overrides or {}
        fields = {name: getattr(self.model, name) for name in overrides}
        self.gl.make_current()
        for i in range(m):
            for name, (idx, values) in overrides.items():
                fields[name][idx] = values[i]
            self.data.qpos[:] = qpos[i]
            mujoco.mj_kinematics(self.model, self.data)
            mujoco.mj_camlight(self.model, self.data)
            self.camera.lookat[:] = cam["lookat"][i]
            self.camera.distance = cam["distance"][i]
            self.camera.azimuth = cam["azimuth"][i]
            self.camera.elevation = cam["elevation"][i]
            mujoco.mjv_updateScene(
                self.model, self.data, self.option, self.perturb, self.camera, mujoco.mjtCatBit.mjCAT_ALL, self.scene
            )
            mujoco.mjr_render(self.viewport, self.scene, self.context)
            mujoco.mjr_readPixels(self._pixels, None, self.viewport, self.context)
            out[i] = self._pixels[::-1].transpose(2, 0, 1)  # GL rows count from the bottom; channels first
        return out

    def close(self) -> None:
        if getattr(self, "gl", None) is not None:
            # OpenGL frees names in whichever context is current: a renderer dropped (or collected) while
            # another renderer's context was current deleted that one's framebuffer and textures, and its
            # images came out wrong from then on.  Free ours in our own context, then restore the other.
            with self.gl.as_current():
                self.context.free()
            self.gl.free()
            self.gl = None

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: GL may already be gone
            pass
