"""Every task's rollout, bit for bit: a refactor that changes a number anywhere in a step fails here.

Each case builds the env the way training does (the composed config, the run seed, random actions from a
seeded torch generator) and hashes every tensor of a 48-step rollout of 4 envs, resets included. A change
that is meant to change behaviour updates the hash in the same commit and says why.  The same hashes
must come out on any x86-64 CPU: tests/test_portable_numbers.py recomputes them under other kernel choices."""

from __future__ import annotations

import hashlib

import pytest
import torch

from torchrl_nav.algos import make_agent
from torchrl_nav.config import plan_run
from torchrl_nav.envs.builder import make_env

from conftest import make_cfg

CASES = {
    "drone2d": (["env=drone2d"], "continuous"),
    "drone2d-discrete": (["env=drone2d"], "discrete"),
    "social_nav": (["env=social_nav"], "continuous"),
    "social_nav-safety_stop": (["env=social_nav", "env.safety_stop.enabled=true"], "continuous"),
    "maze-follow": (["env=maze"], "continuous"),
    "maze-solo": (["env=maze", "env.mode=solo"], "continuous"),
    "target_follow-kinematic": (["env=target_follow"], "continuous"),
    "target_follow-wheeled": (["env=target_follow", "env.robot=wheeled"], "continuous"),
    "kuka_grasp": (["env=kuka_grasp"], "discrete"),
}
HASHES = {
    "drone2d": "3981f5aeb3a72f83",
    "drone2d-discrete": "ea5a1fab25c52dbf",
    "kuka_grasp": "142a76fa490e228d",  # IK solves and object axes in a fixed order: the same on every CPU
    "maze-follow": "74869d05575218c7",
    "maze-solo": "cd213527ca2659a9",
    "social_nav": "29c4a55ebb964a78",  # + the encounter metrics' info keys (the old keys hash as before)
    "social_nav-safety_stop": "7bea440dccebabe4",
    # + tracking and obstacle-collision info keys (without collision and reward/collision both hash as
    # before it: bf083f6b8171e881 and 4d343ba975423498)
    "target_follow-kinematic": "03941f8336f738cc",
    "target_follow-wheeled": "11b34b9c8880e8fa",
}
# every algorithm's networks as built for a task (init order and shapes): a moved builder must build the same
AGENTS = {
    "ppo": ["env=drone2d", "algo=ppo"],
    "sac": ["env=drone2d", "algo=sac"],
    "dqn": ["env=drone2d", "algo=dqn"],
    "ddpg": ["env=target_follow", "algo=ddpg"],
    "ddpg-paper": ["experiment=target_follow_paper"],
    "imitation": ["env=maze", "algo=imitation"],
    "dqn-vision": ["env=kuka_grasp", "algo=dqn"],
    "ppo-vision": ["experiment=kuka_ppo"],
}
# (drawn under models/portable_init.py: the same bits under every ATen CPU capability)
AGENT_HASHES = {
    "ddpg": "a84b069894c5ff16",
    "ddpg-paper": "b80eb523dd488621",
    "dqn": "689f56cd970b2e26",
    "dqn-vision": "2ccfcddc07c01c76",
    "imitation": "bdaaa415b0a105ab",
    "ppo": "d6750c8cd9bcb5b0",
    "ppo-vision": "0b96d59a79ad3802",
    "sac": "6e2c29cfe7e1ea80",
}


def build_env(cfg, action_mode: str):
    return make_env(cfg.env, cfg.env.num_envs, cfg.seed, action_mode=action_mode, nthread=1)


def digest_of(named) -> str:
    digest = hashlib.sha256()
    for key, value in sorted(named, key=lambda kv: str(kv[0])):
        digest.update(str(key).encode())
        digest.update(value.detach().contiguous().numpy().tobytes())
    return digest.hexdigest()[:16]


def rollout(overrides: list[str], action_mode: str, steps: int = 48, num_envs: int = 4) -> dict:
    """Every tensor of the rollout, by its key."""
    cfg = make_cfg(overrides + [f"env.num_envs={num_envs}", "seed=3"])
    env = build_env(cfg, action_mode)
    env.set_seed(cfg.seed)
    torch.manual_seed(7)
    td = env.rollout(steps, break_when_any_done=False)
    env.close()
    return {key: td.get(key) for key in td.keys(include_nested=True, leaves_only=True)}


def rollout_hash(overrides: list[str], action_mode: str) -> str:
    return digest_of(rollout(overrides, action_mode).items())


def agent_hash(overrides: list[str]) -> str:
    cfg = make_cfg(overrides + ["env.num_envs=2", "seed=3"])
    plan = plan_run(cfg)
    env = build_env(cfg, plan.action_mode)
    torch.manual_seed(cfg.seed)
    agent = make_agent(cfg.algo, env)
    env.close()
    named = []
    for name, part in agent.components().items():
        if hasattr(part, "state_dict"):
            named += [(f"{name}.{k}", v) for k, v in part.state_dict().items() if isinstance(v, torch.Tensor)]
    return digest_of(named)


@pytest.mark.parametrize("case", sorted(CASES))
def test_rollout_unchanged(case):
    assert rollout_hash(*CASES[case]) == HASHES[case]


@pytest.mark.parametrize("algo", sorted(AGENTS))
def test_agent_networks_unchanged(algo):
    assert agent_hash(AGENTS[algo]) == AGENT_HASHES[algo]


if __name__ == "__main__":  # as this process computes them (tests/test_portable_numbers.py)
    import json
    import sys

    import numpy as np

    if sys.argv[1:2] == ["--dump"]:  # --dump CASE OUT.npz: every tensor of one case's rollout
        tensors = rollout(*CASES[sys.argv[2]])
        np.savez(sys.argv[3], **{"/".join(k) if isinstance(k, tuple) else k: v.numpy() for k, v in tensors.items()})
    else:  # every hash
        print(json.dumps({c: rollout_hash(*CASES[c]) for c in CASES} | {a: agent_hash(AGENTS[a]) for a in AGENTS}))
