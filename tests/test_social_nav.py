"""social_nav: LiDAR geometry, the crowd, every termination kind, each reward term, layouts and their errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from torchrl.envs.utils import check_env_specs

from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.sim.geometry2d import Shapes, signed_distance
from torchrl_nav.tasks.social_nav.pedestrians import CrowdParams, SocialForceCrowd
from torchrl_nav.tasks.social_nav.rooms import load_layout

from conftest import write_layout

STILL = np.array([[-1.0, 0.0]])  # v = 0 (the action's v spans [0, 0.26] m/s), w = 0
AHEAD = np.array([[1.0, 0.0]])  # full speed ahead


def task_of(num_envs=1, seed=0, **params):
    params.setdefault("num_people", 0)
    return make_task({"name": "social_nav", **params}, num_envs=num_envs, seed=seed)


def step(task, action, times=1):
    for _ in range(times):
        result = task.step(np.repeat(action, task.num_envs, axis=0))
    return result


# ---- sensors ----------------------------------------------------------------------------


def test_lidar_ranges_match_known_geometry(corridor):
    task = task_of(layout_file=corridor)
    task.reset()
    scan = task.scan[0]
    angles = task.lidar.angles
    ahead = np.argmin(np.abs(angles))
    behind = np.argmin(np.abs(np.abs(angles) - math.pi) if angles.max() < math.pi + 1e-9 else np.abs(angles - math.pi))
    left = np.argmin(np.abs(angles - math.pi / 2))
    # the cylinder's near face is 1.5 - 0.25 m ahead; the walls' inner faces are 2 m away
    assert scan[ahead] == pytest.approx(1.5 - 0.25 + 0.0, abs=1e-3)
    assert scan[behind] == pytest.approx(2.0, abs=1e-3)
    assert scan[left] == pytest.approx(2.0, abs=1e-3)
    # beams beyond range read inf; the policy sees them at range_max / range_max = 1
    far = task_of(layout_file=corridor, lidar={"range_max": 1.0, "policy_beams": 40})
    far.reset()
    assert np.isinf(far.scan[0, left]) and far.lidar.observe(far.scan)[0].max() == pytest.approx(1.0)


def test_policy_beams_keep_the_nearest_return_of_each_sector(corridor):
    task = task_of(layout_file=corridor)
    obs = task.reset()
    sectors = task.lidar.observe(task.scan)
    assert sectors.shape == (1, 40)
    # sector 0 is centred on the heading, so it holds the cylinder's 1.25 m, log-scaled over 0.12-3.5 m
    assert sectors[0, 0] == pytest.approx(math.log(1.25 / 0.12) / math.log(3.5 / 0.12), abs=1e-3)
    assert np.allclose(obs[0, :40], sectors[0], atol=1e-6)  # the compiled observation agrees
    linear = task_of(layout_file=corridor, lidar={"scale": "linear", "policy_beams": 40})
    assert linear.reset()[0, 0] == pytest.approx(1.25 / 3.5, abs=1e-3)


def test_lidar_does_not_see_the_robot_or_the_goal(corridor):
    task = task_of(layout_file=corridor)
    task.reset()
    assert task.scan[0].min() > task.p.collision_radius  # no return from its own body


# ---- geometry and the crowd ---------------------------------------------------------------


def test_signed_distance_of_box_and_circle():
    shapes = Shapes(
        center=np.array([[[0.0, 0.0], [3.0, 0.0]]]),
        yaw=np.array([[math.pi / 2, 0.0]]),
        half=np.array([[1.0, 0.5], [0.0, 0.0]]),
        radius=np.array([0.0, 0.5]),
        is_box=np.array([True, False]),
    )
    points = np.array([[[0.0, 2.0], [2.0, 0.0], [0.0, 0.0], [3.0, 0.2]]])
    dist, normal = signed_distance(points, shapes, normals=True)
    # the box is turned 90 deg: it spans |x| <= 0.5, |y| <= 1
    assert dist[0, 0, 0] == pytest.approx(1.0) and np.allclose(normal[0, 0, 0], [0, 1], atol=1e-9)
    assert dist[0, 1, 0] == pytest.approx(1.5) and np.allclose(normal[0, 1, 0], [1, 0], atol=1e-9)
    assert dist[0, 2, 0] == pytest.approx(-0.5)  # inside: minus the distance to the nearest face
    assert dist[0, 1, 1] == pytest.approx(0.5) and np.allclose(normal[0, 1, 1], [-1, 0])
    assert dist[0, 3, 1] == pytest.approx(-0.3)


def empty_room(n=1, half=3.0):
    t = 0.1
    centers = np.array([[0, half + t / 2], [0, -half - t / 2], [half + t / 2, 0], [-half - t / 2, 0]])
    return Shapes(
        center=np.repeat(centers[None], n, 0),
        yaw=np.zeros((n, 4)),
        half=np.array([[half + t, t / 2]] * 2 + [[t / 2, half + t]] * 2),
        radius=np.zeros(4),
        is_box=np.ones(4, bool),
    )


def test_people_walking_head_on_pass_each_other_without_touching():
    crowd = SocialForceCrowd(CrowdParams(), num_envs=1, max_people=2)
    crowd.active[:] = True
    crowd.pos[0] = [[-2.0, 0.05], [2.0, -0.05]]
    crowd.goal[0] = [[2.5, 0.0], [-2.5, 0.0]]
    crowd.speed[:] = 0.8
    robot = np.array([[0.0, 2.5]])  # out of the way
    closest = np.inf
    for _ in range(60):
        crowd.step(0.2, empty_room(), robot, 0.21)
        closest = min(closest, np.linalg.norm(crowd.pos[0, 0] - crowd.pos[0, 1]))
    assert closest > 2 * crowd.p.radius  # they swerved
    assert crowd.pos[0, 0, 0] > 1.5 and crowd.pos[0, 1, 0] < -1.5  # and got past


def test_people_avoid_a_robot_standing_in_their_way_and_stay_inside_walls():
    crowd = SocialForceCrowd(CrowdParams(), num_envs=1, max_people=1)
    crowd.active[:] = True
    crowd.pos[0, 0] = [-2.0, 0.02]
    crowd.goal[0, 0] = [2.5, 0.0]
    crowd.speed[:] = 0.8
    robot = np.array([[0.0, 0.0]])
    gaps = []
    for _ in range(60):
        crowd.step(0.2, empty_room(), robot, 0.21)
        gaps.append(np.linalg.norm(crowd.pos[0, 0] - robot[0]) - crowd.p.radius - 0.21)
        assert (np.abs(crowd.pos[0, 0]) <= 3.0 - crowd.p.radius + 1e-6).all()
    assert min(gaps) > 0.0 and crowd.pos[0, 0, 0] > 1.5


def test_people_never_end_up_inside_an_obstacle():
    room = empty_room()
    pillar = Shapes(
        center=np.concatenate([room.center, [[[0.0, 0.0]]]], axis=1),
        yaw=np.zeros((1, 5)),
        half=np.concatenate([room.half, [[0.0, 0.0]]]),
        radius=np.append(room.radius, 0.5),
        is_box=np.append(room.is_box, False),
    )
    crowd = SocialForceCrowd(CrowdParams(wall_strength=0.0), num_envs=1, max_people=1)  # only the projection
    crowd.active[:] = True
    crowd.pos[0, 0] = [-2.0, 0.0]
    crowd.goal[0, 0] = [2.5, 0.0]
    crowd.speed[:] = 0.8
    for _ in range(40):
        crowd.step(0.2, pillar, np.array([[0.0, 2.8]]), 0.21)
        assert np.linalg.norm(crowd.pos[0, 0]) >= 0.5 + crowd.p.radius - 1e-6


def test_inactive_slots_stay_parked_and_unobserved():
    task = task_of(num_envs=2, num_people=1, max_people=3, observed_people=3)
    obs = task.reset()
    assert task.crowd.active.sum(axis=1).tolist() == [1, 1]
    people = obs[:, -15:].reshape(2, 3, 5)
    assert (people[:, 0, 4] == 1).all() and (people[:, 1:] == 0).all()  # mask, then zero padding


# ---- terminations -------------------------------------------------------------------------


def test_driving_into_the_obstacle_is_an_obstacle_collision(corridor):
    task = task_of(layout_file=corridor)
    task.reset()
    for _ in range(60):
        r = step(task, AHEAD)
        if r.terminated[0]:
            break
    assert r.info["collision_obstacle"][0] and not r.info["collision_wall"][0] and not r.info["success"][0]
    assert r.info["reward/safety"][0] <= task.rw["collision"]


def test_driving_into_a_wall_is_a_wall_collision(corridor):
    task = task_of(layout_file=corridor)
    task.reset()
    task.set_robot_pose(np.array([0]), np.array([[0.0, 1.5]]), np.array([math.pi / 2]))
    r = step(task, AHEAD, 12)
    assert r.terminated[0] and r.info["collision_wall"][0] and not r.info["collision_obstacle"][0]


def test_a_person_touching_the_robot_is_a_person_collision(corridor):
    task = task_of(layout_file=corridor, max_people=1)
    task.reset()
    task.crowd.active[0, 0] = True
    task.crowd.speed[0, 0] = 0.5
    task.crowd.pos[0, 0] = [0.0, 0.3]  # 0.3 m centre to centre < 0.25 + 0.21, even after it shies away
    task.crowd.goal[0, 0] = [0.0, 0.0]
    r = step(task, STILL)
    assert r.terminated[0] and r.info["collision_person"][0]


def test_reaching_the_goal_is_success(corridor):
    task = task_of(layout_file=corridor)
    task.reset()
    task.set_robot_pose(np.array([0]), np.array([[-0.6, 0.0]]), np.array([math.pi]))
    task.goal_distance[0] = 0.9
    for _ in range(30):
        r = step(task, AHEAD)
        if r.terminated[0]:
            break
    assert r.info["success"][0] and not r.info["collision"][0]
    assert r.info["reward/efficiency"][0] > task.rw["goal"]


def test_time_limit_truncates_and_reports_timeout(corridor):
    task = task_of(layout_file=corridor, episode_seconds=1.0)
    task.reset()
    for _ in range(4):
        assert not step(task, STILL).truncated[0]
    r = step(task, STILL)
    assert r.truncated[0] and not r.terminated[0] and r.info["timeout"][0]


# ---- rewards ------------------------------------------------------------------------------


def test_efficiency_is_progress_plus_time_penalty(corridor):
    task = task_of(layout_file=corridor)
    task.reset()
    task.set_robot_pose(np.array([0]), np.array([[0.0, 0.0]]), np.array([math.pi]))  # toward the goal
    before = task.goal_distance[0]
    r = step(task, AHEAD)
    progress = before - r.info["goal_distance"][0]
    assert progress > 0.01
    assert r.info["reward/efficiency"][0] == pytest.approx(task.rw["progress"] * progress + task.rw["time"])


def test_proximity_penalty_grows_inside_the_safety_margin(corridor):
    task = task_of(layout_file=corridor)
    task.reset()
    penalties = []
    for x in (0.5, 0.9, 0.95):  # the cylinder's face is at 1.25 m
        task.set_robot_pose(np.array([0]), np.array([[x, 0.0]]), np.array([math.pi / 2]))
        penalties.append(step(task, STILL).info["reward/safety"][0])
    assert penalties[0] == 0.0 and penalties[2] < penalties[1] < 0.0


def test_social_penalty_inside_personal_space_and_switching_it_off(corridor):
    rewards = {}
    for on in (True, False):
        task = task_of(
            layout_file=corridor, max_people=1, reward_terms={"safety": True, "efficiency": True, "social": on}
        )
        task.reset()
        task.crowd.active[0, 0] = True
        task.crowd.pos[0, 0] = [0.0, 1.0]  # gap 1.0 - 0.25 - 0.21 = 0.54 m: personal, not intimate
        task.crowd.goal[0, 0] = [0.0, 1.0]
        r = step(task, STILL)
        rewards[on] = r.info["reward/social"][0]
        assert r.info["personal_steps"][0] == 1 and r.info["intimate_steps"][0] == 0
    gap = 1.0 - 0.25 - 0.21
    assert rewards[True] == pytest.approx(task.rw["personal"] * (1.2 - gap) / 1.2, rel=0.05)
    assert rewards[False] == 0.0


def test_reward_switches_take_effect_at_each_sims_next_reset():
    task = task_of(num_envs=2)
    task.reset()
    task.p.reward_terms = {"safety": True, "efficiency": False, "social": True}
    task.reset(np.array([1]))
    r = step(task, AHEAD)
    assert r.info["reward/efficiency"][1] == 0.0 and r.info["reward/efficiency"][0] != 0.0


def test_number_of_people_changes_between_episodes():
    task = task_of(num_envs=2, num_people=1, max_people=3)
    task.reset()
    task.p.num_people = 3
    task.reset(np.array([0]))
    assert task.crowd.active.sum(axis=1).tolist() == [3, 1]


# ---- episodes and layouts -----------------------------------------------------------------


def test_random_layouts_keep_the_clearances_that_make_them_solvable():
    task = task_of(num_envs=64, num_people=3)
    for _ in range(3):
        task.reset()
        base = task.num_walls
        centers, radius = task.shapes.center[:, base:], task.shapes.bounding_radius[base:]
        d = np.linalg.norm(centers[:, :, None] - centers[:, None, :], axis=-1)
        need = radius[:, None] + radius[None, :] + task.p.min_gap
        off_diagonal = ~np.eye(len(radius), dtype=bool)
        assert (d[:, off_diagonal] >= need[off_diagonal] - 1e-9).all()
        pos, _ = task.robot_pose()
        clear = signed_distance(np.stack([pos, task.goal], axis=1), task.shapes).min(axis=-1)
        assert (clear >= task.p.collision_radius + task.p.spawn_clearance - 1e-9).all()
        assert (np.linalg.norm(task.goal - pos, axis=1) >= task.p.goal_min_distance).all()


def test_episodes_depend_on_the_env_id_not_on_num_envs():
    small, big = task_of(num_envs=2, num_people=2), task_of(num_envs=5, num_people=2)
    small.reset(), big.reset()
    assert np.allclose(small.goal, big.goal[:2]) and np.allclose(small.shapes.center, big.shapes.center[:2])
    assert np.allclose(small.crowd.pos[:, :2], big.crowd.pos[:2, :2])


def test_check_env_specs():
    check_env_specs(BatchedMujocoEnv(task_of(num_envs=4, num_people=2)))


def test_layout_file_is_loaded(tmp_path):
    path = write_layout(
        tmp_path,
        """
