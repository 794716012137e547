"""kuka_grasp: IK, the descent and the scripted grasp, the lift reward, the object split and
slot swapping, the camera, specs, seeding, the oracle and config errors.

States are constructed by writing the task's arrays (object shapes and poses) after a reset.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.builder import make_task, task_params
from torchrl_nav.envs.task import load_mjcf
from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks.kuka_grasp.grasp_oracle import GraspOracle, thinnest_yaw
from torchrl_nav.tasks.kuka_grasp.ik import ArmIK, down_rotation
from torchrl_nav.tasks.kuka_grasp.mjcf import PARTS, SLOTS
from torchrl_nav.tasks.kuka_grasp.objects import make_shape, split_indices
from torchrl_nav.tasks.kuka_grasp.task import FINGER_CLOSED, FINGER_OPEN

STILL = np.zeros((1, 3))
_built: dict = {}


def task_of(num_envs=2, seed=0, **params):
    return make_task({"name": "kuka_grasp", **params}, num_envs=num_envs, seed=seed, nthread=1)


def shared_task(num_envs=2):
    """One task per size for the tests that only read or reset it (building one costs ~0.5 s)."""
    if num_envs not in _built:
        _built[num_envs] = task_of(num_envs)
    return _built[num_envs]


def still(n):
    return np.zeros((n, 3))


def a_box_shape(task) -> int:
    """A compound of boxes of the split that the jaw can span: a shape a good grasp lifts."""
    for k, shape in enumerate(task.library.shapes):
        if shape.family == "compound" and {p.kind for p in shape.parts} == {"box"} and task.library.radius[k] < 0.035:
            return k
    raise AssertionError("no box compound in the library")


def clear_tray(task, keep: list):
    """Objects to the tray's corners (out of the jaw's reach from the centre), but in row i slot
    ``keep[i]`` (None: none) upright at the centre; then let them come to rest."""
    c, f = task.center, task.floor_z
    corners = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1], [1, 0]]) * 0.125 + c
    for row, slot in enumerate(keep):
        pos = np.concatenate([corners, np.full((SLOTS, 1), f + 0.05)], axis=1)
        if slot is not None:
            pos[slot] = [c[0], c[1], f + task.library.half_height[task.shape_ids[row, slot]] + 0.002]
        task.place_objects(np.array([row]), pos[None], np.tile([1.0, 0.0, 0.0, 0.0], (1, SLOTS, 1)))
    task.physics_step(60)
    task.sim_time[:] = 0.0  # the episode's clock starts now


# ---- IK -----------------------------------------------------------------------------------
def test_ik_reaches_top_down_poses_in_the_workspace():
    arm = load_mjcf("kuka_iiwa.xml")
    task = shared_task()
    rng = np.random.default_rng(0)
    n = 32
    pos = np.stack(
        [
            task.center[0] + rng.uniform(-0.12, 0.12, n),
            task.center[1] + rng.uniform(-0.12, 0.12, n),
            task.floor_z + rng.uniform(0.1, 0.58, n),
        ],
        axis=1,
    )
    yaw = rng.uniform(-1.5, 1.5, n)
    ik = ArmIK(arm, n, rest=task.q_start, iterations=100)
    q, err = ik.solve(pos, yaw, np.tile(task.q_start, (n, 1)))
    x, rot = ik.forward(q)
    assert np.abs(x - pos).max() < 1e-3 and err.max() < 1e-3
    np.testing.assert_allclose(rot, down_rotation(yaw), atol=2e-3)  # fingers down, turned by yaw
    assert ((q >= ik.lo) & (q <= ik.hi)).all()


def test_arm_tracks_the_commanded_end_effector_within_millimetres():
    task = task_of(num_envs=4, seed=1)
    task.reset()
    rng = np.random.default_rng(1)
    for _ in range(task.max_steps - 1):  # the moves before the grasp
        r = task.step(rng.uniform(-1, 1, (4, 3)))
        assert r.info["ee_error"].max() < 5e-3, r.info["ee_error"]


# ---- descent, grasp, lift -------------------------------------------------------------------
def test_descent_then_close_and_lift_at_the_last_step():
    task = task_of(num_envs=2)
    task.reset()
    clear_tray(task, [None, None])
    ee = task.model.site("ee").id
    heights = [task.site_xpos[0, ee, 2]]
    for k in range(task.max_steps):
        r = task.step(still(2))
        done = r.terminated | r.truncated
        if k < task.max_steps - 1:
            assert not done.any() and not r.info["grasp_attempt"].any()
            np.testing.assert_allclose(task.qpos[:, 7:9], FINGER_OPEN, atol=2e-3)  # open while descending
            heights.append(task.site_xpos[0, ee, 2])
    np.testing.assert_allclose(np.diff(heights), -task.p.descent, atol=5e-3)  # 6 cm down per step
    assert r.terminated.all() and not r.truncated.any() and r.info["grasp_attempt"].all()
    np.testing.assert_allclose(task.qpos[:, 7:9], FINGER_CLOSED, atol=2e-3)  # closed on nothing
    lifted = task.batch.get_data(0)
    mujoco.mj_kinematics(task.batch.get_model(0), lifted)
    assert lifted.site_xpos[ee, 2] - task.floor_z == pytest.approx(task.p.lift_to, abs=0.01)


def test_grasp_is_forced_at_max_steps():
    task = task_of(num_envs=1, max_steps=3)
    task.reset()
    ends = [task.step(STILL).terminated[0] for _ in range(3)]
    assert ends == [False, False, True]


def test_lift_reward_on_a_scripted_grasp_and_on_an_empty_tray():
    task = task_of(num_envs=2, seed=2)
    task.reset()
    box = a_box_shape(task)
    task.set_object_shapes(np.array([0, 1]), np.full((2, SLOTS), box))
    clear_tray(task, [0, None])  # one object under the gripper in row 0, nothing under it in row 1
    yaw = thinnest_yaw(task.object_quat()[0, 0], task.library.inertia[box])
    for _ in range(task.max_steps):
        action = still(2)
        action[0, 2] = np.clip((yaw - task.target_yaw[0]) / task.p.rotate_step, -1, 1)
        r = task.step(action)
    np.testing.assert_array_equal(r.reward, [1.0, 0.0])
    np.testing.assert_array_equal(r.info["success"], [True, False])
    assert r.info["object_height"][0] > task.p.lift_height > r.info["object_height"][1]


# ---- objects ---------------------------------------------------------------------------------
def test_object_split_is_disjoint_and_shapes_are_pure_functions_of_their_index():
    train, test = split_indices("train"), split_indices("test")
    assert len(train) == 900 and len(test) == 100 and not set(train) & set(test)
    assert set(train) | set(test) == set(range(1000))
    a, b = make_shape(905), make_shape(905)
    assert a.family == b.family and a.rgba == b.rgba
    for pa, pb in zip(a.parts, b.parts, strict=True):
        assert pa.kind == pb.kind and pa.size == pb.size
    test_task = task_of(num_envs=1, object_split="test")
    assert {s.index for s in test_task.library.shapes} == set(test.tolist())
    assert {s.index for s in shared_task().library.shapes} == set(train.tolist())
    families = [s.family for s in shared_task().library.shapes]
    assert 0.35 < families.count("hull") / len(families) < 0.65  # both kinds, about half each
    assert (shared_task().library.radius < 0.06).all()  # every shape fits the 0.09-m jaw


def test_objects_settle_in_the_tray_and_episodes_draw_new_shapes():
    task = task_of(num_envs=8, seed=3)
    task.reset()
    pos = task.object_pos()
    assert (np.abs(pos[..., :2] - task.center).max(-1) < 0.15).mean() > 0.95  # inside the tray walls
    assert (pos[..., 2] - task.floor_z < 0.08).mean() > 0.95  # fallen
    assert (pos[..., 2] > task.floor_z).all()  # none through the floor
    speed = np.linalg.norm(task.qvel[:, 9:].reshape(-1, SLOTS, 6)[..., :3], axis=-1)
    assert (speed < 0.05).mean() > 0.9 and speed.max() < 0.5  # about at rest (some roll)
    first = task.shape_ids.copy()
    task.reset()
    assert (task.shape_ids != first).any()


def _native_model(task, shape: int) -> mujoco.MjModel:
    """The task's model with ``shape`` compiled into slot 0 (no slot swapping)."""
    lib, arm = task.library, mujoco.MjSpec.from_file(str(task.mjcf_path))
    arm.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_MIDPHASE
    for s in range(SLOTS):
        body = arm.worldbody.add_body(
            name=f"object{s}",
            pos=[0.3 + 0.1 * s, 0.0, -0.3],
            explicitinertial=True,
            mass=0.1,
            inertia=list(lib.inertia[shape] if s == 0 else [1e-5] * 3),
            ipos=[0, 0, 0],
            iquat=[1, 0, 0, 0],
        )
        body.add_freejoint()
        for j in range(PARTS):
            g = {f: lib.geom[f][shape, j] for f in ("geom_type", "geom_size", "geom_pos", "geom_quat", "geom_contype")}
            if s == 0:
                body.add_geom(
                    type=mujoco.mjtGeom(int(g["geom_type"])),
                    size=list(g["geom_size"]),
                    pos=list(g["geom_pos"]),
                    quat=list(g["geom_quat"]),
                    contype=int(g["geom_contype"]),
                    conaffinity=int(g["geom_contype"]),
                    friction=[1.0, 0.005, 0.0001],
                    condim=3,
                )
            else:
                body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], condim=3)
    return arm.compile()


