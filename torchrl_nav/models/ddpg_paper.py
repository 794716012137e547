"""The target-following paper's DDPG networks, as its figures draw them (docs/papers/target_follow.md).

Actor: observation -> Dense 1024 -> Dense 1024 -> Dense 1024, then one branch per action,
each Dense 1024 -> Dense 1024 -> Dense 512 -> Dense 1 -> tanh (our action spec is [-1, 1];
the task scales it to V and W), concatenated.

Critic: observation -> Dense 2000 -> BatchNorm -> Dense 3000; action -> Dense 3000 (the
action is already divided by its scale: it lives in [-1, 1]); the two added -> BatchNorm ->
Dense 2000 -> BatchNorm -> Dense 1.

The figures give no activations: ReLU after every hidden Dense layer is our reading.  The
text's optional LSTM first layer is not drawn in the figures and is not built here.
"""

from __future__ import annotations

import torch
from torch import nn


def _dense(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers)


class PaperActor(nn.Module):
    def __init__(self, obs_dim: int, action_dim: int):
        super().__init__()
        self.trunk = _dense([obs_dim, 1024, 1024, 1024])
        self.branches = nn.ModuleList(
            nn.Sequential(_dense([1024, 1024, 1024, 512]), nn.Linear(512, 1), nn.Tanh()) for _ in range(action_dim)
        )

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        h = self.trunk(observation)
        return torch.cat([branch(h) for branch in self.branches], dim=-1)


class PaperCritic(nn.Module):
    def __init__(self, obs_dim: int, action_dim: int):
        super().__init__()
        self.state = nn.Sequential(nn.Linear(obs_dim, 2000), nn.ReLU(), _BatchNorm(2000), nn.Linear(2000, 3000))
        self.action = nn.Linear(action_dim, 3000)
        self.head = nn.Sequential(
            _BatchNorm(3000), nn.ReLU(), nn.Linear(3000, 2000), nn.ReLU(), _BatchNorm(2000), nn.Linear(2000, 1)
        )

    def forward(self, observation: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.head(self.state(observation) + self.action(action))


class _BatchNorm(nn.BatchNorm1d):
    """BatchNorm over the last dimension for inputs with any leading batch dimensions."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        shape = x.shape
        return super().forward(x.reshape(-1, shape[-1])).reshape(shape)
