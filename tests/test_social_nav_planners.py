"""social_nav's classical planners (ORCA, social force, DWA, standing still) and the field's encounter
metrics: the observation read back equals the sim's geometry, the planners honour the robot's limits
and do their job, and each metric measures what its name says."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from torchrl_nav.config import plan_run
from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.evaluation.scripted import EXPERT_POLICIES
from torchrl_nav.tasks.social_nav.observation import ApproachFeatures, ObservationLayout
from torchrl_nav.tasks.social_nav.planners import PLANNERS
from torchrl_nav.tasks.social_nav.rules import encounter_rules
from torchrl_nav.train import run_training

from conftest import TINY, make_cfg, write_layout

ENV = OmegaConf.load("conf/env/social_nav.yaml")


@pytest.fixture(scope="module")
def layout():
    return ObservationLayout.of(ENV)


def test_decoded_observation_is_the_sims_geometry(layout):
    task = make_task(ENV, 8, 3, nthread=1)
    obs = torch.as_tensor(task.reset())
    d = layout.decode(obs)
    pos, yaw = task.robot_pose()
    assert torch.allclose(d.goal_distance.double(), torch.as_tensor(np.linalg.norm(task.goal - pos, axis=1)), atol=1e-5)
    # the nearest decoded return is the scan's nearest (clipped to the sensor's range)
    nearest = d.points.norm(dim=-1).amin(1).double()
    assert torch.allclose(nearest, torch.as_tensor(np.clip(task.scan.min(1), layout.range_min, None)), atol=1e-4)
    # tracked people: their positions in the robot's frame
    c, s = np.cos(yaw), np.sin(yaw)
    for i in range(8):
        for slot in np.nonzero(d.people_mask[i].numpy())[0]:
            world = np.array(
                [
                    pos[i, 0] + c[i] * d.people_pos[i, slot, 0] - s[i] * d.people_pos[i, slot, 1],
                    pos[i, 1] + s[i] * d.people_pos[i, slot, 0] + c[i] * d.people_pos[i, slot, 1],
                ]
            )
            assert np.linalg.norm(task.crowd.pos[i] - world, axis=1).min() < 1e-4


def test_action_is_the_inverse_of_the_tasks_commands(layout):
    task = make_task(ENV, 5, 0, nthread=1)
    v = torch.tensor([0.0, 0.1, 0.26, 0.2, 0.05], dtype=torch.float64)
    w = torch.tensor([0.0, -1.82, 1.0, 0.5, -0.3], dtype=torch.float64)
    cmd = task.commands(layout.action(v, w).numpy())
    assert np.allclose(cmd, np.stack([v, w], 1), atol=1e-9)


def scored(name: str, episodes: int, seed: int = 1000, **env) -> dict:
    cfg = OmegaConf.merge(ENV, env)
    policy = EXPERT_POLICIES["social_nav"][name](cfg)
    return evaluate(policy, make_eval_env(cfg, episodes, seed, "continuous")).summary()


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_every_planner_stays_within_the_robots_limits(name, layout):
    task = make_task(ENV, 16, 5, nthread=1)
    obs = task.reset()
    planner = PLANNERS[name](layout)
    for _ in range(10):
        action = planner(torch.as_tensor(obs))
        assert action.shape == (16, 2) and bool((action.abs() <= 1.0).all()), name
        obs = task.step(action.numpy()).obs


def test_standing_still_never_moves_and_never_reaches_the_goal():
    s = scored("stand_still", 8, episode_seconds=10.0)
    assert s["path_length_m"][0] < 0.02 and s["success"][0] == 0.0 and s["timeout"][0] == 1.0
    assert s["robot_intrusion_ratio"][0] == 0.0  # people who walk up to a still robot are not its intrusion


@pytest.mark.parametrize("name", ["orca", "social_force", "dwa"])
def test_each_planner_reaches_goals_in_an_empty_room(name):
    s = scored(name, 16, num_people=0, obstacles=[])
    assert s["success"][0] >= 0.9, (name, s["success"])
    assert s["spl"][0] > 0.7, (name, s["spl"])  # close to a straight drive


@pytest.mark.slow
def test_orca_and_dwa_beat_the_social_force_model_among_obstacles_and_people():
    """The baselines are real planners: among the default room's obstacles and people ORCA and DWA reach
    the goal more often than the social force model, and ORCA never hits an obstacle or a wall."""
    straight = scored("social_force", 32)  # the weakest planner as the floor
    orca, dwa = scored("orca", 32), scored("dwa", 32)
    assert orca["collision_obstacle"][0] == 0.0 and orca["collision_wall"][0] == 0.0
    assert dwa["success"][0] > straight["success"][0] and orca["success"][0] > straight["success"][0]


def encounter(robot_vel, person_pos, person_vel, intimate=0.45, contact=0.46):
    out = np.zeros((1, 3))
    encounter_rules(
        np.zeros((1, 2)),
        np.array([robot_vel], float),
        np.array([[person_pos]], float),
        np.array([[person_vel]], float),
        np.ones((1, 1), bool),
        contact,
        intimate,
        5,
        0.2,
        10.0,
        out,
    )
    return out[0]


def test_robot_attributable_intrusion_needs_the_robots_own_closing_velocity():
    near = (0.8, 0.0)  # 0.34 m gap: inside the 0.45 m intimate zone
    assert encounter((0.2, 0.0), near, (0.0, 0.0))[0] == 1.0  # the robot drives at the person
    assert encounter((0.0, 0.0), near, (-1.0, 0.0))[0] == 0.0  # the person walks into a still robot
    assert encounter((-0.2, 0.0), near, (-1.0, 0.0))[0] == 0.0  # the robot backs away
    assert encounter((0.2, 0.0), (2.0, 0.0), (0.0, 0.0))[0] == 0.0  # closing, but outside the zone


def test_crowdnav_intrusion_is_overlap_with_the_persons_predicted_positions():
    # a person 1 m ahead walking at the robot at 1 m/s reaches it within the 1-s prediction
    assert encounter((0.0, 0.0), (1.0, 0.0), (-1.0, 0.0))[1] == 1.0
    assert encounter((0.0, 0.0), (1.0, 0.0), (1.0, 0.0))[1] == 0.0  # walking away
    assert encounter((0.0, 0.0), (3.0, 0.0), (-1.0, 0.0))[1] == 0.0  # not within 1 s


def test_time_to_collision_head_on_and_passing():
    ttc = encounter((0.5, 0.0), (2.0, 0.0), (-0.5, 0.0))[2]
    assert math.isclose(ttc, (2.0 - 0.46) / 1.0, rel_tol=1e-9)
    assert encounter((0.5, 0.0), (2.0, 1.0), (-0.5, 0.0))[2] == 10.0  # passes 1 m apart: never, capped
    assert encounter((0.0, 0.0), (0.4, 0.0), (0.0, 0.0))[2] == 0.0  # already touching


def test_episode_metrics_spl_and_a_contact_gap_of_zero():
    """SPL is the straight-line share of the path on success (0 on failure); a person overlapping the
    robot gives a minimum gap of 0, never a negative distance; nobody around gives nan."""
    task = make_task(ENV, 3, 0, nthread=1)
    n = 3
    info = {k: np.zeros(n) for k in task.info_keys}
    info.update(
        success=np.array([True, True, False]),
        shortest_path=np.array([2.0, 2.0, 2.0]),
        path_length=np.array([2.0, 4.0, 1.0]),
        min_person_gap=np.array([-0.05, 0.3, np.nan]),
        episode_length=np.full(n, 10),
        episode_return=np.zeros(n),
    )
    for key in ("collision", "collision_wall", "collision_obstacle", "collision_person", "timeout"):
        info[key] = np.zeros(n, bool)
    m = task.episode_metrics(info)
    assert np.allclose(m["spl"], [1.0, 0.5, 0.0])
    assert m["min_person_gap_m"][0] == 0.0 and m["min_person_gap_m"][1] == 0.3 and np.isnan(m["min_person_gap_m"][2])


def test_the_robot_intrusion_reward_charges_exactly_the_robots_own_intrusions():
    """env.reward.robot_intrusion is paid on the steps robot_intrusion_ratio counts, and only on those."""
    rewards, counts = [], []
    for weight in (0.0, -1.0):
        cfg = OmegaConf.merge(ENV, {"num_people": 5, "reward": {"robot_intrusion": weight}})
        task = make_task(cfg, 16, 4, nthread=1)
        task.reset()
        per_step, steps = [], []
        for _ in range(40):
            r = task.step(np.tile([[1.0, 0.3]], (16, 1)))
            per_step.append(r.reward.copy())
            steps.append(r.info["robot_intrusion_steps"].copy())
        rewards.append(np.array(per_step))
        counts.append(np.array(steps))
    assert np.array_equal(counts[0], counts[1])  # the same episodes: the penalty changes no motion
    new = np.diff(np.concatenate([np.zeros((1, 16)), counts[0]]), axis=0)
    new = np.where(new < 0, counts[0], new)  # an episode that restarted counts from its own start
    assert new.sum() > 0
    assert np.allclose(rewards[1] - rewards[0], -1.0 * new)


def test_the_time_to_collision_reward_charges_a_person_walking_at_the_robot_before_the_contact():
    """env.reward.time_to_collision costs w x (1 - ttc / ttc_horizon) per step, from the step the constant-velocity
    collision is within the horizon: in the corridor, a robot standing in a person's line pays it before the
    person reaches it; the penalty moves nothing."""
    corridor = OmegaConf.merge(ENV, {"layout_file": "scenarios/social_nav/frontal_corridor.yaml"})
    runs = []
    for weight in (0.0, -1.0):
        task = make_task(OmegaConf.merge(corridor, {"reward": {"time_to_collision": weight}}), 8, 3, nthread=1)
        task.reset()
        rows = []
        for _ in range(30):
            r = task.step(np.zeros((8, 2)))
            ttc = task._encounters[:, 2].copy()
            rows.append((r.reward.copy(), ttc, r.info["collision_person"].copy(), r.info["min_ttc"].copy()))
        runs.append(rows)
    for (r0, _, _, m0), (r1, ttc1, _, m1) in zip(*runs, strict=True):
        assert np.array_equal(m0, m1)  # the same motion
        assert np.allclose(r1 - r0, -np.clip(1.0 - ttc1 / 4.0, 0.0, 1.0))
    paid = np.array([r1 - r0 for (r0, *_), (r1, *_) in zip(*runs, strict=True)])
    hits = np.array([row[2] for row in runs[0]])
    hit_envs = np.flatnonzero(hits.any(0))
    assert hit_envs.size > 0
    for i in hit_envs:  # charged on the steps before the first contact
        first = int(np.argmax(hits[:, i]))
        assert first > 0 and (paid[:first, i] < 0).any()


def test_a_ttc_horizon_out_of_range_is_named():
    with pytest.raises(ConfigError) as err:
        make_task(OmegaConf.merge(ENV, {"reward": {"ttc_horizon": 0.0}}), 1, 0, nthread=1)
    assert err.value.key == "env.reward.ttc_horizon"


def test_a_social_nav_tournament_prints_success_with_three_decimals():
    from torchrl_nav.evaluation.tournament import format_tournament, run_tournament

    results = run_tournament(["stand_still", "orca"], OmegaConf.merge(ENV, {"episode_seconds": 4.0}), 3, 1000)
    table = format_tournament(results)
    assert "success" in table.splitlines()[0]
    assert any(line.startswith("stand_still") and "0.000 +- " in line for line in table.splitlines())


def approach_features(tmp_path, person_y: float):
    """A person 3 m ahead of the robot walking at it at 1 m/s, ``person_y`` m to the robot's left, and the
    robot standing: the features ApproachFeatures appends to that observation."""
    text = (
        "room: [8.0, 4.0]\nobstacles: []\nstart: [-3.0, 0.0, 0.0]\ngoal: [3.0, 0.0]\n"
        "people:\n  - {route: [[3.0, 0.0], [-3.0, 0.0]], speed: 1.0}\n"
    )
    env_cfg = OmegaConf.merge(ENV, {"layout_file": write_layout(tmp_path, text), "policy_features": "approach"})
    task = make_task(env_cfg, 1, 0, nthread=1)
    task.reset()
    centre, _ = task.robot_pose()
    task.crowd.pos[0, 0] = centre[0] + [3.0, person_y]
    task.crowd.vel[0, 0] = [-1.0, 0.0]
    obs = torch.as_tensor(task._observe()[:1])
    features = task.policy_features()
    assert isinstance(features, ApproachFeatures) and features.extra == 3 * task.observed_people
    out = features(obs)
    assert torch.equal(out[:, : obs.shape[1]], obs)  # the observation passes through unchanged
    layout = ObservationLayout.of_task(task)
    return out[0, obs.shape[1] :].reshape(task.observed_people, 3), layout


@pytest.mark.parametrize("person_y", [0.0, 1.0, -1.0])
def test_approach_features_say_where_and_when_a_person_passes(tmp_path, person_y):
    features, layout = approach_features(tmp_path, person_y)
    closest, when = features[0, :2] * layout.range_max, features[0, 2] * 6.0
    assert abs(float(when) - 3.0) < 0.05  # 3 m closing at 1 m/s
    assert abs(float(closest[0])) < 0.05 and abs(float(closest[1]) - person_y) < 0.05  # beside the robot, that side
    assert torch.count_nonzero(features[1:]) == 0  # empty slots stay zero


def test_policy_features_are_refused_by_networks_that_would_ignore_them(tmp_path):
    cfg = make_cfg(TINY + ["env=social_nav", "env.policy_features=approach", "algo=sac", f"run_dir={tmp_path / 'run'}"])
    with pytest.raises(ConfigError, match="env.policy_features"):
        run_training(plan_run(cfg))