def test_a_swapped_slot_falls_as_the_same_shape_compiled_in_place():
    task = task_of(num_envs=1)
    task.reset()
    shape = a_box_shape(task)
    task.set_object_shapes(np.array([0]), np.array([[shape, 0, 0, 0, 0]]))
    native = _native_model(task, shape)
    data = mujoco.MjData(native)
    start = np.array([task.center[0], task.center[1], task.floor_z + 0.1])
    quat = np.array([0.9, 0.3, 0.2, 0.1]) / np.linalg.norm([0.9, 0.3, 0.2, 0.1])
    pos = np.tile([2.0, 0.0, -0.3], (SLOTS, 1)) + np.arange(SLOTS)[:, None] * [0.2, 0, 0]
    pos[0] = start
    task.place_objects(np.array([0]), pos[None], np.tile(quat, (SLOTS, 1))[None])
    data.qpos[:] = task.qpos[0]
    data.ctrl[:] = task.ctrl[0]
    task.physics_step(120)
    for _ in range(120):
        mujoco.mj_step(native, data)
    a = task.object_qpos[0]
    np.testing.assert_allclose(task.qpos[0, a : a + 7], data.qpos[a : a + 7], atol=1e-6)
    assert task.qpos[0, a + 2] - task.floor_z < 0.06  # it did fall and land


