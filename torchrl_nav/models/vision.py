"""Networks that see images: a convolutional trunk in front of the usual MLP head.

An env whose ``observation`` is an image (uint8 (C, H, W), e.g. kuka_grasp's camera) gets
``ConvTrunk`` -> MLP; a flat observation gets the MLP alone, so every algorithm builds its
networks through ``observation_net`` and never asks which kind it has. The trunk's options are
the paper's agent variants (docs/papers/kuka_grasp.md): BatchNorm, Xavier init, LeakyReLU,
and self-attention over the feature map's positions after the convolutions; and ours, a spatial
softmax (one (x, y) keypoint per channel) instead of flattening.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from torchrl_nav.errors import ConfigError
from torchrl_nav.models.mlp import ACTIVATIONS, mlp
from torchrl_nav.schema import Bool, Choice, Int, List

DEFAULT_CONV = [[32, 5, 2], [32, 3, 2], [32, 3, 1]]  # (channels, kernel, stride) per layer


def image_shape(env) -> tuple[int, ...] | None:
    """(C, H, W) when the env's observation is an image, else None."""
    shape = tuple(env.observation_spec["observation"].shape[1:])  # drop the env batch dim
    return shape if len(shape) == 3 else None


class SpatialAttention(nn.Module):
    """One multi-head self-attention layer over the H x W positions of a feature map (residual)."""

    def __init__(self, channels: int, heads: int = 4):
        super().__init__()
        self.attn = nn.MultiheadAttention(channels, heads, batch_first=True)
        self.norm = nn.LayerNorm(channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, c, h, w = x.shape
        tokens = x.flatten(2).transpose(1, 2)  # (B, H*W, C)
        out, _ = self.attn(tokens, tokens, tokens, need_weights=False)
        tokens = self.norm(tokens + out)
        return tokens.transpose(1, 2).reshape(b, c, h, w)


class SpatialSoftmax(nn.Module):
    """Each channel of a feature map -> the expected (x, y) of its softmax over positions, in [-1, 1]
    (Levine et al.'s keypoints): where things are, which is what a grasp policy needs."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, c, h, w = x.shape
        weights = torch.softmax(x.flatten(2), dim=-1).reshape(b, c, h, w)
        ys = torch.linspace(-1.0, 1.0, h, device=x.device)
        xs = torch.linspace(-1.0, 1.0, w, device=x.device)
        ex = (weights.sum(2) * xs).sum(-1)
        ey = (weights.sum(3) * ys).sum(-1)
        return torch.cat([ex, ey], dim=-1)


class ConvTrunk(nn.Module):
    """uint8 images (any leading batch dims, C, H, W) -> flat features."""

    def __init__(
        self,
        shape: Sequence[int],
        conv: Sequence[Sequence[int]],
        activation: str = "relu",
        batch_norm: bool = False,
        attention: bool = False,
        xavier: bool = False,
        keypoints: bool = False,
    ):
        super().__init__()
        if activation not in ACTIVATIONS:
            raise ConfigError("algo.activation", activation, f"choose one of {', '.join(ACTIVATIONS)}")
        layers: list[nn.Module] = []
        channels = shape[0]
        for spec in conv:
            if len(spec) != 3 or min(spec) < 1:
                raise ConfigError(
                    "algo.conv", list(map(list, conv)), "each layer is [channels, kernel, stride], all >= 1"
                )
            out, kernel, stride = (int(v) for v in spec)
            layers.append(nn.Conv2d(channels, out, kernel, stride))
            if batch_norm:  # batch statistics always: TorchRL's losses vmap the networks, running stats cannot update
                layers.append(nn.BatchNorm2d(out, track_running_stats=False))
            layers.append(ACTIVATIONS[activation]())
            channels = out
        if attention:
            layers.append(SpatialAttention(channels))
        self.body = nn.Sequential(*layers, SpatialSoftmax() if keypoints else nn.Flatten())
        with torch.no_grad():
            self.features = int(self.body(torch.zeros(1, *shape)).shape[-1])
        if xavier:
            for m in self.modules():
                if isinstance(m, (nn.Conv2d, nn.Linear)):
                    nn.init.xavier_uniform_(m.weight)
                    nn.init.zeros_(m.bias)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        lead = image.shape[:-3]
        x = image.reshape(-1, *image.shape[-3:]).float() / 255.0
        return self.body(x).reshape(*lead, -1)


# the algo.* keys of the conv trunk (PPO and DQN on images)
VISION_KEYS = {
    "conv": List(List(Int(ge=1), length=3), nullable=True, doc="the default trunk"),
    "batch_norm": Bool(),
    "attention": Bool(),
    "spatial_softmax": Bool(),
    "init": Choice("default", "xavier"),
}


def make_trunk(cfg, shape) -> ConvTrunk:
    return ConvTrunk(
        shape,
        cfg.get("conv") or DEFAULT_CONV,
        cfg.activation,
        bool(cfg.get("batch_norm", False)),
        bool(cfg.get("attention", False)),
        cfg.get("init", "default") == "xavier",
        bool(cfg.get("spatial_softmax", False)),
    )


def observation_net(cfg, env, out_features: int) -> nn.Module:
    """The network from the observation to ``out_features``: ConvTrunk -> MLP for images, the MLP
    alone for flat observations."""
    shape = image_shape(env)
    features = env.task.policy_features()
    if features is not None:  # the task's own features of the observation first (SocialNavTask: approach)
        width = int(env.observation_spec["observation"].shape[-1]) + features.extra
        return nn.Sequential(features, mlp(width, out_features, cfg.hidden, cfg.activation))
    if shape is None:
        return mlp(int(env.observation_spec["observation"].shape[-1]), out_features, cfg.hidden, cfg.activation)
    trunk = make_trunk(cfg, shape)
    return nn.Sequential(trunk, mlp(trunk.features, out_features, cfg.hidden, cfg.activation))
