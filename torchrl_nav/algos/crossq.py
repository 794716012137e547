"""CrossQ: TorchRL's CrossQLoss, SAC without target networks whose critics batch-normalise the current
and the next state-action pairs in one forward pass (Bhatt et al., ICLR 2024); it stays stable at one
update per collected frame, where SAC needs its slow targets."""

from __future__ import annotations

import torch
from torch import nn
from torchrl.modules import BatchRenorm1d, ValueOperator
from torchrl.objectives import CrossQLoss

from torchrl_nav.algos.base import COMMON_KEYS, REPLAY_KEYS, RETURN_KEYS, OffPolicyAgent
from torchrl_nav.algos.sac import entropy_regularised_adam
from torchrl_nav.models.heads import make_stochastic_actor, obs_dim
from torchrl_nav.models.mlp import ACTIVATIONS
from torchrl_nav.schema import Bool, Float, Int, List


class BatchRenormCritic(nn.Module):
    """Q(s, a): batch renormalisation on the input and after every hidden layer (as the paper's critic)."""

    def __init__(self, n_in: int, hidden: list[int], activation: str, momentum: float, warmup_steps: int):
        super().__init__()
        layers: list[nn.Module] = [BatchRenorm1d(n_in, momentum=momentum, warmup_steps=warmup_steps)]
        for width in hidden:
            layers += [
                nn.Linear(n_in, width),
                BatchRenorm1d(width, momentum=momentum, warmup_steps=warmup_steps),
                ACTIVATIONS[activation](),
            ]
            n_in = width
        layers.append(nn.Linear(n_in, 1))
        self.net = nn.Sequential(*layers)

    def forward(self, observation: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([observation, action.to(observation.dtype)], -1))


class CrossQAgent(OffPolicyAgent):
    name = "crossq"
    has_targets = False
    config_keys = {
        **COMMON_KEYS,
        **RETURN_KEYS,
        **REPLAY_KEYS,
        "warmup_frames": Int(ge=0),
        "n_step": Int(ge=1),
        "actor_lr": Float(gt=0),
        "critic_lr": Float(gt=0),
        "alpha_lr": Float(gt=0),
        "alpha_init": Float(gt=0),
        "critic_hidden": List(Int(ge=1)),
        "bn_momentum": Float(gt=0, le=1),
        "bn_warmup_updates": Int(ge=0),
        "compile": Bool(),
    }

    def __init__(self, cfg, env):
        self.actor = make_stochastic_actor(cfg, env)
        critic = BatchRenormCritic(
            obs_dim(env) + env.action_spec.shape[-1],
            list(cfg.critic_hidden),
            cfg.activation,
            cfg.bn_momentum,
            int(cfg.bn_warmup_updates),
        )
        qvalue = ValueOperator(critic, in_keys=["observation", "action"], out_keys=["state_action_value"])
        loss = CrossQLoss(
            self.actor,
            qvalue,
            num_qvalue_nets=2,
            loss_function="l2",
            alpha_init=cfg.alpha_init,
            action_spec=env.action_spec,
            # a loop over the two critics, 0.5 ms less per update than torch.vmap; compiled, vmap (the
            # loop swaps pytree registrations, which recompiles every call)
            deactivate_vmap=not cfg.get("compile"),
            target_entropy=-float(env.action_spec.shape[-1]),  # per action, not per batched env (see sac.py)
        )
        super().__init__(cfg, loss, entropy_regularised_adam(loss, cfg))
        self.policy = self.actor
        self.eval_policy = self.actor