def test_slot_fields_are_the_shapes_after_assignment_meshes_included():
    task = task_of(num_envs=2)
    lib = task.library
    hulls = [k for k, sh in enumerate(lib.shapes) if sh.family == "hull"][:5]
    compounds = [k for k, sh in enumerate(lib.shapes) if sh.family == "compound"][:5]
    shapes = np.array([hulls, compounds])
    task.set_object_shapes(np.array([0, 1]), shapes)
    for name in ("geom_type", "geom_dataid", "geom_size", "geom_pos", "geom_quat", "geom_rbound", "geom_aabb"):
        np.testing.assert_array_equal(task.batch.expanded(name)[:, task.slot_geom], lib.geom[name][shapes], name)
    np.testing.assert_array_equal(task.batch.expanded("body_inertia")[:, task.slot_body], lib.inertia[shapes])


# ---- camera ----------------------------------------------------------------------------------------
def test_camera_image_is_not_blank_and_changes_when_an_object_moves():
    task = shared_task()
    obs = task.reset()
    assert obs.shape == (2, 3, 48, 48) and obs.dtype == np.uint8
    assert obs.std() > 20 and np.unique(obs[0].reshape(3, -1), axis=1).shape[1] > 20
    before = task._observe().copy()
    a = task.object_qpos[0]
    saved = task.qpos[0, a : a + 3].copy()
    task.qpos[0, a : a + 3] = [task.center[0] + 0.1, task.center[1] - 0.1, task.floor_z + 0.03]
    moved = task._observe().copy()
    assert (moved[0] != before[0]).any(axis=0).sum() >= 6  # where it was and where it is now
    np.testing.assert_array_equal(moved[1], before[1])  # the other sim did not
    task.qpos[0, a : a + 3] = saved
    np.testing.assert_array_equal(task._observe(), before)  # and rendering is deterministic


