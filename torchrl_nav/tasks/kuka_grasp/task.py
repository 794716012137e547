"""kuka_grasp: top-down vision grasping of diverse objects with a KUKA-iiwa-like arm
(docs/papers/kuka_grasp.md, after PyBullet's KukaDiverseObjectEnv).

An episode: 5 objects, drawn with replacement from the split's shapes (900 for training,
100 held out for testing; kuka_objects.py), are dropped at random poses into the tray
and settle (physics stepped in the batch).  The gripper starts 0.58 m above the tray
floor, pointing down.  Each step, the action (dx, dy, d_angle) in [-1, 1]^3 moves the end
effector by 0.06 (dx, dy) m and turns the wrist by 0.25 d_angle rad, while it descends by
0.06 m on its own (the paper's "height hack"); inverse kinematics (kuka_ik.py) turns the
pose into joint targets for the arm's position servos, held for 1/3 s (80 substeps of
1/240 s).  When the end effector (the palm's underside, ``ee``) reaches 0.1 m above the
floor, or at the 8th step, the gripper closes and lifts (scripted) and the episode ends:
reward 1 if an object's centre ends more than 0.2 m above the floor, else 0.

The discrete variant has the paper's 7 actions: no-op, +-dx, +-dy, +-d_angle.

Observation: ``observation`` is the tray camera's RGB image, uint8 (3, H, W) channels
first with H = W = ``image_size`` (48, or 84 for PPOv1+), or (1, H, W) with
``grayscale`` (the paper's DQN input).  Every simulation of the batch is rendered
headless through one renderer (batch_render.py); an agent divides by 255.

Baselines (``python -m torchrl_nav.tasks.kuka_grasp.grasp_oracle``): the privileged-state oracle
lifts an object in ~97% of episodes, uniformly random actions in ~22% (the paper's
PyBullet env: 20-30%), on training and test shapes alike.

Simplified against PyBullet's env: heights are measured from the tray floor (PyBullet's
0.1 m trigger and 0.2 m lift threshold are world heights of its scene), the objects come
from our own generator, the gripper's start pose is fixed, and the camera's per-episode
perturbation (``camera_jitter``) is off by default.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np

from torchrl_nav.envs.task import MJCF_DIR, MujocoTask, load_mjcf
from torchrl_nav.errors import ConfigError
from torchrl_nav.schema import Choice, Int, Key, non_negative, positive
from torchrl_nav.sim.batch_render import BatchRenderer, free_camera_of
from torchrl_nav.tasks.kuka_grasp.ik import ARM_JOINTS, ArmIK, ArmPose
from torchrl_nav.tasks.kuka_grasp.mjcf import (
    GEOM_FIELDS,
    SLOTS,
    ShapeLibrary,
    build_grasp_model,
    slot_bodies,
    slot_geoms,
    write_shapes,
)
from torchrl_nav.tasks.kuka_grasp.objects import make_shape, split_indices

FINGER_OPEN, FINGER_CLOSED = 0.0, 0.04  # finger servo targets (m): jaw 0.09 m open, 0.01 m closed
START_POSTURE = np.array([0.0, 0.45, 0.0, 1.4, 0.0, 1.28, 0.0])  # elbow up, gripper down: the IK's seed
DROP_CANDIDATES = 8  # positions tried per object for the drop (the one with most room wins)
_TIME = int(mujoco.mjtState.mjSTATE_TIME)  # the cheapest thing a rollout can record
GRAY = np.array([0.299, 0.587, 0.114])  # ITU-R 601 luma weights
_LIBRARIES: dict[tuple, ShapeLibrary] = {}  # built once per process and split (shapes are pure functions)
# the MJCF's serial chain, base to flange; the scene draws it through their origins (the joints' too)
ARM_BODIES = ("iiwa_base", "link1", "link2", "link3", "link4", "link5", "link6", "link7", "gripper")
FINGER_GEOMS = ("finger_left", "finger_right")  # the jaw's two box pads


@dataclass
class KukaGraspParams:
    object_split: str = "train"  # train | test: which shapes the episodes draw (disjoint by index)
    num_shapes: int = 1000  # shapes of the family (paper: 1000)
    test_shapes: int = 100  # the last ones are held out for testing (paper: 100)
    shape_seed: int = 0  # the family: shape i is a pure function of (shape_seed, i)
    max_steps: int = 8  # paper: at most 8 steps
    ctrl_dt: float = 1.0 / 3.0  # s per action (paper: 80 substeps of 1/240 s)
    move_step: float = 0.06  # m of end-effector motion per unit action (paper: 0.06)
    rotate_step: float = 0.25  # rad of wrist rotation per unit action (paper: 0.25)
    descent: float = 0.06  # m the end effector descends by itself each step (paper: 0.06)
    start_height: float = 0.58  # m of the end effector above the tray floor at the start
    grasp_height: float = 0.1  # m: at or below this the gripper closes and lifts (paper: 0.1)
    lift_height: float = 0.2  # m: an object's centre above this after the lift = success (paper: 0.2)
    lift_to: float = 0.45  # m: the end effector rises to this height in the scripted lift
    close_seconds: float = 0.3  # s to close the fingers
    lift_seconds: float = 0.6  # s to lift, then 0.2 s of holding before the check
    workspace_half: float = 0.12  # m: the end effector stays within +-this of the tray centre
    max_yaw: float = 1.5708  # rad: the wrist angle stays within +-this (the jaw is symmetric)
    drop_half: float = 0.08  # m: objects are dropped within +-this of the tray centre (random
    # actions then succeed in ~22% of episodes; the paper's env: 20-30%)
    drop_spacing: float = 0.02  # m of air between the bounding spheres of objects stacked for the drop
    settle_seconds: float = 0.8  # s of physics after the drop
    image_size: int = 48  # px, square (paper: 48; PPOv1 and later: 84)
    grayscale: bool = False  # one luma channel (the paper's DQN)
    camera_jitter: float = 0.0  # m, per-episode random offset of the camera's look-at point (0: fixed)
    camera_jitter_deg: float = 0.0  # deg, per-episode random change of azimuth and elevation
    limits: ClassVar[dict[str, Key]] = {
        "num_shapes": Int(ge=2),
        "test_shapes": Int(ge=1),
        "shape_seed": Int(ge=0),
        "max_steps": Int(ge=1),
        "image_size": Int(ge=16, le=256),  # pixels
        "object_split": Choice("train", "test"),
        **positive(
            "ctrl_dt",
            "move_step",
            "rotate_step",
            "descent",
            "start_height",
            "grasp_height",
            "lift_height",
            "lift_to",
            "close_seconds",
            "lift_seconds",
            "workspace_half",
            "max_yaw",
            "settle_seconds",
            "drop_spacing",
        ),
        **non_negative("drop_half", "camera_jitter", "camera_jitter_deg"),
    }


def _library(p: KukaGraspParams) -> ShapeLibrary:
    key = (p.shape_seed, p.num_shapes, p.test_shapes, p.object_split)
    if key not in _LIBRARIES:
        ids = split_indices(p.object_split, p.num_shapes, p.test_shapes)
        _LIBRARIES[key] = ShapeLibrary.build([make_shape(int(i), p.shape_seed) for i in ids])
    return _LIBRARIES[key]


def check_kuka_params(p: KukaGraspParams) -> None:
    # (each number's type and range is declared in KukaGraspParams.limits; here, what relates them)
    if p.test_shapes >= p.num_shapes:
        raise ConfigError(
            "env.test_shapes", p.test_shapes, f"it must be an integer in [1, num_shapes = {p.num_shapes})"
        )
    if not 0 < p.grasp_height < p.start_height <= 0.6:
        raise ConfigError(
            "env.start_height",
            p.start_height,
            f"it must exceed grasp_height = {p.grasp_height} > 0 and be at most 0.6 m (the arm's reach over the tray)",
        )
    if not p.lift_height < p.lift_to <= 0.6:
        raise ConfigError(
            "env.lift_to", p.lift_to, f"it must exceed lift_height = {p.lift_height} and be at most 0.6 m"
        )
    for key, limit in (("workspace_half", 0.14), ("drop_half", 0.12)):
        if getattr(p, key) > limit:
            raise ConfigError(f"env.{key}", getattr(p, key), f"it must keep inside the tray (at most {limit} m)")


def _random_quats(u: np.ndarray) -> np.ndarray:
    """(..., 4) uniform random unit quaternions (w, x, y, z) from (..., 3) uniforms (Shoemake)."""
    a, b, c = u[..., 0], 2 * np.pi * u[..., 1], 2 * np.pi * u[..., 2]
    s1, s2 = np.sqrt(1 - a), np.sqrt(a)
    return np.stack([s2 * np.cos(c), s1 * np.sin(b), s1 * np.cos(b), s2 * np.sin(c)], axis=-1)


def _spread(candidates: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """(m, k, 2): for each object in turn, the candidate position (of (m, k, c, 2)) farthest from
    the bounding spheres of the objects placed before it, so that few need stacking."""
    m, k = radius.shape
    xy = candidates[:, :, 0].copy()
    for j in range(1, k):
        gap = np.linalg.norm(candidates[:, j, :, None] - xy[:, None, :j], axis=-1) - radius[:, None, :j]
        best = gap.min(axis=2).argmax(axis=1)
        xy[:, j] = candidates[np.arange(m), j, best]
    return xy


def _drop_heights(xy: np.ndarray, radius: np.ndarray, floor: float, gap: float) -> np.ndarray:
    """(m, k) drop heights of objects at ``xy`` (m, k, 2) with bounding ``radius`` (m, k): each just
    above the floor, or ``gap`` above the bounding sphere of an earlier object it would overlap.
    Low drops keep impacts slow (a thin object falling fast can tunnel through the floor)."""
    z = floor + radius.copy()
    for k in range(1, xy.shape[1]):
        reach = np.linalg.norm(xy[:, :k] - xy[:, k : k + 1], axis=-1) < radius[:, :k] + radius[:, k : k + 1] + gap
        above = np.where(reach, z[:, :k] + radius[:, :k] + radius[:, k : k + 1] + gap, 0.0)
        z[:, k] = np.maximum(z[:, k], above.max(axis=1))
    return z


class KukaGraspTask(MujocoTask):
    name = "kuka_grasp"
    params_cls = KukaGraspParams
    action_dim = 3
    # the paper's discrete set: no-op, +-dx, +-dy, +-d_angle (unit steps of the continuous action)
    discrete_actions = np.array(
        [[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], np.float64
    )
    forward_on_reset = False  # the reset settles the objects itself; images are rendered from qpos
    info_keys = {"success": bool, "grasp_attempt": bool, "object_height": float, "ee_error": float}
    headline_metric = "success"
    eval_params = {"object_split": "test"}  # the paper's test: held-out shapes

    def check_params(self, p: KukaGraspParams) -> None:
        check_kuka_params(p)

    def __init__(
        self,
        params: KukaGraspParams,
        num_envs: int,
        seed: int = 0,
        nthread: int = 0,
        env_offset: int = 0,
        action_mode: str = "continuous",
        mjcf: str = "kuka_iiwa.xml",
        env_ids: np.ndarray | None = None,
    ):
        self.check_params(params)
        self.p = p = params
        arm = load_mjcf(mjcf)  # a clear error for a missing or malformed file
        self.library = _library(p)
        self.mjcf_path = mjcf if str(mjcf).startswith("/") else MJCF_DIR / mjcf
        model = build_grasp_model(self.mjcf_path, self.library)
        self.slot_geom = slot_geoms(model)  # (5, PARTS)
        self.slot_body = slot_bodies(model)  # (5,)
        model.geom_sameframe[self.slot_geom.ravel()] = 0  # slot geoms take any pose: never assume one
        self.frame_skip = max(1, round(p.ctrl_dt / model.opt.timestep))
        self.max_steps = p.max_steps
        channels = 1 if p.grayscale else 3
        self.obs_shape = (channels, p.image_size, p.image_size)
        self.obs_dtype = np.uint8
        self.obs_dim = int(np.prod(self.obs_shape))
        super().__init__(model, num_envs, seed, nthread, env_offset, action_mode, env_ids)
        n, dt = self.num_envs, model.opt.timestep
        self.close_steps = max(1, round(p.close_seconds / dt))
        self.lift_steps = max(1, round(p.lift_seconds / dt))
        self.hold_steps = max(1, round(0.2 / dt))
        self.settle_steps = max(1, round(p.settle_seconds / dt))
        self._fields = {f: self.batch.expand(f) for f in GEOM_FIELDS}
        self._inertia = self.batch.expand("body_inertia")
        self.object_qpos = np.array([model.jnt_qposadr[model.body_jntadr[b]] for b in self.slot_body])
        self.object_dof = np.array([model.jnt_dofadr[model.body_jntadr[b]] for b in self.slot_body])
        self.floor_z = float(model.site("tray_floor").pos[2] + model.body("tray").pos[2])
        self.center = model.body("tray").pos[:2].copy()
        self.ik = ArmIK(arm, n, nthread=1, rest=START_POSTURE)
        start = np.array([[*self.center, self.floor_z + p.start_height]])
        q, _ = self.ik.solve(start, np.zeros(1), START_POSTURE[None])
        self.q_start = q[0]
        self.ik.rest = self.q_start  # the null-space posture: the start's elbow-up shape
        self._ee_site = model.site("ee").id
        self.site_xpos = self.batch.bind("site_xpos")
        self._arm_bodies = np.array([model.body(b).id for b in ARM_BODIES])
        self._finger_geoms = np.array([model.geom(g).id for g in FINGER_GEOMS])
        # per-sim state of the episode
        self.shape_ids = np.zeros((n, SLOTS), np.int64)
        self.target_xy = np.tile(self.center, (n, 1))
        self.target_yaw = np.zeros(n)
        self.target_z = np.full(n, p.start_height)  # height of ee above the tray floor
        self.q_cmd = np.tile(self.q_start, (n, 1))
        # the MJCF's camera as a free camera turning about the point of its axis nearest the tray centre
        cam = free_camera_of(model, "tray_cam", towards=np.array([*self.center, self.floor_z]))
        self.camera_nominal = cam
        self.camera = {
            k: np.tile(np.asarray(v, np.float64), (n, 1) if k == "lookat" else n).astype(np.float64)
            for k, v in cam.items()
        }
        self.renderer: BatchRenderer | None = None  # made at the first image: a GL context per process that renders
        self._rgb = np.zeros((n, 3, p.image_size, p.image_size), np.uint8)
        self._image = np.zeros((n, *self.obs_shape), np.uint8)

    # ---- reset ----------------------------------------------------------------
    def _reset_sims(self, ids: np.ndarray) -> None:
        p, m = self.p, len(ids)
        for stream in ("objects", "camera"):  # episode k of env i sees the same draws whatever came before
            self.streams.restart(stream, ids, self.episodes[ids])
        draws = self.streams.uniform("objects", ids, SLOTS * (4 + 2 * DROP_CANDIDATES))
        shapes = np.minimum(
            (draws[:, :SLOTS] * len(self.library.shapes)).astype(np.int64), len(self.library.shapes) - 1
        )
        self.set_object_shapes(ids, shapes)
        quat = _random_quats(draws[:, SLOTS : 4 * SLOTS].reshape(m, SLOTS, 3))
        candidates = self.center + (draws[:, 4 * SLOTS :].reshape(m, SLOTS, DROP_CANDIDATES, 2) * 2 - 1) * p.drop_half
        radius = self.library.radius[shapes]
        xy = _spread(candidates, radius)
        z = _drop_heights(xy, radius, self.floor_z + 0.005, p.drop_spacing)
        self.qpos[ids, :ARM_JOINTS] = self.q_start
        self.qpos[ids, ARM_JOINTS : ARM_JOINTS + 2] = FINGER_OPEN
        self.place_objects(ids, np.concatenate([xy, z[:, :, None]], axis=2), quat)
        self.ctrl[ids] = np.concatenate([np.tile(self.q_start, (m, 1)), np.full((m, 2), FINGER_OPEN)], axis=1)
        self.target_xy[ids] = self.center
        self.target_yaw[ids] = 0.0
        self.target_z[ids] = p.start_height
        self.q_cmd[ids] = self.q_start
        self._jitter_camera(ids)
        try:
            self.batch.step(ids=ids, nstep=self.settle_steps)
        except mujoco.batch.SimulationError as err:
            self._sim_errors[np.asarray(err.ids, np.int64)] = True
        # a drop that blew up (MuJoCo resets such a sim and its clock) ends the episode at its first step
        dt = self.model.opt.timestep
        self._sim_errors[ids] |= np.abs(self.sim_time[ids] - self.settle_steps * dt) > 0.5 * dt
        self.sim_time[ids] = 0.0  # the episode's clock starts after the drop

    def set_object_shapes(self, ids: np.ndarray, shapes: np.ndarray) -> None:
        """Give the 5 slots of sims ``ids`` the library's shapes ``shapes`` (m, 5) (indices into the split)."""
        self.shape_ids[ids] = shapes
        write_shapes(self.batch, self._fields, self._inertia, self.library, self.slot_geom, self.slot_body, ids, shapes)

    def place_objects(self, ids: np.ndarray, pos: np.ndarray, quat: np.ndarray) -> None:
        """Put the objects of sims ``ids`` at world positions ``pos`` (m, 5, 3) (their centres of mass)
        with orientations ``quat`` (m, 5, 4), at rest."""
        adr, dof = self.object_qpos[:, None], self.object_dof[:, None]
        self.qpos[ids[:, None, None], adr + np.arange(3)] = pos
        self.qpos[ids[:, None, None], adr + np.arange(3, 7)] = quat
        self.qvel[ids[:, None, None], dof + np.arange(6)] = 0.0

    def _jitter_camera(self, ids: np.ndarray) -> None:
        u = self.streams.uniform("camera", ids, 5) * 2 - 1
        nominal = self.camera_nominal
        self.camera["lookat"][ids] = nominal["lookat"] + u[:, :3] * self.p.camera_jitter
        self.camera["azimuth"][ids] = nominal["azimuth"] + u[:, 3] * self.p.camera_jitter_deg
        self.camera["elevation"][ids] = nominal["elevation"] + u[:, 4] * self.p.camera_jitter_deg

    # ---- step -----------------------------------------------------------------
    def ee_world(self, ids: np.ndarray | None = None) -> np.ndarray:
        """(m, 3) the commanded end-effector position in the world."""
        ids = self._all if ids is None else ids
        return np.concatenate([self.target_xy[ids], self.floor_z + self.target_z[ids, None]], axis=1)

    def _control(
        self, q_from: np.ndarray, q_to: np.ndarray, fingers_from: float, fingers_to: float, ramp: int, total: int
    ) -> np.ndarray:
        """(m, total, nu) servo targets: a linear ramp over ``ramp`` substeps, then held."""
        t = np.minimum(np.arange(1, total + 1) / ramp, 1.0)[None, :, None]
        arm = q_from[:, None] + (q_to - q_from)[:, None] * t
        fingers = np.broadcast_to(fingers_from + (fingers_to - fingers_from) * t, (len(q_from), total, 2))
        return np.ascontiguousarray(np.concatenate([arm, fingers], axis=2))

    def _rollout(self, control: np.ndarray, ids: np.ndarray) -> None:
        try:
            self.batch.rollout(control.shape[1], control=control, record=(_TIME,), ids=ids)
        except mujoco.batch.SimulationError as err:
            self._sim_errors[np.asarray(err.ids, np.int64)] = True

    def _simulate(self, action: np.ndarray):
        p = self.p
        self.target_xy = np.clip(
            self.target_xy + p.move_step * action[:, :2], self.center - p.workspace_half, self.center + p.workspace_half
        )
        self.target_yaw = np.clip(self.target_yaw + p.rotate_step * action[:, 2], -p.max_yaw, p.max_yaw)
        self.target_z = np.maximum(self.target_z - p.descent, p.grasp_height)
        q_new, _ = self.ik.solve(self.ee_world(), self.target_yaw, self.q_cmd)
        ramp = max(1, int(0.6 * self.frame_skip))
        self._rollout(self._control(self.q_cmd, q_new, FINGER_OPEN, FINGER_OPEN, ramp, self.frame_skip), self._all)
        self.q_cmd = q_new
        ee_error = np.linalg.norm(self.site_xpos[:, self._ee_site] - self.ee_world(), axis=1)
        grasp = (self.target_z <= p.grasp_height + 1e-9) | (self.steps + 1 >= self.max_steps)
        ids = np.flatnonzero(grasp)
        height = np.zeros(self.num_envs)
        if len(ids):
            height[ids] = self._close_and_lift(ids)
        success = grasp & (height > p.lift_height)
        info = {"success": success, "grasp_attempt": grasp, "object_height": height, "ee_error": ee_error}
        self._last_info = info  # the scene logs each episode's outcome
        return success.astype(np.float64), grasp, info

    def _close_and_lift(self, ids: np.ndarray) -> np.ndarray:
        """The scripted grasp of sims ``ids``: close, lift, hold; returns the highest object centre
        above the tray floor (m).  The extra physics time is taken off the sims' clocks, so the
        core's divergence check still sees one step's worth."""
        p = self.p
        start = self.sim_time[ids].copy()
        q = self.q_cmd[ids]
        self._rollout(self._control(q, q, FINGER_OPEN, FINGER_CLOSED, self.close_steps, self.close_steps), ids)
        lift = np.concatenate([self.target_xy[ids], np.full((len(ids), 1), self.floor_z + p.lift_to)], axis=1)
        q_lift, _ = self.ik.solve(lift, self.target_yaw[ids], q)
        total = self.lift_steps + self.hold_steps
        self._rollout(self._control(q, q_lift, FINGER_CLOSED, FINGER_CLOSED, self.lift_steps, total), ids)
        self.q_cmd[ids] = q_lift
        extra = (self.close_steps + total) * self.model.opt.timestep
        ran = np.abs(self.sim_time[ids] - start - extra) < 0.5 * self.model.opt.timestep
        self.sim_time[ids] = np.where(ran, start, self.sim_time[ids])
        return (self.qpos[ids][:, self.object_qpos + 2] - self.floor_z).max(axis=1)

    # ---- observation ----------------------------------------------------------
    def _render(self, ids: np.ndarray) -> None:
        flat = self.slot_geom.ravel()
        overrides = {
            f: (flat, self.batch.expanded(f)[ids][:, flat])
            for f in ("geom_type", "geom_dataid", "geom_size", "geom_pos", "geom_quat", "geom_rgba", "geom_group")
        }
        cam = {k: v[ids] for k, v in self.camera.items()}
        if self.renderer is None:
            self.renderer = BatchRenderer(self.model, self.p.image_size, self.p.image_size)
        rgb = self.renderer.render(self.qpos[ids], cam, overrides, out=self._rgb[: len(ids)])
        if self.p.grayscale:
            # summed channel by channel in float64 (a tensordot would go to BLAS, whose kernels differ by CPU)
            self._image[ids, 0] = (rgb * GRAY[:, None, None]).sum(axis=1).round().astype(np.uint8)
        else:
            self._image[ids] = rgb

    def observation_fields(self) -> list[dict]:
        channels = "gray (ITU-R 601 luma of RGB, rounded)" if self.p.grayscale else "RGB"
        return [
            {
                "name": "image",
                "size": self.obs_dim,
                "unit": "uint8",
                "scaling": f"the wrist camera's {channels} image, channels first; the model scales it itself",
            }
        ]

    def camera_input(self) -> dict:
        """The camera frame as it comes (rows, columns, RGB uint8): an exported model takes this and turns it
        into the observation itself (the luma weights below, rounded; channels first)."""
        size = self.p.image_size
        return {"shape": [size, size, 3], "gray": bool(self.p.grayscale), "luma": GRAY.tolist()}

    def camera_frames(self) -> np.ndarray:
        """(n, H, W, 3) uint8: every sim's camera frame now, as a robot's camera gives it (rendered afresh:
        the observation's buffer may hold a partial reset's rows)."""
        self._render(self._all)
        return np.ascontiguousarray(self._rgb.transpose(0, 2, 3, 1))

    def command_layout(self) -> dict:
        p = self.p
        return {
            "command": "end_effector_step",
            "command_names": ["dx_m", "dy_m", "d_angle_rad"],
            "scale": [p.move_step, p.move_step, p.rotate_step],
            "mapping": f"dx = {p.move_step} a0, dy = {p.move_step} a1 (m, the tray's frame), d_angle = "
            f"{p.rotate_step} a2 (rad, wrist); the gripper descends {p.descent} m a step by itself and closes "
            f"at {p.grasp_height} m above the tray",
        }

    def _observe(self) -> np.ndarray:
        self._render(self._all)
        self._obs = self._image.copy()  # a fresh array per call: torch tensors made from it share its memory
        return self._obs

    def _observe_after_reset(self, ids: np.ndarray) -> np.ndarray:
        if len(ids):  # the other sims' images are still current
            self._render(ids)
        self._obs = self._image.copy()
        return self._obs

    def step(self, action: np.ndarray):
        result = super().step(action)
        result.obs = self._obs  # the core hands back a float32 copy; images stay uint8 (zeroed rows included)
        return result

    # ---- state for experts, tests and scenes ----------------------------------
    def object_pos(self) -> np.ndarray:
        """(n, 5, 3) object centres of mass in the world."""
        return self.qpos[:, self.object_qpos[:, None] + np.arange(3)]

    def object_quat(self) -> np.ndarray:
        return self.qpos[:, self.object_qpos[:, None] + np.arange(3, 7)]

    def scene_state(self) -> dict[str, np.ndarray]:
        return {
            "object_pos": self.object_pos().copy(),
            "object_quat": self.object_quat().copy(),
            "object_inertia": self.library.inertia[self.shape_ids],
            "ee_target": self.ee_world(),
            "target_yaw": self.target_yaw.copy(),
            "tray_center": np.tile(self.center, (self.num_envs, 1)),
            "floor_z": np.full(self.num_envs, self.floor_z),
        }

    def arm_pose(self, rows: np.ndarray) -> ArmPose:
        """The arm and the jaw of sims ``rows`` at their current joint positions."""
        # bound on first use, so that only recorded runs pay for copying them out after every call
        xpos, geom_xpos, geom_xmat = (self.batch.bind(f) for f in ("xpos", "geom_xpos", "geom_xmat"))
        # derived fields are a substep behind qpos after a step, and zero when just bound: recompute the
        # kinematics, which read the state and write only derived fields (the physics goes on unchanged)
        self.batch.forward(ids=rows, stage=mujoco.mjtStage.mjSTAGE_POS)
        chain = np.concatenate([xpos[rows][:, self._arm_bodies], self.site_xpos[rows][:, self._ee_site, None]], axis=1)
        finger_mat = geom_xmat[rows][:, self._finger_geoms].reshape(-1, 9)
        finger_quat = np.zeros((len(finger_mat), 4))
        for quat, mat in zip(finger_quat, finger_mat, strict=True):
            mujoco.mju_mat2Quat(quat, mat)
        return ArmPose(
            chain,
            geom_xpos[rows][:, self._finger_geoms],
            finger_quat.reshape(len(rows), -1, 4),
            self.model.geom_size[self._finger_geoms].copy(),
        )

    def log_scene(self, recorder, rows, agents=None) -> None:
        from torchrl_nav.tasks.kuka_grasp.scene import (
            log_kuka_scene,  # rerun only when recording
        )

        rows = np.asarray(rows, np.int64)
        info = getattr(self, "_last_info", None)
        outcome = np.full(len(rows), np.nan)
        if info is not None:
            ended = info["grasp_attempt"][rows]
            outcome[ended] = info["success"][rows][ended]
        log_kuka_scene(
            recorder,
            agents,
            rows,
            self._image[rows],
            self.object_pos()[rows],
            self.ee_world()[rows],
            outcome,
            self.arm_pose(rows),
        )

    @classmethod
    def scene_blueprint(cls):
        from torchrl_nav.tasks.kuka_grasp.scene import kuka_blueprint

        return kuka_blueprint()
