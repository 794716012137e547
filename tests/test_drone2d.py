"""drone2d: dynamics, game rules, seeding, rewards, action sets, specs and the PID expert.

States are constructed by writing the task's arrays directly (qpos, qvel,
balloon) and then stepping, so every check compares against a closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.tasks.drone2d.pid import PAPER_GAINS, Drone2DPID, pid_policy

DT = 1.0 / 60.0
G = 9.81
HOVER = 4.905  # N per rotor
ARM = 0.8516  # m
INERTIA = 0.06648  # kg m^2
PX_PER_M = 29.358
FRAMES = 5  # frames per env step
N_PER_PAPER = G / 0.08  # newtons per px/frame^2 of the paper's thrust (m = 1 kg): 122.6


def task_of(mode="train", num_envs=1, seed=0, **params):
    return make_task({"name": "drone2d", "mode": mode, **params}, num_envs=num_envs, seed=seed, nthread=1)


def place(task, i, x=0.0, z=0.0, angle=0.0, vx=0.0, vz=0.0, omega=0.0, balloon=(5.0, 5.0)):
    task.qpos[i] = (x, z, angle)
    task.qvel[i] = (vx, vz, omega)
    task.balloon[i] = balloon


def act(n, a0=0.0, a1=0.0):
    return np.tile(np.array([[a0, a1]]), (n, 1))


# ---- dynamics ---------------------------------------------------------------
def test_hover_holds_altitude_and_angle_exactly():
    task = task_of()
    task.reset()
    place(task, 0, x=1.0, z=-2.0, balloon=(3.0, 1.0))
    for _ in range(60):
        r = task.step(act(1))
        assert not r.terminated[0] and r.info["hits"][0] == 0
    np.testing.assert_array_equal(task.qpos[0], [1.0, -2.0, 0.0])
    np.testing.assert_array_equal(task.qvel[0], [0.0, 0.0, 0.0])


@pytest.mark.parametrize("a1", [1.0, -0.4])
def test_thrust_difference_rotates_as_closed_form(a1):
    d = 0.003
    task = task_of(differential=d)
    task.reset()
    place(task, 0)
    tl, tr = task.thrusts(act(1, 0.0, a1))[0]
    np.testing.assert_allclose([tl, tr], [HOVER + HOVER * d / 0.04 * a1, HOVER - HOVER * d / 0.04 * a1], rtol=1e-12)
    alpha = ARM * (tr - tl) / INERTIA
    task.step(act(1, 0.0, a1))
    omegas = alpha * DT * np.arange(1, FRAMES + 1)  # semi-implicit Euler: omega first, then angle
    np.testing.assert_allclose(task.qvel[0, 2], omegas[-1], rtol=1e-9)
    np.testing.assert_allclose(task.qpos[0, 2], omegas.sum() * DT, rtol=1e-9)
    # the game's a'' = arm (Tr - Tl) / m in deg/frame^2, arm 25 px, thrusts 0.04 +- d a1
    paper_alpha = 25.0 * ((0.04 - d * a1) - (0.04 + d * a1))
    np.testing.assert_allclose(math.degrees(alpha) * DT**2, paper_alpha, rtol=1e-4)
    assert np.sign(task.qpos[0, 2]) == -np.sign(a1)  # Tr > Tl increases the angle


def test_full_thrust_accelerates_up_by_g():
    task = task_of()
    task.reset()
    place(task, 0, z=-3.0, balloon=(0.0, 3.0))
    np.testing.assert_allclose(task.thrusts(act(1, 1.0))[0], [2 * HOVER, 2 * HOVER], rtol=1e-12)
    task.step(act(1, 1.0))
    vz = G * DT * np.arange(1, FRAMES + 1)
    np.testing.assert_allclose(task.qvel[0], [0.0, vz[-1], 0.0], atol=1e-12)
    np.testing.assert_allclose(task.qpos[0], [0.0, -3.0 + vz.sum() * DT, 0.0], atol=1e-12)


def test_tilt_pushes_towards_minus_x():
    task = task_of()
    task.reset()
    place(task, 0, angle=0.3)
    task.step(act(1))
    ax = -2 * HOVER * math.sin(0.3)  # m = 1
    np.testing.assert_allclose(task.qvel[0, 0], ax * FRAMES * DT, rtol=1e-9)


# ---- game rules ---------------------------------------------------------------
def test_hit_scores_and_draws_a_new_balloon():
    task = task_of(mode="game", num_envs=2)
    task.reset()
    place(task, 0, x=1.0, z=1.0, balloon=(1.0 + 1.2, 1.0 - 1.0))  # 1.56 m < 1.703 m
    place(task, 1, x=1.0, z=1.0, balloon=(1.0 + 1.5, 1.0 - 1.0))  # 1.80 m: a miss
    r = task.step(act(2))
    np.testing.assert_array_equal(r.info["hits"], [1, 0])
    np.testing.assert_array_equal(r.info["score"], [1, 0])
    np.testing.assert_array_equal(r.info["reward/balloon"], [100.0, 0.0])
    assert not np.allclose(task.balloon[0], (2.2, 0.0))
    np.testing.assert_array_equal(task.balloon[1], (2.5, 0.0))
    assert np.all(np.abs(task.balloon[0]) < 6.81)
    # the observation points at the new balloon
    np.testing.assert_allclose(r.obs[0, :2], (task.balloon[0] - task.qpos[0, :2]) / 6.81, rtol=1e-5)


def test_crash_ends_a_training_episode():
    task = task_of()
    task.reset()
    place(task, 0, x=34.1, balloon=(0.0, 0.0))
    r = task.step(act(1))
    assert r.info["crashed"][0] and r.terminated[0] and not r.truncated[0]
    assert r.info["reward/crash"][0] == -1000.0


def test_crash_in_game_puts_the_drone_out_then_it_flies_again():
    task = task_of(mode="game", num_envs=2)
    task.reset()
    place(task, 0, x=-30.0, z=20.0, vx=3.0, balloon=(1.0, 2.0))  # 36.7 m from the balloon
    place(task, 1, x=0.0, z=0.0, balloon=(1.0, 5.0))
    r = task.step(act(2, 0.3, 0.5))
    np.testing.assert_array_equal(r.info["crashed"], [True, False])
    assert r.info["reward/crash"][0] == -1000.0 and r.info["reward/crash"][1] == 0.0
    outs = [r.info["out"][0]]
    for _ in range(40):
        assert not r.terminated.any()
        if r.info["out"][0]:
            np.testing.assert_array_equal(task.qpos[0], 0.0)  # held at the start, at rest
            np.testing.assert_array_equal(task.qvel[0], 0.0)
            assert r.info["crashed"][0] == (len(outs) == 1)
            if len(outs) > 1:
                assert r.reward[0] == 0.0 and r.info["hits"][0] == 0  # no reward while out
        r = task.step(act(2, 0.3, 0.5))
        outs.append(r.info["out"][0])
    # the crash step itself and the 36 steps (3 s) after it are out of the game
    assert outs[:37] == [True] * 37 and not any(outs[37:])
    assert np.abs(task.qpos[0]).min() > 0.0  # it flies again
    assert r.info["reward/alive"][0] == pytest.approx(FRAMES / 60.0)
    np.testing.assert_array_equal(task.balloon[0], (1.0, 2.0))  # same balloon after the respawn
    assert r.info["score"][0] == 0


@pytest.mark.parametrize("mode,steps", [("game", 1200), ("train", 240)])
def test_game_clock(mode, steps):
    task = task_of(mode=mode)
    task.reset()
    place(task, 0, balloon=(5.0, 5.0))
    truncated = [task.step(act(1)).truncated[0] for _ in range(steps)]
    assert not any(truncated[:-1]) and truncated[-1]


# ---- seeding ------------------------------------------------------------------
def popped_balloons(task, pops=6):
    """Teleport every drone onto its balloon ``pops`` times; return the balloons seen, (pops + 1, n, 2)."""
    seen = [task.balloon.copy()]
    for _ in range(pops):
        task.qpos[:, :2] = task.balloon
        task.qvel[:] = 0.0
        task.step(act(task.num_envs))
        seen.append(task.balloon.copy())
    return np.stack(seen)


def test_same_seed_same_balloons_across_tasks_and_batch_sizes():
    a, b, wide = task_of(num_envs=4, seed=7), task_of(num_envs=4, seed=7), task_of(num_envs=8, seed=7)
    for t in (a, b, wide):
        t.reset()
    sa, sb, sw = popped_balloons(a), popped_balloons(b), popped_balloons(wide)
    np.testing.assert_array_equal(sa, sb)
    np.testing.assert_array_equal(sa, sw[:, :4])
    assert len(np.unique(sa.reshape(-1, 2), axis=0)) == sa.shape[0] * sa.shape[1]  # all balloons differ
    other = task_of(num_envs=4, seed=8)
    other.reset()
    assert not np.allclose(popped_balloons(other), sa)


def test_next_episode_does_not_depend_on_earlier_play():
    a, b = task_of(num_envs=2, seed=3), task_of(num_envs=2, seed=3)
    a.reset(), b.reset()
    popped_balloons(a, pops=5)  # one agent pops five balloons
    for _ in range(7):  # the other one drifts and does not pop any
        b.step(act(2, 0.2, -0.3))
    assert not np.array_equal(a.balloon, b.balloon)
    a.reset(), b.reset()
    second = a.balloon.copy()
    np.testing.assert_array_equal(a.balloon, b.balloon)
    np.testing.assert_array_equal(popped_balloons(a, pops=3), popped_balloons(b, pops=3))
    # and episode 2 differs from episode 1
    fresh = task_of(num_envs=2, seed=3)
    fresh.reset()
    assert not np.allclose(fresh.balloon, second)


# ---- rewards --------------------------------------------------------------------
def test_per_frame_reward_in_paper_units():
    task = task_of(num_envs=2)
    task.reset()
    place(task, 0, balloon=(3.0, 4.0))  # hovering 5 m from the balloon
    place(task, 1, x=-2.0, vx=1.2, balloon=(4.0, 0.0))  # cruising towards it at 1.2 m/s
    r = task.step(act(2))
    np.testing.assert_allclose(r.info["reward/alive"], [1 / 12, 1 / 12], rtol=1e-12)
    dist0 = np.full(FRAMES, 5.0)
    dist1 = 6.0 - 1.2 * DT * np.arange(1, FRAMES + 1)  # distance after each frame
    expected = [-(dist0 * PX_PER_M / 6000).sum(), -(dist1 * PX_PER_M / 6000).sum()]
    np.testing.assert_allclose(r.info["reward/distance"], expected, rtol=1e-9)
    np.testing.assert_allclose(r.reward, 1 / 12 + np.array(expected), rtol=1e-9)
    assert r.info["reward/balloon"].sum() == 0 and r.info["reward/crash"].sum() == 0


# ---- action sets -------------------------------------------------------------------
def test_discrete_actions_are_the_papers_dqn_thrusts():
    task = make_task({"name": "drone2d", "mode": "train"}, num_envs=5, seed=0, nthread=1, action_mode="discrete")
    thrusts = task.thrusts(task.to_action(np.arange(5)))
    paper = np.array([[0.04, 0.04], [0.08, 0.08], [0.0, 0.0], [0.0406, 0.0394], [0.0394, 0.0406]])
    np.testing.assert_allclose(thrusts, paper * N_PER_PAPER, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(thrusts, paper * 3600 / PX_PER_M, rtol=1e-4, atol=1e-12)  # m = 1 kg
    # the continuous set uses d = 0.003 by default
    cont = task_of()
    np.testing.assert_allclose(cont.thrusts(act(1, 0.0, 1.0))[0], np.array([0.043, 0.037]) * N_PER_PAPER)


def test_grid5_discrete_set_is_the_continuous_formula_on_a_grid():
    task = make_task(
        {"name": "drone2d", "discrete_set": "grid5"}, num_envs=25, seed=0, nthread=1, action_mode="discrete"
    )
    grid = task.to_action(np.arange(25))
    assert len(np.unique(grid, axis=0)) == 25 and set(grid.ravel()) == {-1.0, -0.5, 0.0, 0.5, 1.0}
    # the same thrusts as the continuous env (d = differential, not discrete_differential)
    np.testing.assert_allclose(task.thrusts(grid), task_of(num_envs=25).thrusts(grid), rtol=0, atol=0)
    np.testing.assert_array_equal(task.discrete_as_continuous(), grid)
    assert BatchedMujocoEnv(task).action_spec.shape == (25, 25)
    with pytest.raises(ConfigError, match="env.discrete_set"):
        task_of(discrete_set="grid3")


@pytest.mark.parametrize("action_mode", ["continuous", "discrete"])
def test_check_env_specs(action_mode):
    task = make_task({"name": "drone2d", "mode": "train"}, num_envs=3, seed=0, nthread=1, action_mode=action_mode)
    check_env_specs(BatchedMujocoEnv(task))


# ---- the PID expert ------------------------------------------------------------------
def test_pid_signs_and_bounds():
    pid = Drone2DPID()
    level = torch.tensor([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0])
    right, above = level.clone(), level.clone()
    right[[0, 2]] = 0.5  # the balloon is to the right: lean to -angle, i.e. a1 > 0 (Tl > Tr)
    above[[1, 3]] = 0.5  # the balloon is above: climb
    out = pid(torch.stack([level, right, above]))
    assert out.shape == (3, 2)
    np.testing.assert_allclose(out[0].numpy(), [0.0, 0.0], atol=1e-7)
    assert out[1, 1] > 0 and out[2, 0] > 0
    big = pid(torch.randn(64, 9) * 10)
    assert big.abs().max() <= 1.0
    assert pid(torch.zeros(4, 5, 9) + level).shape == (4, 5, 2)


def test_pid_policy_drives_torchrl_rollout():
    env = BatchedMujocoEnv(task_of(num_envs=2))
    td = env.rollout(10, pid_policy())
    assert td["action"].shape == (2, 10, 2)
    assert not td["next", "terminated"].any()


def test_pid_scores_at_least_50_balloons_per_game():
    task = task_of(mode="game", num_envs=20, seed=0)
    pid = Drone2DPID(differential=task.p.differential)
    obs = task.reset()
    with torch.no_grad():
        for _ in range(task.max_steps):
            r = task.step(pid(torch.from_numpy(obs)).numpy())
            obs = r.obs
    assert r.truncated.all()
    score = r.info["score"].astype(float)
    assert score.mean() >= 50, f"PID scored {score.mean():.1f} balloons per game"


def test_pid_rounded_to_the_grid5_actions_still_scores_50():
    # the grid5 set can express what the PID does: a DQN on it is not capped below the PID
    task = task_of(mode="game", num_envs=20, seed=0)
    grid = make_task({"name": "drone2d", "discrete_set": "grid5"}, num_envs=1, action_mode="discrete").discrete_actions
    pid = Drone2DPID(differential=task.p.differential)
    obs = task.reset()
    with torch.no_grad():
        for _ in range(task.max_steps):
            a = pid(torch.from_numpy(obs)).numpy()
            nearest = ((a[:, None, :] - grid[None]) ** 2).sum(-1).argmin(1)
            obs = task.step(grid[nearest]).obs
    assert task.score.mean() >= 50, f"the rounded PID scored {task.score.mean():.1f}"


def test_pid_gains_override():
    pid = Drone2DPID(gains=PAPER_GAINS)
    assert pid.gains["x"]["limit"] == 25.0
    with pytest.raises(ValueError):
        Drone2DPID(gains={"z": {"kp": 1.0}})
