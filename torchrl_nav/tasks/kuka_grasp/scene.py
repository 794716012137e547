"""kuka_grasp in Rerun: per recorded env, the camera frame the agent saw, the arm (a polyline
through its joints), the jaw's fingers, the objects and the hand's target in 3D, and each
episode's grasp outcome (a 0/1 series and a text line)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from torchrl_nav.logging.rerun import agent_names, scene_layout

if TYPE_CHECKING:
    from torchrl_nav.tasks.kuka_grasp.ik import ArmPose

ARM_GREY, JOINT_GREY, FINGER_GREY = (150, 150, 155), (90, 90, 95), (64, 64, 72)


def log_kuka_scene(recorder, names_in, rows, image, objects, hand, outcome, arm: ArmPose) -> None:
    """``image`` (m, C, H, W) uint8, ``objects`` (m, k, 3), ``hand`` (m, 3) world points; ``outcome``
    (m,) 1 lifted, 0 missed, NaN while the episode runs; ``arm`` the arm and the fingers of the m rows."""
    rec = recorder.rec
    names = agent_names(names_in, len(rows), "kuka_grasp.log_scene")
    for j, name in enumerate(names):
        frame = image[j].transpose(1, 2, 0)
        rec.log(["camera", name], rr.Image(frame[:, :, 0] if frame.shape[2] == 1 else frame))
        rec.log(["world", name, "objects"], rr.Points3D(objects[j], radii=0.02, colors=[(90, 170, 255)]))
        rec.log(["world", name, "hand_target"], rr.Points3D(hand[j : j + 1], radii=0.012, colors=[(255, 60, 60)]))
        _log_arm(rec, ["world", name], arm, j)
        if np.isfinite(outcome[j]):
            rec.log(["grasp", name], rr.Scalars(float(outcome[j])))
            rec.log(
                ["log", name],
                rr.TextLog(
                    "lifted an object" if outcome[j] > 0 else "missed", level="INFO" if outcome[j] > 0 else "WARN"
                ),
            )


def _log_arm(rec, path: list[str], arm: ArmPose, j: int) -> None:
    """Row ``j`` of ``arm``: the links as one polyline with a dot at each body origin (where the joints
    are), and the two fingers as solid boxes."""
    chain = arm.chain[j]
    rec.log(
        [*path, "arm"],
        rr.LineStrips3D([chain], radii=0.02, colors=[ARM_GREY]),
        rr.Points3D(chain, radii=0.03, colors=[JOINT_GREY]),
    )
    rec.log(
        [*path, "gripper"],
        rr.Boxes3D(
            centers=arm.finger_pos[j],
            half_sizes=arm.finger_half,
            quaternions=np.roll(arm.finger_quat[j], -1, axis=1),  # wxyz -> xyzw
            colors=[FINGER_GREY],
            fill_mode=rr.components.FillMode.Solid,
        ),
    )


def kuka_blueprint(agents: list[str] | None = None) -> rrb.Blueprint:
    """The camera frames (one view per row) above the 3D tray, beside the grasp outcomes."""
    names = agents or [f"env{i}" for i in range(3)]
    cameras = rrb.Horizontal(*[rrb.Spatial2DView(name=f"{a} camera", origin=f"/camera/{a}") for a in names])
    scene = rrb.Vertical(cameras, rrb.Spatial3DView(name="tray (world)", origin="/world"), row_shares=[1, 2])
    side = rrb.Vertical(
        rrb.TimeSeriesView(name="grasp outcome (1 lifted)", origin="/grasp"),
        rrb.TextLogView(name="episodes", origin="/log"),
    )
    return scene_layout(scene, side)
