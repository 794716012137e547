"""Networks over image observations (models/vision.py) and the algorithms that use them on kuka_grasp."""

from __future__ import annotations

import pytest
import torch
from omegaconf import OmegaConf

from torchrl_nav.algos import make_agent
from torchrl_nav.envs.batched import BatchedMujocoEnv
from torchrl_nav.envs.builder import make_task
from torchrl_nav.errors import ConfigError
from torchrl_nav.models.vision import ConvTrunk, SpatialSoftmax

from conftest import CONF_DIR

FAST_CONV = {"conv": [[8, 8, 4], [8, 4, 2]], "hidden": [32]}


@pytest.fixture(scope="module")
def kuka_env():
    return BatchedMujocoEnv(make_task({"name": "kuka_grasp"}, num_envs=4, seed=0, nthread=1))


@pytest.fixture(scope="module")
def kuka_discrete_env():
    return BatchedMujocoEnv(
        make_task({"name": "kuka_grasp", "grayscale": True}, num_envs=4, seed=0, nthread=1, action_mode="discrete")
    )


def algo_cfg(name: str, **extra):
    return OmegaConf.merge(OmegaConf.load(CONF_DIR / "algo" / f"{name}.yaml"), FAST_CONV, extra)


def test_spatial_softmax_finds_the_bright_spot():
    maps = torch.full((2, 1, 9, 9), -10.0)
    maps[0, 0, 0, 8] = 10.0  # top right
    maps[1, 0, 8, 0] = 10.0  # bottom left
    xy = SpatialSoftmax()(maps)
    assert torch.allclose(xy, torch.tensor([[1.0, -1.0], [-1.0, 1.0]]), atol=1e-3)


@pytest.mark.parametrize(
    "options",
    [{}, {"batch_norm": True, "xavier": True, "activation": "leaky_relu"}, {"attention": True}, {"keypoints": True}],
)
def test_the_trunk_takes_uint8_images_with_any_leading_dims(options):
    trunk = ConvTrunk((3, 48, 48), [[16, 5, 2], [16, 3, 2]], **options)
    images = torch.randint(0, 256, (2, 5, 3, 48, 48), dtype=torch.uint8)
    features = trunk(images)
    assert features.shape == (2, 5, trunk.features) and torch.isfinite(features).all()
    if options.get("keypoints"):
        assert trunk.features == 32 and features.abs().max() <= 1.0


def test_a_bad_conv_layer_is_refused_in_one_sentence():
    with pytest.raises(ConfigError, match="algo.conv"):
        ConvTrunk((3, 48, 48), [[16, 5]])


@pytest.mark.parametrize("extra", [{}, {"shared_trunk": True}, {"spatial_softmax": True}, {"attention": True}])
def test_ppo_learns_from_images(kuka_env, extra):
    agent = make_agent(algo_cfg("ppo", minibatch_size=8, epochs=2, **extra), kuka_env)
    before = [p.detach().clone() for p in agent.loss.parameters()]
    with torch.no_grad():
        batch = kuka_env.rollout(4, agent.policy, break_when_any_done=False)
    losses = agent.update(batch)
    assert all(torch.isfinite(torch.tensor(v)) for v in losses.values())
    assert any(not torch.equal(a, b) for a, b in zip(before, agent.loss.parameters(), strict=True))


def test_a_shared_trunk_is_one_set_of_weights():
    env = BatchedMujocoEnv(make_task({"name": "kuka_grasp"}, num_envs=2, seed=0, nthread=1))
    separate = make_agent(algo_cfg("ppo"), env)
    shared = make_agent(algo_cfg("ppo", shared_trunk=True), env)
    count = lambda agent: sum(p.numel() for p in agent.loss.parameters())  # noqa: E731
    trunk = sum(p.numel() for p in ConvTrunk((3, 48, 48), FAST_CONV["conv"]).parameters())
    assert count(separate) - count(shared) == trunk


def test_dqn_learns_from_grayscale_images(kuka_discrete_env):
    agent = make_agent(algo_cfg("dqn", warmup_frames=8, batch_size=8, utd_ratio=0.5), kuka_discrete_env)
    with torch.no_grad():
        batch = kuka_discrete_env.rollout(4, agent.policy, break_when_any_done=False)
    assert batch["observation"].shape[-3:] == (1, 48, 48)
    assert "loss" in agent.update(batch)


def test_algorithms_without_image_networks_say_so(kuka_env):
    with pytest.raises(ConfigError, match="image"):
        make_agent(algo_cfg("sac"), kuka_env)
