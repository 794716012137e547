"""A scripted grasping expert for kuka_grasp that reads the true object poses (privileged state).

It picks one object per episode (the one nearest the gripper's start among those lying in
the tray, preferring objects with no neighbour within a jaw's reach), then each step moves
the end effector over that object's centre of mass and turns the wrist so that the jaws
close across the object's thinnest horizontal direction.  That direction comes from the
object's inertia: sum m r r^T = tr(I)/2 - I is the mass's spread, and its horizontal
part's least-spread axis is where the object is thinnest.

It shows that the grasp pipeline (IK, descent, close and lift, the lift check) works, and
gives the success a policy could reach; it is not an image-based policy.

    python -m torchrl_nav.tasks.kuka_grasp.grasp_oracle --episodes 256   # oracle and random success, both splits
"""

from __future__ import annotations

import numpy as np

CROWD_RADIUS = 0.06  # m: another object this near the chosen one's centre may block a finger


def _rotations(quat: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices of (..., 4) unit quaternions (w, x, y, z)."""
    w, x, y, z = np.moveaxis(quat, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def thinnest_yaw(quat: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """(...,) the wrist yaw in [-pi/2, pi/2] whose jaw closing direction (kuka_ik.jaw_direction:
    (-sin yaw, cos yaw)) is the object's thinnest horizontal direction."""
    spread = 0.5 * inertia.sum(-1, keepdims=True) - inertia  # principal second moments of mass
    rot = _rotations(quat)[..., :2, :]  # the horizontal rows
    # the horizontal block of R diag(spread) R^T, each entry summed in index order (no BLAS)
    world = (rot[..., :, None, :] * spread[..., None, None, :] * rot[..., None, :, :]).sum(-1)
    # a symmetric 2 x 2 [[a, b], [b, c]] spreads most along the angle atan2(2b, a - c) / 2; the
    # thinnest direction is perpendicular to it, and the jaw closes along (-sin yaw, cos yaw)
    yaw = 0.5 * np.arctan2(2.0 * world[..., 0, 1], world[..., 0, 0] - world[..., 1, 1])
    return (yaw + np.pi / 2) % np.pi - np.pi / 2


class GraspOracle:
    """Actions (n, 3) in [-1, 1] for a kuka_grasp task from its ``scene_state()``."""

    def __init__(self, move_step: float = 0.06, rotate_step: float = 0.25, tray_half: float = 0.14):
        self.move_step, self.rotate_step, self.tray_half = move_step, rotate_step, tray_half
        self.chosen: np.ndarray | None = None

    def reset(self, rows: np.ndarray | None = None) -> None:
        """Forget the chosen objects of ``rows`` (all if None): they choose again at their next act."""
        if self.chosen is not None:
            self.chosen[slice(None) if rows is None else rows] = -1

    def _choose(self, state: dict, rows: np.ndarray) -> np.ndarray:
        pos = state["object_pos"][rows]  # (m, k, 3)
        center = state["tray_center"][rows][:, None]
        lying = (np.abs(pos[..., :2] - center).max(-1) < self.tray_half) & (
            pos[..., 2] - state["floor_z"][rows, None] < 0.1
        )
        gap = np.linalg.norm(pos[:, :, None, :2] - pos[:, None, :, :2], axis=-1)
        gap[:, np.arange(pos.shape[1]), np.arange(pos.shape[1])] = np.inf
        crowded = (gap < CROWD_RADIUS).any(-1)
        reach = np.linalg.norm(pos[..., :2] - state["ee_target"][rows, None, :2], axis=-1)
        score = reach + 1.0 * crowded + 10.0 * ~lying  # lying in the tray first, then alone, then near
        return score.argmin(-1)

    def act(self, state: dict) -> np.ndarray:
        n = len(state["object_pos"])
        if self.chosen is None or len(self.chosen) != n:
            self.chosen = np.full(n, -1)
        new = np.flatnonzero(self.chosen < 0)
        if len(new):
            self.chosen[new] = self._choose(state, new)
        rows = np.arange(n)
        target = state["object_pos"][rows, self.chosen]
        yaw = thinnest_yaw(state["object_quat"][rows, self.chosen], state["object_inertia"][rows, self.chosen])
        dyaw = (yaw - state["target_yaw"] + np.pi / 2) % np.pi - np.pi / 2  # the jaw is symmetric: turn the short way
        out = np.empty((n, 3))
        out[:, :2] = (target[:, :2] - state["ee_target"][:, :2]) / self.move_step
        out[:, 2] = dyaw / self.rotate_step
        return np.clip(out, -1.0, 1.0)


def success_rate(
    policy: str, episodes: int = 256, num_envs: int = 64, seed: int = 0, nthread: int = 0, **params
) -> dict:
    """Success of ``policy`` (oracle | random) over ``episodes`` kuka_grasp episodes (one per env
    and batch, batches of ``num_envs``), with a 95% Wilson interval."""
    from torchrl_nav.envs.builder import (
        make_task,  # late: only this helper needs a task
    )

    if policy not in ("oracle", "random"):
        raise ValueError(f"policy must be oracle or random, got {policy!r}")
    task = make_task({"name": "kuka_grasp", **params}, num_envs, seed, nthread=nthread)
    oracle = GraspOracle(task.p.move_step, task.p.rotate_step)
    rng = np.random.default_rng(seed)
    wins, played = [], 0
    while played < episodes:
        task.reset()
        oracle.reset()
        done = np.zeros(num_envs, bool)
        won = np.zeros(num_envs, bool)
        while not done.all():
            action = oracle.act(task.scene_state()) if policy == "oracle" else rng.uniform(-1, 1, (num_envs, 3))
            r = task.step(action)
            ended = (r.terminated | r.truncated) & ~done
            won[ended] = r.info["success"][ended]
            done |= ended
        take = min(num_envs, episodes - played)
        wins.append(won[:take])
        played += take
    k, n = int(np.concatenate(wins).sum()), played
    p, z = k / n, 1.96
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    center = (p + z * z / (2 * n)) / (1 + z * z / n)
    return {
        "policy": policy,
        "split": task.p.object_split,
        "episodes": n,
        "successes": k,
        "success": p,
        "ci95": (center - half, center + half),
    }


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description="kuka_grasp success of the oracle and of random actions")
    parser.add_argument("--episodes", type=int, default=256)
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--splits", nargs="+", default=["train", "test"])
    args = parser.parse_args()
    for split in args.splits:
        for name in ("oracle", "random"):
            out = success_rate(name, args.episodes, args.num_envs, args.seed, object_split=split)
            lo, hi = out["ci95"]
            print(
                f"{name:6s} {split:5s}: {out['successes']}/{out['episodes']} = {out['success']:.3f} "
                f"(95% CI {lo:.3f}-{hi:.3f})"
            )
