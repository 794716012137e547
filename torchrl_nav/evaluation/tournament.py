"""A tournament: several policies play the same evaluation cases in one batch.

Row ``k * games + i`` is agent k playing case i, and rows of the same case share
their env id, so every agent faces the same episodes (for drone2d, the same
balloon sequence).  Game 0 of every agent is drawn into one Rerun scene.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs.utils import RandomPolicy

from torchrl_nav.envs.builder import make_task, task_of, task_overrides, task_params
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.evaluate import EvalResult, evaluate, make_eval_env
from torchrl_nav.evaluation.loading import load_trained_agent, run_and_checkpoint
from torchrl_nav.evaluation.scripted import EXPERT_POLICIES
from torchrl_nav.logging.metrics import mean_ci95


@dataclass
class Entrant:
    name: str
    policy: object
    # (K, action_dim): its one-hot discrete actions as the tournament env's continuous actions; None
    # for a continuous-action entrant
    table: torch.Tensor | None = None


class RoutedPolicy(TensorDictModuleBase):
    """Each agent's policy acts on its own rows of the batch."""

    in_keys = ["observation"]
    out_keys = ["action"]

    def __init__(self, entrants: list[Entrant], games: int):
        super().__init__()
        self.entrants, self.games = entrants, games

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        actions = []
        for k, e in enumerate(self.entrants):
            sub = e.policy(td[k * self.games : (k + 1) * self.games].clone())
            a = sub["action"]
            actions.append(a.float() if e.table is None else e.table[a.argmax(-1)])
        td["action"] = torch.cat(actions)
        return td


def make_entrant(spec: str, env_cfg) -> Entrant:
    """``pid`` / ``random`` / an expert of the task, a run (or pretrained) folder, or one checkpoint of a
    run (``<run>/checkpoints/best``)."""

    experts = EXPERT_POLICIES.get(env_cfg.name, {})
    if spec in experts:
        return Entrant(spec, experts[spec](env_cfg))
    if spec == "random":
        return Entrant("random", None)
    path = Path(spec)
    if not path.exists():
        raise ConfigError(
            "tournament.policies",
            spec,
            f"each entrant is random, {', '.join(experts) or '(no expert)'} or a run folder",
        )
    run, checkpoint = run_and_checkpoint(path)
    run_cfg, action_mode, agent, _ = load_trained_agent(run, checkpoint)
    run_env, policy = run_cfg.env, agent.eval_policy
    if run_env.name != env_cfg.name:
        raise ConfigError("tournament.policies", spec, f"it was trained on {run_env.name}, not {env_cfg.name}")
    check_same_observation(spec, run_env, env_cfg)
    table = discrete_table(run_env, env_cfg) if action_mode == "discrete" else None
    return Entrant(path.name if checkpoint is None else f"{run.name}/{path.name}", policy, table)


def check_same_observation(spec: str, run_env, env_cfg) -> None:
    """A trained entrant plays in the tournament's env: refused where that env's observation means something
    else than the one it trained on (its task's ``observation_params``)."""
    task = task_of(env_cfg)
    if not task.observation_params:
        return
    defaults = task.params_cls()
    for key in task.observation_params:
        trained, here = (cfg.get(key, getattr(defaults, key)) for cfg in (run_env, env_cfg))
        if trained != here:
            raise ConfigError(
                "tournament.policies",
                spec,
                f"it was trained with env.{key}={trained} and this tournament's env has {here}: "
                f"play it in a tournament with env.{key}={trained}",
            )


def discrete_table(run_env, env_cfg) -> torch.Tensor:
    """A discrete entrant's actions (of the task its run trained on: drone2d's paper set or grid5, with
    its own thrust differences) as continuous actions of the tournament's env."""
    task = make_task(env_cfg, 1, 0, nthread=1)
    trained = task_params(run_env.name, task_overrides(run_env))
    return torch.as_tensor(task.discrete_as_continuous(trained), dtype=torch.float32)


def run_tournament(
    specs: list, env_cfg, games: int, seed: int, recorder=None, scene_prefix: str = ""
) -> dict[str, EvalResult]:
    """Play every entrant (a spec string, or an Entrant already made) on the same ``games``; the
    recording names each entrant's scene ``<scene_prefix><name>``."""
    entrants = [s if isinstance(s, Entrant) else make_entrant(s, env_cfg) for s in specs]
    env = make_eval_env(env_cfg, games, seed, "continuous", copies=len(entrants))
    for e in entrants:
        if e.policy is None:
            e.policy = RandomPolicy(env.action_spec[:games])
    policy = RoutedPolicy(entrants, games)
    result = evaluate(
        policy,
        env,
        recorder=recorder,
        record_rows=[k * games for k in range(len(entrants))],
        agents=[scene_prefix + e.name for e in entrants],
    )
    return {
        e.name: EvalResult({m: v[k * games : (k + 1) * games] for m, v in result.per_episode.items()}, result.headline)
        for k, e in enumerate(entrants)
    }


def entrant_source(spec: str) -> dict | None:
    """How a trained entrant was made: the commands, commits and seeds of its run (a pretrained
    folder's manifest says the same of the run it was exported from); None for experts and random."""
    path = Path(spec)
    if not path.exists():
        return None
    run, checkpoint = run_and_checkpoint(path)
    manifest, run_info = run / "manifest.json", run / "run.json"
    if manifest.is_file():
        data = json.loads(manifest.read_text())
        return {
            "produced_by": data["produced_by"],
            "checkpoint": data["checkpoint"],
            "checkpoint_metadata": data.get("checkpoint_metadata", {}),
        }
    if run_info.is_file():
        return {"produced_by": json.loads(run_info.read_text()), "checkpoint": checkpoint and checkpoint.name}
    return None


def tournament_record(
    results: dict[str, EvalResult], games: int, seed: int, reference: dict[str, float] | None = None
) -> dict:
    """The tournament as plain data (what its JSON file holds): per agent the headline's mean,
    95% CI and every game's value, the games, the evaluation seed and the paper's values."""
    headline = next(iter(results.values())).headline
    agents = {}
    for name, r in results.items():
        mean, half = mean_ci95(r.per_episode[headline])
        agents[name] = {
            "mean": float(mean),
            "ci95": float(half),
            "games": len(r.per_episode[headline]),
            "per_game": [float(v) for v in r.per_episode[headline]],
        }
    return {"metric": headline, "games": games, "seed": seed, "agents": agents, "reference": reference or {}}


def format_tournament(results: dict[str, EvalResult], reference: dict[str, float] | None = None) -> str:
    headline = next(iter(results.values())).headline
    d = 3 if headline == "success" else 1  # a rate needs its third decimal (0.93 is not 0.9)
    lines = [f"{'agent':<28}{headline + ' (mean +- 95% CI)':>36}{'return':>12}{'games':>7}"]
    for name, r in sorted(results.items(), key=lambda kv: -kv[1].per_episode[headline].mean()):
        mean, half = mean_ci95(r.per_episode[headline])
        ret, _ = mean_ci95(r.per_episode["return"])
        lines.append(f"{name:<28}{mean:>28.{d}f} +- {half:<6.{d}f}{ret:>12.0f}{len(r.per_episode[headline]):>7}")
    if reference:
        lines.append("paper: " + ", ".join(f"{k} {v:g}" for k, v in reference.items()))
    return "\n".join(lines)
