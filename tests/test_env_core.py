"""The batched env core: masked resets, per-env seeding, divergence recovery, both env APIs."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env as gym_check_env
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

import torchrl_nav  # noqa: F401  (registers the Gymnasium ids)
from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.builder import make_task
from torchrl_nav.envs.streams import EnvStreams


def drone_env(num_envs=4, **params) -> BatchedMujocoEnv:
    return BatchedMujocoEnv(make_task({"name": "drone2d", **params}, num_envs=num_envs, seed=3, nthread=1))


def test_specs_and_info_keys():
    env = drone_env()
    check_env_specs(env)
    td = env.rollout(5, break_when_any_done=False)
    info = td["next", "info"]
    for key in ("episode_return", "episode_length", "sim_reset", "score", "hits", "crashed"):
        assert key in info.keys()
    assert set(info["reward"].keys()) == {"alive", "distance", "balloon", "crash"}
    # the named terms add up to the reward
    terms = sum(info["reward", k] for k in info["reward"].keys())
    torch.testing.assert_close(terms, td["next", "reward"].squeeze(-1))


def test_terminated_and_truncated_are_separate():
    env = drone_env(num_envs=2)
    td = env.reset()
    env.task.qpos[0, :2] = (60.0, 0.0)  # far from any balloon: a crash
    td["action"] = torch.zeros(2, 2)
    out = env.step(td)["next"]
    assert out["terminated"][0] and not out["truncated"][0] and out["done"][0]
    assert not out["done"][1]
    env.task.steps[1] = env.task.max_steps - 1
    out = env.step(td)["next"]
    assert out["truncated"][1] and not out["terminated"][1]


def test_masked_reset_touches_only_the_masked_sims():
    env = drone_env(num_envs=4)
    td = env.reset()
    for _ in range(10):
        td["action"] = torch.full((4, 2), 0.3)
        td = env.step(td)["next"].exclude("reward", ("info",))
    before = env.task.qpos.copy()
    steps_before = env.task.steps.copy()
    mask = torch.tensor([[False], [True], [False], [True]])
    env.reset(TensorDict({"_reset": mask}, batch_size=[4]))
    np.testing.assert_array_equal(env.task.qpos[[0, 2]], before[[0, 2]])
    np.testing.assert_array_equal(env.task.qpos[[1, 3]], 0.0)
    assert list(env.task.steps) == [steps_before[0], 0, steps_before[2], 0]


@pytest.mark.parametrize(
    "name, params",
    [
        ("drone2d", {}),
        ("social_nav", {}),
        ("maze", {}),
        ("target_follow", {}),
        ("target_follow", {"robot": "wheeled"}),
        ("kuka_grasp", {}),
    ],
)
def test_partial_reset_from_saved_rows_equals_mujocos_reset(name, params):
    # static_reset_state copies the row MuJoCo's reset wrote at the first full reset; a twin task
    # that calls Batch.reset for every partial reset must end each episode start in the same state
    fast, slow = (make_task({"name": name, **params}, num_envs=3, seed=2) for _ in range(2))
    slow.static_reset_state = False
    rng = np.random.default_rng(0)
    for task in (fast, slow):
        task.reset()
    for _ in range(3):
        action = rng.uniform(-1, 1, (3, fast.action_dim))
        for task in (fast, slow):
            task.step(action)
        obs = [task.reset(np.array([0, 2])) for task in (fast, slow)]
        np.testing.assert_array_equal(obs[0], obs[1])
        np.testing.assert_array_equal(fast.batch.state, slow.batch.state)
    assert fast._reset_rows is not None and slow._reset_rows is None


def test_batched_partial_reset_matches_torchrl_generic_one():
    """BatchedMujocoEnv's own step_and_maybe_reset gives exactly what EnvBase's gives,
    including a zeroed policy-side entry (here a recurrent state) in the reset rows."""
    from torchrl.envs import EnvBase

    class Generic(BatchedMujocoEnv):
        _step_and_maybe_reset = EnvBase._step_and_maybe_reset
        _step_proc_data = EnvBase._step_proc_data

    ours, generic = drone_env(num_envs=16), Generic(make_task({"name": "drone2d"}, num_envs=16, seed=3, nthread=1))
    a, b = ours.reset(), generic.reset()
    torch.manual_seed(0)
    resets = 0
    for _ in range(120):
        action = torch.rand(16, 2) * 2 - 1
        a["action"], b["action"] = action, action.clone()
        a["hidden"], b["hidden"] = torch.ones(16, 3), torch.ones(16, 3)
        step_a, a = ours.step_and_maybe_reset(a)
        step_b, b = generic.step_and_maybe_reset(b)
        resets += int(step_a["next", "done"].sum())
        assert (step_a == step_b).all()
        assert set(a.keys(True, True)) == set(b.keys(True, True))
        assert (a == b).all()
    assert resets > 0  # random thrust crashes drones: the reset path ran


def test_results_do_not_depend_on_num_envs_or_worker_offset():
    small = make_task({"name": "drone2d"}, num_envs=3, seed=11, nthread=1)
    large = make_task({"name": "drone2d"}, num_envs=6, seed=11, nthread=1)
    shifted = make_task({"name": "drone2d"}, num_envs=3, seed=11, nthread=1, env_offset=3)  # a second worker
    small.reset(), large.reset(), shifted.reset()
    np.testing.assert_array_equal(small.balloon, large.balloon[:3])
    np.testing.assert_array_equal(shifted.balloon, large.balloon[3:])
    rng = np.random.default_rng(0)
    for _ in range(50):
        a = rng.uniform(-1, 1, (6, 2))
        rs, rl = small.step(a[:3]), large.step(a)
        np.testing.assert_array_equal(rs.obs, rl.obs[:3])
        np.testing.assert_array_equal(rs.reward, rl.reward[:3])


def test_diverging_sim_is_reset_alone_and_counted():
    env = drone_env(num_envs=3)
    td = env.reset()
    td["action"] = torch.zeros(3, 2)
    td = env.step(td)["next"].exclude("reward", ("info",))
    env.task.qvel[1] = 1e300  # MuJoCo flags this sim unstable and resets it by itself
    td["action"] = torch.zeros(3, 2)
    out = env.step(td)["next"]
    assert out["info", "sim_reset"].tolist() == [False, True, False]
    assert out["truncated"][1] and not out["terminated"][1]
    assert out["reward"][1] == 0.0 and torch.isfinite(out["observation"]).all()
    assert env.task.sim_resets == 1
    # the truncation makes TorchRL reset it; the next step is ordinary again
    td = env.step_and_maybe_reset(out.exclude("reward", ("info",)).update({"action": torch.zeros(3, 2)}))[1]
    td["action"] = torch.zeros(3, 2)
    assert not env.step(td)["next", "info", "sim_reset"].any()


def test_nan_state_is_detected():
    task = make_task({"name": "drone2d"}, num_envs=2, seed=0, nthread=1)
    task.reset()
    task.qpos[0, 2] = np.nan
    r = task.step(np.zeros((2, 2)))
    assert r.info["sim_reset"].tolist() == [True, False] and r.truncated[0]


def test_streams_are_vectorised_and_restore_from_a_checkpoint():
    s = EnvStreams(seed=5, num_envs=4)
    ids = np.array([0, 2])
    s.uniform("balloon", ids, 2)
    state = s.state_dict()
    a = s.uniform("balloon", ids, 3)
    t = EnvStreams(seed=0, num_envs=4)
    t.load_state_dict(state)
    np.testing.assert_array_equal(t.uniform("balloon", ids, 3), a)
    # one env's draws are the same whichever other envs draw with it
    solo = EnvStreams(seed=5, num_envs=4)
    solo.uniform("balloon", np.array([2]), 2)
    np.testing.assert_array_equal(solo.uniform("balloon", np.array([2]), 3), a[1:])
    assert (a >= 0).all() and (a < 1).all()


def test_gymnasium_envs_pass_the_checker():
    for mode in ("continuous", "discrete"):
        env = gymnasium.make("torchrl_nav/Drone2D-v0", action_mode=mode)
        gym_check_env(env.unwrapped, skip_render_check=True)
        obs, _ = env.reset(seed=1)
        obs2, *_ = env.step(env.action_space.sample())
        assert obs.shape == obs2.shape == (9,)