def test_the_image_is_what_the_mjcf_camera_sees():
    task = task_of(num_envs=1)
    obs = task.reset()
    r = task.renderer  # its model holds the slot shapes of the last image; draw once more, from tray_cam
    data = mujoco.MjData(r.model)
    data.qpos[:] = task.qpos[0]
    mujoco.mj_forward(r.model, data)
    fixed = mujoco.MjvCamera()
    fixed.type, fixed.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, r.model.camera("tray_cam").id
    r.gl.make_current()
    mujoco.mjv_updateScene(r.model, data, r.option, r.perturb, fixed, mujoco.mjtCatBit.mjCAT_ALL, r.scene)
    mujoco.mjr_render(r.viewport, r.scene, r.context)
    pixels = np.zeros((48, 48, 3), np.uint8)
    mujoco.mjr_readPixels(pixels, None, r.viewport, r.context)
    np.testing.assert_array_equal(obs[0], pixels[::-1].transpose(2, 0, 1))


def test_grayscale_and_84_pixel_images():
    task = task_of(num_envs=2, image_size=84, grayscale=True)
    obs = task.reset()
    assert obs.shape == (2, 1, 84, 84) and obs.dtype == np.uint8 and obs.std() > 10
    assert task.obs_shape == (1, 84, 84) and task.obs_dim == 84 * 84
    r = task.step(still(2))
    assert r.obs.shape == (2, 1, 84, 84) and r.obs.dtype == np.uint8


# ---- specs, gym, seeding ------------------------------------------------------------------------------
@pytest.mark.parametrize("action_mode", ["continuous", "discrete"])
def test_check_env_specs(action_mode):
    task = make_task({"name": "kuka_grasp"}, num_envs=2, seed=0, nthread=1, action_mode=action_mode)
    env = BatchedMujocoEnv(task)
    spec = env.observation_spec["observation"]
    assert spec.shape == (2, 3, 48, 48) and spec.dtype == torch.uint8
    check_env_specs(env)
    if action_mode == "discrete":
        assert env.action_spec.shape == (2, 7)
        np.testing.assert_array_equal(np.abs(task.discrete_actions).sum(1), [0, 1, 1, 1, 1, 1, 1])


def test_gymnasium_env():
    env = gym.make("torchrl_nav/KukaGrasp-v0")
    obs, _ = env.reset(seed=1)
    assert env.observation_space.shape == (3, 48, 48) and env.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.dtype == np.uint8 and reward in (0.0, 1.0) and not terminated


def test_same_seed_same_episodes_whatever_the_batch_size():
    a, b, wide = task_of(num_envs=2, seed=7), task_of(num_envs=2, seed=7), task_of(num_envs=3, seed=7)
    obs = [t.reset() for t in (a, b, wide)]
    np.testing.assert_array_equal(a.shape_ids, b.shape_ids)
    np.testing.assert_array_equal(a.shape_ids, wide.shape_ids[:2])
    np.testing.assert_array_equal(a.qpos, wide.qpos[:2])
    np.testing.assert_array_equal(obs[0], obs[1])
    np.testing.assert_array_equal(obs[0], obs[2][:2])
    actions = np.random.default_rng(0).uniform(-1, 1, (a.max_steps, 3, 3))
    for act in actions:
        ra, rw = a.step(act[:2]), wide.step(act)
        np.testing.assert_array_equal(ra.reward, rw.reward[:2])
        np.testing.assert_array_equal(ra.obs, rw.obs[:2])
    other = task_of(num_envs=2, seed=8)
    other.reset()
    assert (other.shape_ids != a.shape_ids).any()


# ---- the oracle -----------------------------------------------------------------------------------------
def test_oracle_lifts_an_object_in_most_episodes():
    task = task_of(num_envs=32, seed=5)
    oracle = GraspOracle(task.p.move_step, task.p.rotate_step)
    task.reset()
    for _ in range(task.max_steps):
        r = task.step(oracle.act(task.scene_state()))
    assert r.terminated.all()
    assert r.info["success"].mean() >= 0.7, r.info["success"].mean()


# ---- config errors ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "key,value,match",
    [
        ("object_split", "val", "env.object_split='val'.*choose one of train, test"),
        ("image_size", 10, "env.image_size=10.*>= 16 and <= 256"),
        ("grasp_height", 0.7, "env.start_height=0.58.*grasp_height"),
        ("workspace_half", 0.3, "env.workspace_half=0.3.*inside the tray"),
        ("test_shapes", 1000, "env.test_shapes=1000"),
        ("ctrl_dt", 0.0, "env.ctrl_dt=0.0.*> 0"),
    ],
)
def test_bad_params_fail_with_one_sentence(key, value, match):
    with pytest.raises(ConfigError, match=match):
        task_of(num_envs=1, **{key: value})


