"""The catalogue of bad inputs: each stops with one clear sentence (the key, the value, what is allowed),
before any work, and nothing already saved changes.  Config cases run in process (fast); the CLI
behaviour (exit code 2, no traceback, HYDRA_FULL_ERROR=1 shows one) is checked on a few of them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from torchrl_nav.config import plan_run
from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError

from conftest import make_cfg

ROOT = Path(__file__).resolve().parents[1]
SN = ["env=social_nav"]
TF = ["env=target_follow", "algo=ddpg"]


def _files(tmp_path):
    bad_xml = tmp_path / "bad.xml"
    bad_xml.write_text("<mujoco><worldbody><geom type='sphere'/></worldbody")  # unclosed
    bad_yaml = tmp_path / "room.yaml"
    bad_yaml.write_text("room: [4, oops\n")
    bad_csv = tmp_path / "path.csv"
    bad_csv.write_text("time,x,y\n0,0,0\n1,1,1\n")
    back_csv = tmp_path / "back.csv"
    back_csv.write_text("t,x,y\n0,0,0\n2,1,1\n1,2,2\n")
    no_ckpt = tmp_path / "old_run"
    no_ckpt.mkdir()
    return {"bad_xml": bad_xml, "bad_yaml": bad_yaml, "bad_csv": bad_csv, "back_csv": back_csv, "no_ckpt": no_ckpt}


# (overrides, a fragment the one-line message must contain); {name} is one of _files' paths
CONFIG_CASES = [
    (["env.num_envs=0"], "env.num_envs=0"),
    (["env.num_envs=many"], "env.num_envs='many'"),
    (["env.nthread=-1"], "env.nthread=-1"),
    (["algo.lr=-0.001"], "algo.lr=-0.001"),
    (["algo.frames_per_batch=0"], "algo.frames_per_batch=0"),
    (["algo.frames_per_batch=1000"], "multiple of env.num_envs"),
    (["total_frames=0"], "total_frames=0"),
    (["env.action_mode=sideways"], "env.action_mode='sideways'"),
    (["algo=dqn", "env.action_mode=continuous"], "runs on discrete"),
    (["env.mjcf=nowhere.xml"], "env.mjcf="),
    (["env.mjcf={bad_xml}"], "valid MJCF"),
    (["+env.wind=3"], "env.wind"),
    (["collector.name=ray"], "collector.name='ray'"),
    (["collector.num_workers=0"], "collector.num_workers=0"),
    (["logger.backends=[tensorboard]"], "logger.backends=['tensorboard']"),
    (["resume={no_ckpt}"], "resume="),
    (["init_from=/nonexistent/run"], "init_from="),
    ([*SN, "algo=dqn"], "no discrete action set"),
    ([*SN, "curriculum=four_stage", "curriculum.window=0"], "curriculum.window=0"),
    ([*SN, "curriculum=four_stage", "curriculum.gates=[{eps: 1.0}]"], "curriculum.gates"),
    ([*SN, "curriculum=four_stage", "curriculum.stages=[{num_people: 0}, {lidar: 1}]"], "curriculum.stages[1].lidar"),
    (["curriculum=four_stage"], "curriculum.stages[0].num_people"),  # drone2d has no num_people
]

# task parameters found when the env is built or its first episode drawn
TASK_CASES = [
    ("social_nav", {"num_people": 9}, "env.num_people=9"),
    ("social_nav", {"lidar": {"policy_beams": 7}}, "env.lidar.policy_beams=7"),
    ("social_nav", {"lidar": {"scale": "cubic"}}, "env.lidar.scale='cubic'"),
    ("social_nav", {"layout_file": "/nowhere/room.yaml"}, "env.layout_file="),
    ("social_nav", {"layout_file": "{bad_yaml}"}, "valid YAML"),
    ("social_nav", {"reward_terms": {"comfort": True}}, "env.reward_terms='comfort'"),
    ("social_nav", {"people_speed": [0.9, 0.2]}, "env.people_speed"),
    ("social_nav", {"room": [1.0, 1.0]}, "env.room"),
    ("target_follow", {"robot": "tank"}, "env.robot='tank'"),
    ("target_follow", {"pattern": "csv"}, "env.path_file"),
    ("target_follow", {"pattern": "csv", "path_file": "{bad_csv}"}, "env.path_file"),
    ("target_follow", {"pattern": "csv", "path_file": "{back_csv}"}, "env.path_file"),
    ("target_follow", {"observation": "lidar"}, "env.observation='lidar'"),
    ("drone2d", {"mode": "arcade"}, "env.mode='arcade'"),
]


def _fill(value, files):
    if isinstance(value, str):
        for name, path in files.items():
            value = value.replace("{" + name + "}", str(path))
        return value
    if isinstance(value, dict):
        return {k: _fill(v, files) for k, v in value.items()}
    return value


@pytest.mark.parametrize("overrides, fragment", CONFIG_CASES, ids=[" ".join(c[0]) for c in CONFIG_CASES])
def test_bad_config_stops_before_any_work(tmp_path, overrides, fragment):
    files = _files(tmp_path)
    cfg = make_cfg([f"run_dir={tmp_path / 'run'}", *[_fill(o, files) for o in overrides]])
    with pytest.raises(ConfigError) as err:
        plan_run(cfg)
    message = str(err.value)
    assert fragment in message and "\n" not in message
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("task, params, fragment", TASK_CASES, ids=[f"{c[0]}-{list(c[1])[0]}" for c in TASK_CASES])
def test_bad_task_parameters_name_the_key(tmp_path, task, params, fragment):
    files = _files(tmp_path)
    with pytest.raises(ConfigError) as err:
        make_task({"name": task, **_fill(params, files)}, num_envs=2, seed=0, nthread=1).reset()
    message = str(err.value)
    assert fragment in message and "\n" not in message


@pytest.mark.parametrize(
    "action, fragment",
    [
        (np.full((3, 2), np.nan), "hold NaN or inf"),
        (np.zeros((3, 3)), "must have shape (3, 2)"),
        (np.zeros(3), "must have shape (3, 2)"),
    ],
    ids=["nan", "wrong-width", "flat"],
)
def test_bad_actions_passed_to_an_env(action, fragment):
    task = make_task({"name": "social_nav", "num_people": 1}, num_envs=3, seed=0, nthread=1)
    task.reset()
    with pytest.raises(ValueError) as err:
        task.step(action)
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_bad_discrete_action_index():
    task = make_task({"name": "drone2d"}, num_envs=2, seed=0, nthread=1, action_mode="discrete")
    task.reset()
    with pytest.raises(ValueError, match=r"integers in \[0, 5\)"):
        task.step(np.array([0, 7]))


def _cli(*args, env=None):
    return subprocess.run(
        [sys.executable, "launch/train.py", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, **(env or {})},
    )


@pytest.mark.slow
def test_cli_prints_one_line_exit_2_and_the_traceback_only_when_asked(tmp_path):
    run = tmp_path / "run"
    quiet = _cli("env.num_envs=0", f"run_dir={run}")
    assert quiet.returncode == 2 and "Traceback" not in quiet.stderr
    assert quiet.stderr.strip().splitlines()[-1] == "error: env.num_envs=0 is not allowed: it must be an integer >= 1."
    loud = _cli("env.num_envs=0", f"run_dir={run}", env={"HYDRA_FULL_ERROR": "1"})
    assert loud.returncode == 2 and "Traceback" in loud.stderr
    assert not run.exists()


def test_init_from_networks_of_other_shapes_is_one_sentence_and_leaves_no_folder(tiny_sac_run, tmp_path):
    """The layer sizes are known once the networks are built: the refusal comes then, and the fresh run's
    folder goes with it."""
    from torchrl_nav.config import plan_run
    from torchrl_nav.train import run_training

    from conftest import TINY, TINY_SAC_RUN

    run = tmp_path / "finetune"
    cfg = make_cfg([*TINY, *TINY_SAC_RUN, "algo.hidden=[16,16]", f"init_from={tiny_sac_run.run_dir}", f"run_dir={run}"])
    with pytest.raises(ConfigError) as err:
        run_training(plan_run(cfg))
    message = str(err.value)
    assert message.startswith("init_from=") and "networks do not fit" in message and "\n" not in message
    assert not run.exists()
