"""Bad input stops before any work with one sentence naming the key, the value and what is allowed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import torchrl_nav.tasks as registry
from torchrl_nav.config import plan_run, resolve_action_mode
from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks import TaskEntry, task_class

from conftest import make_cfg

ROOT = Path(__file__).resolve().parents[1]


def plan_error(tmp_path, *overrides: str) -> str:
    cfg = make_cfg([f"run_dir={tmp_path / 'run'}", *overrides])
    with pytest.raises(ConfigError) as err:
        plan_run(cfg)
    message = str(err.value)
    assert "\n" not in message
    assert not (tmp_path / "run").exists()  # nothing was created
    return message


def test_unknown_group_option_is_one_line_from_the_cli():
    for arg, key in (("env=moon", "env='moon'"), ("algo=a3c", "algo='a3c'")):
        out = subprocess.run([sys.executable, "launch/train.py", arg], cwd=ROOT, capture_output=True, text=True)
        assert out.returncode == 2
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1 and key in lines[0] and "choose one of" in lines[0]


def test_num_envs_below_one(tmp_path):
    msg = plan_error(tmp_path, "env.num_envs=0")
    assert "env.num_envs=0" in msg and ">= 1" in msg


def test_negative_learning_rate(tmp_path):
    msg = plan_error(tmp_path, "algo=ppo", "algo.lr=-0.001")
    assert "algo.lr=-0.001" in msg and "> 0" in msg
    msg = plan_error(tmp_path, "algo=sac", "algo.critic_lr=-1")
    assert "algo.critic_lr=-1" in msg


def test_missing_mjcf(tmp_path):
    msg = plan_error(tmp_path, "env.mjcf=no_such_model.xml")
    assert "env.mjcf=" in msg and "no_such_model.xml" in msg and "MJCF" in msg


def test_malformed_mjcf(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body><geom type='sphere'></body></mujoco>")
    msg = plan_error(tmp_path, f"env.mjcf={bad}")
    assert str(bad) in msg and "valid MJCF" in msg


def test_unknown_task_parameter(tmp_path):
    msg = plan_error(tmp_path, "+env.wind=3")
    assert "env.wind=3" in msg and "differential" in msg


def test_unwritable_output_folder(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    cfg = make_cfg([f"run_dir={blocker / 'run'}"])
    with pytest.raises(ConfigError, match="run_dir=.*not writable"):
        plan_run(cfg)
    assert blocker.read_text() == "not a folder"


def test_existing_run_folder_is_never_overwritten(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.csv").write_text("iteration,frames\n1,10\n")
    cfg = make_cfg([f"run_dir={run}"])
    with pytest.raises(ConfigError, match="already holds a run"):
        plan_run(cfg)
    assert (run / "metrics.csv").read_text() == "iteration,frames\n1,10\n"


def test_dqn_needs_discrete_actions(tmp_path, monkeypatch):
    msg = plan_error(tmp_path, "algo=dqn", "env.action_mode=continuous")
    assert "env.action_mode='continuous'" in msg and "discrete" in msg

    class ContinuousOnly(task_class("drone2d")):
        discrete_actions = None

    monkeypatch.setattr(registry, "ContinuousOnly", ContinuousOnly, raising=False)
    monkeypatch.setitem(registry.TASKS, "drone2d", TaskEntry("torchrl_nav.tasks:ContinuousOnly", "x"))
    cfg = make_cfg(["algo=dqn"])
    with pytest.raises(ConfigError) as err:
        resolve_action_mode(cfg.env, "dqn")
    assert "algo.name='dqn'" in str(err.value) and "no discrete action set" in str(err.value)


def test_dqn_picks_the_papers_discrete_actions(tmp_path):
    cfg = make_cfg([f"run_dir={tmp_path / 'run'}", "algo=dqn"])
    assert plan_run(cfg).action_mode == "discrete"


def test_frames_per_batch_must_fit_the_envs(tmp_path):
    msg = plan_error(tmp_path, "env.num_envs=100", "algo.frames_per_batch=1050")
    assert "algo.frames_per_batch=1050" in msg and "multiple of" in msg


def test_eval_env_changes_only_known_env_keys(tmp_path):
    msg = plan_error(tmp_path, "+eval.env.wind=3")
    assert "eval.env.wind=3" in msg and "differential" in msg
    msg = plan_error(tmp_path, "+eval.env.num_envs=4")
    assert "eval.env.num_envs=4" in msg
    msg = plan_error(tmp_path, "experiment=target_follow_transfer", "eval.env.robot=tracked")
    assert "env.robot" in msg and "tracked" in msg


def test_task_value_errors_stop_before_the_run_folder_exists(tmp_path):
    msg = plan_error(tmp_path, "experiment=target_follow_transfer", "env.robot=tracked")
    assert "env.robot='tracked'" in msg and "kinematic or wheeled" in msg


def test_transfer_pretraining_is_scored_on_the_wheeled_robot(tmp_path):
    from torchrl_nav.config import eval_env_config
    from torchrl_nav.evaluation.evaluate import make_eval_env

    cfg = make_cfg([f"run_dir={tmp_path / 'run'}", "experiment=target_follow_transfer"])
    plan_run(cfg)
    assert cfg.env.robot == "kinematic" and eval_env_config(cfg).robot == "wheeled"
    env = make_eval_env(eval_env_config(cfg), 2, 0, "continuous")
    assert env.task.mjcf == "diffdrive_wheeled.xml"


@pytest.mark.parametrize("name", sorted(p.stem for p in (ROOT / "conf" / "experiment").glob("*.yaml")))
def test_every_shipped_experiment_passes_the_start_checks(tmp_path, name):
    # an experiment file that names a key its task or algorithm does not take fails before any work
    plan = plan_run(make_cfg([f"run_dir={tmp_path / 'run'}", f"experiment={name}"]))
    assert plan.cfg.total_frames > 0


def test_networks_that_cannot_read_images_stop_before_the_run(tmp_path):
    msg = plan_error(tmp_path, "env=kuka_grasp", "algo=sac")
    assert "algo.name='sac'" in msg and "images" in msg and "algo=ppo or algo=dqn" in msg
    msg = plan_error(tmp_path, "env=kuka_grasp", "algo=dqn", "algo.dueling=true")
    assert "algo.dueling=True" in msg and "algo.dueling=false" in msg


def test_n_step_below_one(tmp_path):
    msg = plan_error(tmp_path, "algo=dqn", "algo.n_step=0")
    assert "algo.n_step=0" in msg and ">= 1" in msg


def test_unknown_action_distribution(tmp_path):
    msg = plan_error(tmp_path, "algo=ppo", "algo.distribution=beta")
    assert "algo.distribution='beta'" in msg and "tanh_normal" in msg and "normal" in msg


def test_unknown_td_loss(tmp_path):
    msg = plan_error(tmp_path, "algo=dqn", "algo.loss_function=l1")
    assert "algo.loss_function='l1'" in msg and "smooth_l1" in msg
