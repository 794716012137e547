"""SAC: TorchRL's SACLoss (twin Q, learned temperature) on continuous actions."""

from __future__ import annotations

from torchrl.objectives import SACLoss

from torchrl_nav.algos.base import OFF_POLICY_KEYS, OffPolicyAgent, adam
from torchrl_nav.models.heads import make_q_network, make_stochastic_actor
from torchrl_nav.schema import Float


class SACAgent(OffPolicyAgent):
    name = "sac"
    config_keys = {
        **OFF_POLICY_KEYS,
        "actor_lr": Float(gt=0),
        "critic_lr": Float(gt=0),
        "alpha_lr": Float(gt=0),
        "alpha_init": Float(gt=0),
    }

    def __init__(self, cfg, env):
        self.actor = make_stochastic_actor(cfg, env)
        qvalue = make_q_network(cfg, env)
        # target entropy -action_dim: "auto" on the batched env's (num_envs, action_dim) spec gave
        # -num_envs * action_dim (-512 with 256 envs), so alpha only ever shrank towards 0
        loss = SACLoss(
            self.actor,
            qvalue,
            num_qvalue_nets=2,
            loss_function="l2",
            alpha_init=cfg.alpha_init,
            delay_qvalue=True,
            action_spec=env.action_spec,
            # a loop over the two critics, 0.5 ms less per update than torch.vmap; compiled, vmap (the
            # loop swaps pytree registrations, which recompiles every call)
            deactivate_vmap=not cfg.get("compile"),
            target_entropy=-float(env.action_spec.shape[-1]),
        )
        super().__init__(cfg, loss, entropy_regularised_adam(loss, cfg))
        self.policy = self.actor
        self.eval_policy = self.actor


def entropy_regularised_adam(loss, cfg):
    """The value estimator and one Adam over the actor, the critics and the temperature, each at its own
    learning rate (SAC and CrossQ share the three)."""
    loss.make_value_estimator(gamma=cfg.gamma)
    return adam(
        [
            (loss.actor_network_params.values(True, True), cfg.actor_lr),
            (loss.qvalue_network_params.values(True, True), cfg.critic_lr),
            ([loss.log_alpha], cfg.alpha_lr),
        ],
        fused=True,
    )