room: [6.0, 4.0]
walls: [[0.0, -2.0, 0.0, 0.5]]
obstacles:
  - {shape: box, size: [0.3, 0.2], pos: [1.5, 1.0], yaw: 0.4}
people:
  - {route: [[-2, 1.5], [2, 1.5]], speed: 0.8}
""",
    )
    layout = load_layout(path)
    assert layout.size == (6.0, 4.0) and len(layout.walls) == 1 and layout.obstacles[0].half == (0.3, 0.2)
    task = task_of(num_envs=2, layout_file=path)
    task.reset()
    assert task.crowd.active[:, 0].all() and np.allclose(task.crowd.pos[:, 0], [-2, 1.5])
    assert np.allclose(task.shapes.center[:, task.num_walls], [1.5, 1.0])
    pos, _ = task.robot_pose()
    assert (signed_distance(pos[:, None], task.shapes).min(axis=-1) > 0).all()


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("room: [4, 4]\nfloor: 1\n", "layout keys are"),
        ("room: [4, 4]\nobstacles:\n  - {shape: box, size: [0.3, 0.2]}\n", "need pos"),
        ("room: [4, 4]\nobstacles:\n  - {shape: blob, pos: [0, 0]}\n", "shape: box"),
        ("room: [4, 4]\nstart: [5.0, 0.0, 0.0]\n", "inside the room"),
        ("room: [4, 4]\npeople:\n  - {route: [[0, 0]]}\n", "route of >= 2 points"),
        ("room: [4, oops\n", "valid YAML"),
        ("walls: []\n", "at least room"),
    ],
)
def test_bad_layout_files_fail_with_one_sentence(tmp_path, text, fragment):
    path = write_layout(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_layout(path)
    message = str(err.value)
    assert fragment in message and "\n" not in message and "env.layout_file" in message or path in message


def test_missing_layout_file_names_the_key():
    with pytest.raises(ConfigError, match="env.layout_file"):
        task_of(layout_file="/nonexistent/room.yaml")


@pytest.mark.parametrize(
    "params, key",
    [
        ({"num_people": 6, "max_people": 5}, "env.num_people"),
        ({"lidar": {"policy_beams": 7}}, "env.lidar.policy_beams"),
        ({"reward_terms": {"comfort": True}}, "env.reward_terms"),
        ({"crowd": {"strength": 1.0}}, "env.crowd.strength"),
        ({"room": [1.0, 1.0]}, "env.room"),  # too small for 7 obstacles: found when the first episode is drawn
    ],
)
def test_bad_params_fail_with_the_key(params, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        task_of(**params).reset()


def test_shipped_office_scenario_runs():
    task = task_of(num_envs=2, layout_file="scenarios/rooms/office.yaml")
    obs = task.reset()
    assert np.isfinite(obs).all() and task.crowd.active.sum(axis=1).tolist() == [2, 2]
    pos, _ = task.robot_pose()
    assert np.allclose(pos, [-2.8, 0.1]) and np.allclose(task.goal, [2.8, 1.6])
    for _ in range(20):
        r = step(task, AHEAD)
    assert np.isfinite(r.obs).all()
    # people walk their routes and stay out of the walls
    assert (signed_distance(task.crowd.pos, task.shapes).min(axis=-1) > 0.2).all()


def test_crowded_layouts_start_over_instead_of_failing():
    """Greedy placement can corner itself (found in a training run, seed 1): a stuck env redraws
    all its obstacles; thousands of default layouts all place."""
    for seed in range(4):
        task = task_of(num_envs=256, seed=seed)
        for _ in range(3):
            task.reset()