def test_unknown_key_names_the_known_ones():
    with pytest.raises(
        ConfigError, match="env.tray_size=.*kuka_grasp has no key tray_size; did you mean env.image_size"
    ):
        task_params("kuka_grasp", {"tray_size": 0.3})


def test_evaluate_records_camera_frames_objects_and_each_grasp_outcome(tmp_path):
    import subprocess

    from torchrl.envs.utils import RandomPolicy

    from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
    from torchrl_nav.logging.rerun import SceneRecorder, rerun_cli

    from conftest import make_cfg

    cfg = make_cfg(["env=kuka_grasp", "env.nthread=1"])
    env = make_eval_env(cfg.env, episodes=3, seed=7, action_mode="continuous")
    path = tmp_path / "eval.rrd"
    with SceneRecorder(path, app_id="torchrl_nav_kuka_grasp", blueprint=env.task.scene_blueprint()) as rec:
        evaluate(RandomPolicy(env.action_spec), env, recorder=rec, record_rows=2)
    assert subprocess.run([rerun_cli(), "rrd", "verify", str(path)], capture_output=True, timeout=60).returncode == 0
    stats = subprocess.run([rerun_cli(), "rrd", "stats", str(path)], capture_output=True, text=True, timeout=60)
    text = stats.stdout + stats.stderr
    for entity in ("/camera/env0", "/world/env1/objects", "/world/env0/hand_target", "/grasp/env1", "/log/env0"):
        assert entity in text, entity
    assert "/camera/env2" not in text  # only the rows asked for


def _logged(path, entity: str, column: str) -> list:
    """What the recording at ``path`` holds for ``column`` (e.g. "Points3D:positions") of
    ``entity``, one item per log call."""
    from rerun.chunk import RrdReader

    batches = [
        chunk.to_record_batch() for chunk in RrdReader(path).stream().to_chunks() if str(chunk.entity_path) == entity
    ]
    return [row for b in batches if column in b.schema.names for row in b.column(column).to_pylist()]


def test_scene_draws_the_arm_to_the_end_effector_and_the_two_fingers(tmp_path):
    import subprocess

    from torchrl_nav.logging.rerun import SceneRecorder, rerun_cli
    from torchrl_nav.tasks.kuka_grasp.task import ARM_BODIES

    task, quiet = task_of(2), task_of(2)  # the same episodes; only the first one's scene is recorded
    task.reset()
    quiet.reset()
    path = tmp_path / "scene.rrd"
    with SceneRecorder(path, app_id="torchrl_nav_kuka_grasp", blueprint=task.scene_blueprint()) as rec:
        for t in range(2):  # just after the reset (no kinematics bound yet), then after a step
            rec.set_time(t)
            task.log_scene(rec, np.array([0, 1]))
            task.step(still(2))
            quiet.step(still(2))
    np.testing.assert_array_equal(task.qpos, quiet.qpos)  # drawing the arm leaves the physics alone
    assert subprocess.run([rerun_cli(), "rrd", "verify", str(path)], capture_output=True, timeout=60).returncode == 0
    for env in ("env0", "env1"):
        strips = np.array(_logged(path, f"/world/{env}/arm", "LineStrips3D:strips"))  # (log calls, 1 strip, points, 3)
        joints = np.array(_logged(path, f"/world/{env}/arm", "Points3D:positions"))
        hand = np.array(_logged(path, f"/world/{env}/hand_target", "Points3D:positions"))[:, 0]
        fingers = np.array(_logged(path, f"/world/{env}/gripper", "Boxes3D:centers"))
        assert strips.shape == (2, 1, len(ARM_BODIES) + 1, 3) and joints.shape == (2, len(ARM_BODIES) + 1, 3)
        assert fingers.shape == (2, 2, 3)
        np.testing.assert_allclose(strips[:, 0, 0], [[0, 0, 0.16]] * 2, atol=1e-9)  # the base on the pedestal
        ee = strips[:, 0, -1]
        np.testing.assert_allclose(ee, hand, atol=5e-3)  # the real arm: it ends where the hand was sent
        # the open jaw hangs below the end effector, its pads 0.1 m apart
        np.testing.assert_allclose(fingers.mean(axis=1), ee - [0, 0, 0.0475], atol=5e-3)
        np.testing.assert_allclose(np.linalg.norm(fingers[:, 0] - fingers[:, 1], axis=1), 0.1, atol=2e-3)
