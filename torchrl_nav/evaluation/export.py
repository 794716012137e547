"""Export a trained policy for a robot computer: the deterministic policy as one standalone model (ONNX through
TorchRL's ``export_onnx_policy``, or TorchScript) and ``policy.json``, which says what the model reads, what its
action commands, how often, and where it came from.  ``torchrl_nav.deploy`` runs it with NumPy and onnxruntime.

The export is written into a staging folder and verified there (the model reloaded and its actions compared
with the TorchRL actor's on observations from the task's env) before it replaces ``out``: a failed export
leaves what was there."""

from __future__ import annotations

import hashlib
import json
import shutil
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from tensordict.nn import TensorDictSequential
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.modules import export_onnx_policy

from torchrl_nav.checkpoints import resolve_verified
from torchrl_nav.config import SEED
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.evaluation.loading import load_trained_agent, run_and_checkpoint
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
    if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not (out / "policy.json").is_file())):
        raise ConfigError("--out", str(out), "it must be a new or empty folder, or an earlier export (policy.json)")


class TorchScriptPolicy(torch.nn.Module):
    """The policy as a function of its observation tensors (what torch.jit.trace needs)."""

    def __init__(self, policy):
        super().__init__()
        self.graph = TensorDictSequential(policy, selected_out_keys=["action"])
        self.in_keys = list(self.graph.in_keys)

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        td = TensorDict(dict(zip(self.in_keys, inputs, strict=True)), batch_size=[])  # one unbatched step
        return self.graph(td)["action"]


def write_model(policy, fmt: str, example: TensorDict, path: Path) -> None:
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        if fmt == "onnx":
            export_onnx_policy(policy, path, example)
        else:
            module = TorchScriptPolicy(policy)
            traced = torch.jit.trace(module, tuple(example[k] for k in module.in_keys), check_trace=False)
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
    if checkpoint is not None or inside is not None:
        resolve_verified(checkpoint or inside, "--checkpoint")
    cfg, action_mode, agent, ckpt = load_trained_agent(run, checkpoint or inside)
    policy = agent.eval_policy.eval()
    env = make_eval_env(cfg.env, episodes, seed, action_mode)
    score = evaluate(policy, env)
    interface = env.task.policy_interface()
    probe = make_eval_env(cfg.env, CHECK_ROWS, seed + 1, action_mode)
    observations = probe.reset()

    staging = out.with_name(f".{out.name}.partial")
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir(parents=True)
    model = staging / FORMATS[fmt]
    write_model(policy, fmt, observations[0].select(*policy.in_keys), model)
    difference = float(
        np.abs(model_actions(fmt, model, list(policy.in_keys), observations) - torchrl_actions(policy, observations))
        .astype(np.float64)
        .max()
    )
    if not difference <= TOLERANCE:
        shutil.rmtree(staging)
        raise RuntimeError(f"the exported model's actions differ from the actor's by {difference:.3g} > {TOLERANCE}")
    spec = {
        "format": fmt,
        "model": model.name,
        "model_sha256": sha256(model),
        "task": cfg.env.name,
        "algo": cfg.algo.name,
        "inputs": [
            {"name": str(k), "shape": list(observations[0][k].shape), "dtype": str(observations[0][k].dtype)[6:]}
            for k in policy.in_keys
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
    if out.exists():  # swapped, not overwritten: a crash here leaves the old export or the new one
        replaced = out.with_name(f".{out.name}.replaced")
        if replaced.exists():
            shutil.rmtree(replaced)
        out.rename(replaced)
        staging.rename(out)
        shutil.rmtree(replaced)
    else:
        staging.rename(out)
    return spec
