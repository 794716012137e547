"""PPO guided by an expert (algo.bc_coeff): the behaviour-cloning term pulls the policy's deterministic
action towards the expert's labels where there are labels, ignores unlabelled (NaN) steps, and is
refused, naming the key, on an env whose expert labels nothing."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_nav.algos import make_agent
from torchrl_nav.config import plan_run
from torchrl_nav.envs.builder import make_env
from torchrl_nav.errors import ConfigError
from torchrl_nav.train import run_training

from conftest import TINY, make_cfg, write_layout

ROOT = Path(__file__).resolve().parents[1]


def corridor_env(tmp_path, label: str):
    """Four sims of a 7 x 2.4 m corridor, a person walking towards the robot: the teacher labels states."""
    text = (
        "room: [7.0, 2.4]\nobstacles: []\nstart: [-3.0, 0.0, 0.0]\ngoal: [3.0, 0.0]\n"
        "people:\n  - {route: [[3.2, 0.1], [-3.2, 0.1]], speed: 1.1}\n"
    )
    env_cfg = OmegaConf.merge(
        OmegaConf.load(ROOT / "conf/env/social_nav.yaml"),
        {"layout_file": write_layout(tmp_path, text), "expert": {"enabled": True, "label": label, "near_people": 2.0}},
    )
    return make_env(env_cfg, 4, 0)


def ppo(env, bc_coeff: float):
    cfg = OmegaConf.merge(
        OmegaConf.load(ROOT / "conf/algo/ppo.yaml"),
        {
            "bc_coeff": bc_coeff,
            "distribution": "normal",
            "epochs": 4,
            "minibatch_size": 32,
            "hidden": [32, 32],
            "lr": 3e-3,
        },
    )
    return make_agent(cfg, env)


def rollout(env, agent):
    with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
        return env.rollout(32, agent.policy, break_when_any_done=False)


def bc_error(agent, batch) -> float:
    with torch.no_grad():
        return float(agent.bc_term(batch.reshape(-1)))


def bc_error_after_updates(tmp_path, bc_coeff: float) -> tuple[float, float, dict]:
    torch.manual_seed(0)
    env = corridor_env(tmp_path, "always")
    agent = ppo(env, bc_coeff)
    batch = rollout(env, agent)
    before = bc_error(agent, batch)
    for _ in range(10):
        terms = agent.update(batch.clone())
    return before, bc_error(agent, batch), terms


def test_the_bc_term_pulls_the_policy_towards_the_labels(tmp_path):
    before, after, terms = bc_error_after_updates(tmp_path, bc_coeff=20.0)
    assert terms["loss_bc"] > 0 and after < 0.5 * before, (before, after)
    before_ppo, after_ppo, terms = bc_error_after_updates(tmp_path, bc_coeff=0.0)  # PPO alone on the same batch
    assert before_ppo == before and after_ppo > 0.8 * before and "loss_bc" not in terms, (before, after_ppo)


def test_unlabelled_steps_leave_the_bc_term_out(tmp_path):
    torch.manual_seed(0)
    env = corridor_env(tmp_path, "never")
    agent = ppo(env, bc_coeff=20.0)
    batch = rollout(env, agent)
    assert torch.isnan(batch["expert_action"]).all() and agent.bc_term(batch.reshape(-1)) is None
    terms = agent.update(batch.clone())
    assert all(torch.isfinite(p).all() for p in agent.loss.parameters()) and "loss_bc" in terms


def test_bc_without_an_expert_is_refused_naming_the_key(tmp_path):
    cfg = make_cfg(TINY + ["env=social_nav", "algo=ppo", "algo.bc_coeff=1.0", f"run_dir={tmp_path / 'run'}"])
    with pytest.raises(ConfigError, match="algo.bc_coeff"):
        run_training(plan_run(cfg))
    assert not (tmp_path / "run").exists()
