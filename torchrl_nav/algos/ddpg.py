"""DDPG: TorchRL's DDPGLoss with Ornstein-Uhlenbeck exploration on continuous actions."""

from __future__ import annotations

from tensordict.nn import TensorDictSequential
from torch import nn
from torchrl.modules import Actor, OrnsteinUhlenbeckProcessModule, ValueOperator
from torchrl.objectives import DDPGLoss

from torchrl_nav.algos.base import OFF_POLICY_KEYS, OffPolicyAgent, adam
from torchrl_nav.errors import ConfigError
from torchrl_nav.models.ddpg_paper import PaperActor, PaperCritic
from torchrl_nav.models.heads import make_q_network, obs_dim
from torchrl_nav.models.mlp import mlp
from torchrl_nav.schema import Choice, Float, Int

MODELS = ("default", "paper")


def make_networks(cfg, env):
    """(actor network, Q-value module): a small MLP pair, or the target-following paper's networks."""
    model = cfg.get("model", "default")
    n_obs, n_act = obs_dim(env), env.action_spec.shape[-1]
    if model == "paper":
        qvalue = ValueOperator(
            PaperCritic(n_obs, n_act), in_keys=["observation", "action"], out_keys=["state_action_value"]
        )
        return PaperActor(n_obs, n_act), qvalue
    if model != "default":
        raise ConfigError("algo.model", model, f"choose one of {', '.join(MODELS)}")
    return nn.Sequential(mlp(n_obs, n_act, cfg.hidden, cfg.activation), nn.Tanh()), make_q_network(cfg, env)


class DDPGAgent(OffPolicyAgent):
    name = "ddpg"
    config_keys = {
        **OFF_POLICY_KEYS,
        "actor_lr": Float(gt=0),
        "critic_lr": Float(gt=0),
        "ou_sigma": Float(ge=0),
        "ou_theta": Float(ge=0),
        "noise_annealing_frames": Int(ge=1),
        "noise_end": Float(ge=0),
        "model": Choice(*MODELS),
    }

    def __init__(self, cfg, env):
        net, qvalue = make_networks(cfg, env)
        self.actor = Actor(net, in_keys=["observation"], spec=env.action_spec)
        loss = DDPGLoss(self.actor, qvalue, loss_function="l2", delay_actor=True, delay_value=True)
        loss.make_value_estimator(gamma=cfg.gamma)
        noise = OrnsteinUhlenbeckProcessModule(
            env.action_spec,
            sigma=cfg.ou_sigma,
            theta=cfg.ou_theta,
            annealing_num_steps=int(cfg.noise_annealing_frames),
            eps_end=cfg.noise_end,
        )
        optimizer = adam(
            [
                (loss.actor_network_params.values(True, True), cfg.actor_lr),
                (loss.value_network_params.values(True, True), cfg.critic_lr),
            ],
            fused=True,
        )
        super().__init__(cfg, loss, optimizer, exploration=noise)
        self.policy = TensorDictSequential(self.actor, noise)
        self.eval_policy = self.actor
