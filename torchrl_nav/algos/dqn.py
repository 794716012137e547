"""DQN: TorchRL's DQNLoss (double DQN, soft-updated target) with epsilon-greedy exploration."""
from __future__ import annotations

from tensordict.nn import TensorDictSequential
from torchrl.modules import EGreedyModule, QValueActor
from torchrl.objectives import DQNLoss

from torchrl_nav.algos.base import OffPolicyAgent, adam
from torchrl_nav.models.vision import observation_net


class DQNAgent(OffPolicyAgent):
    name = "dqn"

    def __init__(self, cfg, env):
        net = observation_net(cfg, env, env.action_spec.shape[-1])
        self.qnet = QValueActor(net, in_keys=["observation"], spec=env.action_spec)
        loss = DQNLoss(self.qnet, loss_function="l2", delay_value=True, double_dqn=True,
                       action_space=env.action_spec)
        loss.make_value_estimator(gamma=cfg.gamma)
        greedy = EGreedyModule(env.action_spec, eps_init=cfg.eps_start, eps_end=cfg.eps_end,
                               annealing_num_steps=int(cfg.eps_annealing_frames))
        super().__init__(cfg, loss, adam([(loss.parameters(), cfg.lr)]), exploration=greedy)
        self.policy = TensorDictSequential(self.qnet, greedy)
        self.eval_policy = self.qnet
