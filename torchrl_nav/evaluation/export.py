"""Export a trained policy for a robot computer: the deterministic policy as one standalone model (ONNX through
TorchRL's ``export_onnx_policy``, or TorchScript) and ``policy.json``, which says what the model reads, what its
action commands, how often, and where it came from.  ``torchrl_nav.deploy`` runs it with NumPy and onnxruntime.

The export is written into a staging folder and verified there (the model reloaded and its actions compared
with the TorchRL actor's on observations from the task's env) before it replaces ``out``: a failed export
leaves what was there."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from tensordict.nn import TensorDictModule, TensorDictSequential
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.modules import export_onnx_policy

from torchrl_nav.config import SEED, check_writable_dir
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.evaluation.loading import load_trained_agent, run_and_checkpoint
from torchrl_nav.evaluation.ship import swap_in
from torchrl_nav.provenance import command_line, git_commit
from torchrl_nav.schema import Choice, Int

FORMATS = {"onnx": "policy.onnx", "torchscript": "policy.pt"}
FORMAT = Choice(*FORMATS)
TOLERANCE = 1e-5  # the largest |exported - TorchRL| action difference an export may ship with
CHECK_ROWS = 64  # observations the staged model is checked on before it replaces ``out``


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def produced_by(run: Path) -> list:
    """run.json's records (a training run) or the manifest's (a policy shipped to pretrained/)."""
    if (run / "run.json").is_file():
        return json.loads((run / "run.json").read_text())
    if (run / "manifest.json").is_file():
        return json.loads((run / "manifest.json").read_text()).get("produced_by", [])
    return []


def check_out(out: Path) -> None:
    """``out`` may be new, empty or an earlier export; anything else is the user's and is left alone."""
    if out.is_symlink():
        raise ConfigError("--out", str(out), f"it is a link (to {os.readlink(out)}); give the folder itself")
    if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not (out / "policy.json").is_file())):
        raise ConfigError("--out", str(out), "it must be a new or empty folder, or an earlier export (policy.json)")
    check_writable_dir("--out", out)  # before the evaluation, which takes minutes


CAMERA_KEY = "camera_rgb"  # an image policy's model input: the camera frame as it comes


class CameraImage(torch.nn.Module):
    """A camera frame as it comes (rows, columns, RGB; uint8) -> the task's image observation: channels first,
    gray by the task's luma weights and rounded (as the task computes it, in float64) when ``gray``."""

    def __init__(self, gray: bool, luma: list[float]):
        super().__init__()
        self.gray = gray
        self.register_buffer("luma", torch.tensor(luma, dtype=torch.float64).view(3, 1, 1))

    def forward(self, rgb: torch.Tensor) -> torch.Tensor:
        chw = rgb.movedim(-1, -3)
        if not self.gray:
            return chw
        return (chw.double() * self.luma).sum(-3, keepdim=True).round().to(torch.uint8)


def exported_graph(policy, camera: dict | None):
    """What the model holds: the policy, behind the camera's preprocessing for an image task."""
    if camera is None:
        return policy
    image = TensorDictModule(
        CameraImage(camera["gray"], camera["luma"]), in_keys=[CAMERA_KEY], out_keys=["observation"]
    )
    return TensorDictSequential(image, policy)


def model_inputs(graph, env, td: TensorDict) -> TensorDict:
    """The model's inputs in ``env``'s current state: the camera frames (image tasks) or the observation."""
    if CAMERA_KEY in graph.in_keys:
        return TensorDict({CAMERA_KEY: torch.as_tensor(env.task.camera_frames())}, batch_size=td.batch_size)
    return td.select(*graph.in_keys)


class Positional(torch.nn.Module):
    """An exported graph (which takes its observations by key) as a function of positional tensors, the
    signature torch.jit.trace records."""

    def __init__(self, graph: torch.nn.Module, in_keys: list[str]):
        super().__init__()
        self.graph = graph
        self.in_keys = in_keys

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        return self.graph(**dict(zip(self.in_keys, inputs, strict=True)))


def write_model(policy, fmt: str, example: TensorDict, path: Path) -> None:
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        if fmt == "onnx":
            export_onnx_policy(policy, path, example)
            return
        # torch.export first: it inlines what jit.trace cannot record (TanhNormal's custom autograd tanh)
        graph = TensorDictSequential(policy, selected_out_keys=["action"])
        keys = [str(k) for k in graph.in_keys]
        program = torch.export.export(graph, (), kwargs={k: example[k] for k in keys}, strict=False)
        traced = torch.jit.trace(Positional(program.module(), keys), tuple(example[k] for k in keys), check_trace=False)
        torch.jit.save(traced, str(path))


