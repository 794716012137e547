"""docs/add_a_task.md works as written: its code blocks, written out as a reader would, make a task that
passes TorchRL's and Gymnasium's env checks and that a tiny PPO run learns.

Nothing here restates the tutorial's code: every block of the page whose first line names a file
(``# file: goal_reach/task.py``, ``<!-- file: goal_reach/goal_reach.xml -->``) is written under a temporary
folder, which goes on sys.path as the reader's project folder would.
"""

from __future__ import annotations

import dataclasses
import importlib
import re
import sys

import gymnasium
import numpy as np
import pytest
import torch
import yaml
from gymnasium.utils.env_checker import check_env
from torchrl.envs.utils import RandomPolicy, check_env_specs

from torchrl_nav.config import plan_run
from torchrl_nav.envs.builder import ENV_CORE_KEYS, make_env
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.paths import REPO_ROOT
from torchrl_nav.tasks import TASKS, task_class
from torchrl_nav.train import run_training

from conftest import make_cfg

DOC = REPO_ROOT / "docs" / "add_a_task.md"
BLOCK = re.compile(r"^```[^\n]*\n(.*?)^```", re.S | re.M)  # a fenced block's body
MARK = re.compile(r"^(?:#|<!--)\s*file:\s*(\S+)")  # its first line, when it names the file it is
NAME, GYM_ID = "goal_reach", "torchrl_nav/GoalReach-v0"
FILES = (
    "goal_reach/__init__.py",
    "goal_reach/task.py",
    "goal_reach/goal_reach.xml",
    "conf/env/goal_reach.yaml",
)
# the tiny run: 16 sims x 64 steps a batch, 16 batches (16384 steps, ~15 s on 2 cores); only the final evaluation
TINY_PPO = [
    "env.num_envs=16",
    "env.nthread=1",
    "algo=ppo",
    "algo.frames_per_batch=1024",
    "algo.minibatch_size=256",
    "algo.lr=1e-3",
    "total_frames=16384",
    "progress=false",
    "logger=none",
    "eval.episodes=32",
    "eval.interval=1000",
    "eval.record_envs=0",
    "checkpoint.interval=1000",
]


def tutorial_files() -> dict[str, str]:
    """{path: text} of every block of the page that names its file."""
    files = {}
    for body in BLOCK.findall(DOC.read_text()):
        mark = MARK.match(body)
        if mark:
            files[mark.group(1)] = body
    return files


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    """The reader's project folder, holding the tutorial's files, importable; the task registered by
    importing the package (the tutorial's __init__.py). Afterwards the registry, the Gymnasium registry and
    sys.modules are as they were, so no other test sees the tutorial's task."""
    root = tmp_path_factory.mktemp("tutorial")
    for rel, text in tutorial_files().items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    assert NAME not in TASKS
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(root))
        importlib.import_module("goal_reach")
        try:
            yield root
        finally:
            TASKS.pop(NAME, None)
            gymnasium.registry.pop(GYM_ID, None)
            for module in [m for m in sys.modules if m == "goal_reach" or m.startswith("goal_reach.")]:
                del sys.modules[module]


def env_yaml(root) -> dict:
    return yaml.safe_load((root / "conf/env/goal_reach.yaml").read_text())


def test_the_tutorial_is_one_folder_one_mjcf_one_yaml_and_under_200_lines(project):
    assert sorted(tutorial_files()) == sorted(FILES)
    python = [rel for rel in FILES if rel.endswith(".py")]
    lines = sum(len((project / rel).read_text().splitlines()) for rel in python)
    assert lines < 200, f"the tutorial's Python is {lines} lines"
    assert NAME in TASKS and GYM_ID in gymnasium.registry
    # the YAML holds the dataclass defaults, so the Gymnasium env (built from the defaults) is the trained task
    params = {k: v for k, v in env_yaml(project).items() if k not in ENV_CORE_KEYS}
    defaults = dataclasses.asdict(task_class(NAME).params_cls())
    assert params == defaults


def test_torchrl_env_passes_check_env_specs(project):
    env = make_env(env_yaml(project), num_envs=4, seed=0, nthread=1)
    check_env_specs(env)
    torch.manual_seed(0)
    td = env.rollout(200, break_when_any_done=False)  # long enough for episodes to end and reset
    terms = td["next", "info", "reward"]
    total = sum(terms[k] for k in ("progress", "arrival", "collision"))
    torch.testing.assert_close(total, td["next", "reward"].squeeze(-1))
    assert td["next", "done"].any()
    assert env.observation_spec["observation"].shape[-1] == 14  # 12 LiDAR sectors and the goal (x, y)


def test_gymnasium_id_passes_the_env_checker(project):
    env = gymnasium.make(GYM_ID)
    # the checker wants the raw env: on gymnasium.make's wrappers (PassiveEnvChecker, OrderEnforcing) it warns
    # that it is checking the wrappers; the shipped tasks are checked the same way (test_env_core.py)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    obs2, reward, *_ = env.step(env.action_space.sample())
    assert obs.shape == obs2.shape == (14,) and np.isfinite(reward)


@pytest.mark.slow
def test_tiny_ppo_run_beats_a_random_policy(project, tmp_path):
    # the tutorial copies its YAML into the checkout's conf/env/; the test must not write there (the working
    # tree is shared), so it puts the project's conf/ on Hydra's search path: `env=goal_reach` composes the same
    # config. (launch/train.py takes env= options from conf/env/ only, so a reader copies the file there.)
    cfg = make_cfg(
        [f"hydra.searchpath=[file://{project / 'conf'}]", "env=goal_reach", *TINY_PPO, f"run_dir={tmp_path / 'run'}"]
    )
    TASKS.pop(NAME)  # a fresh process has not imported goal_reach: the YAML's task: key registers it
    plan = plan_run(cfg)
    assert TASKS[NAME].target == env_yaml(project)["task"]
    env = make_eval_env(cfg.env, cfg.eval.episodes, cfg.eval.seed, plan.action_mode)
    torch.manual_seed(0)  # RandomPolicy samples from torch's generator: the same random actions every run
    random = evaluate(RandomPolicy(env.action_spec), env).summary()
    final = run_training(plan)
    trained = {k: final[f"eval/{k}"] for k in ("return", "success")}
    # measured (seed 0, 2026-12-18): random return -8.9, success 0.0; trained return 31.4, success 1.0. A
    # policy that stands still scores 0: the margin asks for driving to the goals, not only avoiding walls
    assert trained["return"] > random["return"][0] + 20.0, (trained, random)
    assert trained["success"] >= 0.5 > random["success"][0], (trained, random)
    assert (plan.run_dir / "metrics.csv").is_file()
