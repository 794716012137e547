"""Imitation on the maze: the expert's labels (PathLeader), the DAgger mixer and schedule, and a
tiny behaviour-cloning + DAgger run whose student must beat a random policy on unseen mazes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import RandomPolicy, check_env_specs

from torchrl_nav.algos.imitation import BetaSchedule, ExpertMixer
from torchrl_nav.config import plan_run
from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.tasks.maze.right_hand import PathLeader, RightHandExpert
from torchrl_nav.train import run_training

from conftest import TINY, make_cfg


def leader_on(points, lookahead=0.5):
    """A PathLeader on one polyline of world ``points``."""
    walker = RightHandExpert(1, len(points), 0.2, 0.8)
    pts = np.asarray(points, float)[None]
    walker.set_paths(np.array([0]), pts, np.array([len(points)]), np.array([len(points) - 1]))
    return PathLeader(walker, lookahead)


def test_the_label_pursues_the_walk_lookahead_beyond_the_student():
    leader = leader_on([[0, 0], [4, 0]])
    for x in (0.4, 0.8, 1.0):  # beside the walk, 0.1 s steps apart
        leader.track(np.array([[x, 0.3]]))
    assert np.allclose(leader.targets(), [[1.5, 0.0]])
    act = leader.actions(np.array([[1.0, 0.0]]), np.array([0.0]), 0.26, 1.82)
    assert np.allclose(act, [[1.0, 0.0]])  # straight at full speed towards a target straight ahead


def test_the_label_turns_right_where_the_walk_turns_right():
    leader = leader_on([[0, 0], [2, 0], [2, -2]])
    for x in (0.5, 1.0, 1.5, 1.8):
        leader.track(np.array([[x, 0.0]]))
    act = leader.actions(np.array([[1.8, 0.0]]), np.array([0.0]), 0.26, 1.82)
    assert act[0, 1] < -0.5  # w < 0: clockwise


def test_out_of_a_dead_end_the_progress_follows_the_way_out():
    # in along +x to (2, 0) and back: where both legs are equally near, the way out is the progress
    leader = leader_on([[0, 0], [2, 0], [0, 0], [0, 3]])
    for x in np.linspace(0.0, 1.8, 10):
        leader.track(np.array([[x, 0.0]]))
    assert leader.progress[0] > 2.0
    # the target is behind the student facing +x: it turns round through the left, never the right
    for dy in (-0.01, 0.0, 0.01):
        act = leader.actions(np.array([[1.8, dy]]), np.array([0.0]), 0.26, 1.82)
        assert act[0, 1] == 1.0


def test_progress_never_jumps_across_a_wall_to_a_later_part_of_the_walk():
    # a U: the return leg passes 1 m from the start; a student at the start stays at the start
    leader = leader_on([[0, 0], [5, 0], [5, 1], [0, 1]])
    leader.track(np.array([[0.2, 0.4]]))
    assert leader.progress[0] < 0.6


def test_the_expert_labels_drive_the_student_out_of_unseen_mazes_alone():
    task = make_task(
        {"name": "maze", "mode": "solo", "maze_set": "test", "cells": [4, 4]}, num_envs=16, seed=3, nthread=1
    )
    task.reset()
    done, success, collision = np.zeros(16, bool), np.zeros(16, bool), np.zeros(16, bool)
    for _ in range(task.max_steps):
        r = task.step(task.expert_action())
        end = (r.terminated | r.truncated) & ~done
        success[end], collision[end] = r.info["success"][end], r.info["collision"][end]
        done |= end
        if done.all():
            break
    assert done.all() and success.all() and not collision.any()


def test_the_env_carries_the_label_beside_the_observation():
    env = BatchedMujocoEnv(make_task({"name": "maze", "cells": [3, 3], "mode": "solo"}, num_envs=3, seed=0, nthread=1))
    check_env_specs(env)
    td = env.rollout(5)
    assert td["expert_action"].shape == (3, 5, 2) and td["expert_action"].abs().max() <= 1.0
    assert (td["next", "expert_action"][:, :-1] == td["expert_action"][:, 1:]).all()


def test_the_mixer_lets_the_expert_drive_with_probability_beta():
    torch.manual_seed(0)
    td = TensorDict(action=torch.zeros(4000, 2), expert_action=torch.ones(4000, 2), batch_size=[4000])
    mixer = ExpertMixer(beta=0.3, noise=0.0)
    out = mixer(td.clone())["action"]
    assert set(out.unique().tolist()) == {0.0, 1.0} and (out[:, 0] == out[:, 1]).all()
    assert abs(out[:, 0].mean().item() - 0.3) < 0.03
    for beta, expected in ((1.0, 1.0), (0.0, 0.0)):
        mixer.beta.fill_(beta)
        assert (mixer(td.clone())["action"] == expected).all()


def test_beta_decays_per_iteration_and_resumes_from_a_checkpoint():
    mixer = ExpertMixer(1.0, 0.0)
    schedule = BetaSchedule(mixer, start=1.0, decay=0.5, minimum=0.1)
    for _ in range(2):
        schedule.step()
    assert math.isclose(float(mixer.beta), 0.25)
    for _ in range(3):
        schedule.step()
    assert math.isclose(float(mixer.beta), 0.1, rel_tol=1e-6)  # the floor
    again = BetaSchedule(ExpertMixer(1.0, 0.0), start=1.0, decay=0.5, minimum=0.0)
    again.load_state_dict({"iteration": 2})
    assert math.isclose(float(again.mixer.beta), 0.25)


def test_imitation_needs_an_env_with_an_expert(tmp_path):
    cfg = make_cfg(TINY + ["algo=imitation", f"run_dir={tmp_path / 'run'}"])
    with pytest.raises(ConfigError, match="no expert to imitate"):
        run_training(plan_run(cfg))


@pytest.mark.parametrize("key", ["beta_start", "beta_decay", "beta_min"])
def test_beta_outside_zero_one_is_refused(key, tmp_path):
    cfg = make_cfg(
        TINY + ["env=maze", "env.cells=[3,3]", "algo=imitation", f"algo.{key}=1.5", f"run_dir={tmp_path / 'run'}"]
    )
    with pytest.raises(ConfigError, match=f"algo.{key}"):
        run_training(plan_run(cfg))


TINY_MAZE = [
    "env=maze",
    "env.mode=solo",
    "env.cells=[3,3]",
    "env.num_envs=16",
    "env.episode_seconds=120",
    "algo=imitation",
    "algo.frames_per_batch=2048",
    "algo.utd_ratio=0.0625",
    "algo.hidden=[64,64]",
    "algo.buffer_size=40000",
    "total_frames=24576",
    "eval.episodes=16",
    "eval.interval=1000",
]


@pytest.mark.slow
def test_tiny_behaviour_cloning_and_dagger_run_beats_random(tmp_path):
    cfg = make_cfg(TINY + TINY_MAZE + [f"run_dir={tmp_path / 'run'}"])
    plan = plan_run(cfg)
    final = run_training(plan)
    env = make_eval_env(cfg.env, cfg.eval.episodes, cfg.eval.seed, plan.action_mode)
    random_success = evaluate(RandomPolicy(env.action_spec), env).summary()["success"][0]
    assert random_success <= 0.1
    assert final["eval/success"] >= 0.5, final


def test_imitation_refuses_a_teacher_that_leaves_states_unlabelled(tmp_path):
    overrides = ["env=social_nav", "env.expert.enabled=true", "env.expert.label=near_people", "algo=imitation"]
    cfg = make_cfg(TINY + overrides + [f"run_dir={tmp_path / 'run'}"])
    with pytest.raises(ConfigError, match="env.expert.label"):
        run_training(plan_run(cfg))