def torchrl_actions(policy, observations: TensorDict) -> np.ndarray:
    """The TorchRL actor's deterministic actions for a batch of observations (what evaluation runs)."""
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        return policy(observations.select(*policy.in_keys).clone())["action"].numpy()


def model_actions(fmt: str, path: Path, in_keys: list[str], observations: TensorDict) -> np.ndarray:
    """The exported model's actions, one observation at a time (the graph is unbatched, as a robot calls it)."""
    rows = []
    if fmt == "onnx":
        import onnxruntime

        session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        names = [i.name for i in session.get_inputs()]
        for i in range(observations.shape[0]):
            feed = {n: observations[i][k].numpy() for n, k in zip(names, in_keys, strict=True)}
            rows.append(session.run(None, feed)[0])
    else:
        module = torch.jit.load(str(path))
        with torch.no_grad():
            for i in range(observations.shape[0]):
                rows.append(module(*(observations[i][k] for k in in_keys)).numpy())
    return np.stack(rows)


def export_policy(
    run: str | Path,
    out: str | Path,
    fmt: str = "onnx",
    episodes: int = 100,
    seed: int = 1000,
    checkpoint: str | Path | None = None,
) -> dict:
    """Export ``run``'s newest checkpoint (or ``checkpoint``) to ``out`` in format ``fmt``, scored by the
    TorchRL actor over ``episodes`` evaluation episodes from ``seed``; returns policy.json's content."""
    FORMAT.check("--format", fmt)
    Int(ge=1).check("--episodes", episodes)
    SEED.check("--seed", seed)
    out = Path(out)
    check_out(out)
    if not Path(run).is_dir():
        raise ConfigError("run", str(run), "it must be a training run or pretrained folder, or one checkpoint of a run")
    run, inside = run_and_checkpoint(Path(run))
    if not (run / "config.yaml").is_file():
        raise ConfigError("run", str(run), "it must be a training run or pretrained folder holding config.yaml")
    cfg, action_mode, agent, ckpt = load_trained_agent(run, checkpoint or inside, "--checkpoint")
    policy = agent.eval_policy.eval()
    env = make_eval_env(cfg.env, episodes, seed, action_mode)
    score = evaluate(policy, env)
    interface = env.task.policy_interface()
    probe = make_eval_env(cfg.env, CHECK_ROWS, seed + 1, action_mode)
    observations = probe.reset()
    graph = exported_graph(policy, interface["observation"]["camera"])
    inputs = model_inputs(graph, probe, observations)

    staging = out.with_name(f".{out.name}.partial")
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir(parents=True)
    model = staging / FORMATS[fmt]
    try:
        write_model(graph, fmt, inputs[0], model)
        exported = model_actions(fmt, model, list(graph.in_keys), inputs)
        difference = float(np.abs(exported.astype(np.float64) - torchrl_actions(policy, observations)).max())
        if not difference <= TOLERANCE:
            raise RuntimeError(f"the exported model's actions are {difference:.3g} from the actor's (> {TOLERANCE})")
    except BaseException:  # nothing half-written stays behind; ``out`` is untouched
        shutil.rmtree(staging)
        raise
    spec = {
        "format": fmt,
        "model": model.name,
        "model_sha256": sha256(model),
        "task": cfg.env.name,
        "algo": cfg.algo.name,
        "inputs": [
            {"name": str(k), "shape": list(inputs[0][k].shape), "dtype": str(inputs[0][k].dtype)[6:]}
            for k in graph.in_keys
        ],
        **interface,
        "env": OmegaConf.to_container(cfg.env, resolve=True),  # the settings it was trained under
        "produced_by": produced_by(run),
        "checkpoint": str(ckpt.relative_to(run)) if ckpt.is_relative_to(run) else str(ckpt),
        "evaluation": {
            "episodes": episodes,
            "seed": seed,
            "metrics": {k: {"mean": m, "ci95": h} for k, (m, h) in score.summary().items()},
            "command": f"python launch/evaluate.py run={run} episodes={episodes} seed={seed}",
        },
        "export": {
            "command": command_line(),
            "commit": git_commit(),
            "exported": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "checked_rows": CHECK_ROWS,
            "max_abs_difference": difference,
        },
    }
    (staging / "policy.json").write_text(json.dumps(spec, indent=2))
    swap_in(staging, out)
    return spec
