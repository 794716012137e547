"""TorchRL's own ``MujocoEnv`` over any task's compiled model: the physics-only peer of task_peers.py.

``PhysicsOnlyMujocoEnv`` is the smallest subclass of ``torchrl.envs.custom.mujoco.MujocoEnv``
(backend ``"mujoco"``: the C bindings, one env per process, batched by ``ParallelEnv``) that
runs a task's model as it is:

* observation ``cat(qpos, qvel)`` (MujocoEnv's default), reward 0, never terminated;
* the action spec is MujocoEnv's default, the actuators' ctrlrange (``[-1, 1]`` for actuators
  without one), and the action goes to ``ctrl`` unchanged, so uniform random actions are
  uniform random ctrl within the ctrlrange;
* ``frame_skip`` substeps per env step and truncation after ``max_steps``, both the task's.

It has none of the task: no LiDAR, people, rendering, rewards or rules, so it does less work
per step than the task it stands beside.  MujocoEnv loads XML only, and some tasks build their
model with ``MjSpec``: ``compiled_xml`` gets the XML of a task's model either way.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from pathlib import Path

import mujoco
import torch
from torchrl.envs.custom.mujoco import MujocoEnv

PEER_NOTE = "physics only: no LiDAR/people/rendering/rules, so it does less work than ours"


class PhysicsOnlyMujocoEnv(MujocoEnv):
    """A model's physics and nothing else, as a MujocoEnv."""

    DEFAULT_BACKEND = "mujoco"
    RESET_NOISE_SCALE = 0.0  # start from the model's own initial state

    def _compute_reward(self, state, action, next_state) -> torch.Tensor:
        return torch.zeros(self.num_envs, 1, dtype=self.dtype, device=self.device)

    def _compute_done(self, state, next_state) -> torch.Tensor:
        return torch.zeros(self.num_envs, 1, dtype=torch.bool, device=self.device)


def make_physics_env(xml_path: str, frame_skip: int, max_steps: int, seed: int = 0) -> PhysicsOnlyMujocoEnv:
    """One env (a ParallelEnv worker factory, with functools.partial); the XML is loaded unpatched
    (MujocoEnv's default patch would add a floor, a camera and a light)."""
    return PhysicsOnlyMujocoEnv(
        xml_path=xml_path,
        patch_xml=False,
        backend="mujoco",
        seed=seed,
        frame_skip=frame_skip,
        max_episode_steps=max_steps,
    )


@contextlib.contextmanager
def _recording_spec_compiles(seen: list):
    """While inside, every ``MjSpec.compile`` appends (spec, model) to ``seen``: the tasks that
    build their model with MjSpec keep only the compiled model, and XML comes from the spec."""
    original = mujoco.MjSpec.compile

    def compile_and_record(spec, *args, **kwargs):
        model = original(spec, *args, **kwargs)
        seen.append((spec, model))
        return model

    mujoco.MjSpec.compile = compile_and_record
    try:
        yield
    finally:
        mujoco.MjSpec.compile = original


def _sizes(model: mujoco.MjModel) -> tuple:
    return model.nq, model.nv, model.nu, model.nbody, model.ngeom, model.nmesh, model.nmocap


def compiled_xml(build_task: Callable[[], object], workdir: Path) -> tuple[object, Path]:
    """Build a task and write its model's MJCF to ``workdir``: from the MjSpec it was compiled
    from, or else (a model loaded from an XML file) MuJoCo's last parsed XML, saved right after
    the build.  The XML is reloaded and must give a model of the same sizes."""
    seen: list = []
    with _recording_spec_compiles(seen):
        task = build_task()
    path = Path(workdir) / "model.xml"
    spec = next((s for s, m in reversed(seen) if m is task.model), None)
    if spec is not None:
        path.write_text(spec.to_xml())
    else:
        mujoco.mj_saveLastXML(str(path), task.model)
    reloaded = mujoco.MjModel.from_xml_path(str(path))
    if _sizes(reloaded) != _sizes(task.model):
        raise RuntimeError(f"the saved XML gives another model: sizes {_sizes(reloaded)} != {_sizes(task.model)}")
    return task, path
