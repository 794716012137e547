"""Small MLP builders sized from the env's specs."""

from __future__ import annotations

from collections.abc import Sequence

from torch import nn
from torchrl.modules import MLP

ACTIVATIONS = {"relu": nn.ReLU, "tanh": nn.Tanh, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU}


def mlp(in_features: int, out_features: int, hidden: Sequence[int], activation: str = "relu") -> MLP:
    return MLP(
        in_features=in_features,
        out_features=out_features,
        num_cells=list(hidden),
        activation_class=ACTIVATIONS[activation],
    )
