"""Guards against NaN and inf: a run stops with one sentence naming the tensor, never trains on garbage."""

from __future__ import annotations

import math

import torch


class NumericalFault(RuntimeError):
    """A tensor that must hold numbers holds a NaN or an inf."""


def require_finite(name: str, tensor: torch.Tensor) -> None:
    if not bool(torch.isfinite(tensor).all()):
        raise NumericalFault(f"{name} holds a NaN or inf")


def checked_backward(
    optimizer: torch.optim.Optimizer, loss: torch.Tensor, params, grad_clip: float | None, what: str = "loss"
) -> None:
    """The gradient of ``loss``, clipped to ``grad_clip``; raises (and clears it) if the loss or the
    gradient is not finite, so the optimiser step that follows never sees a NaN."""
    require_finite(what, loss.detach())
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    params = [p for p in params if p.grad is not None]
    norm = torch.nn.utils.clip_grad_norm_(params, grad_clip if grad_clip else math.inf, foreach=True)
    if not math.isfinite(float(norm)):
        optimizer.zero_grad(set_to_none=True)
        raise NumericalFault(f"the gradient of {what} holds a NaN or inf")


def backward_and_step(
    optimizer: torch.optim.Optimizer, loss: torch.Tensor, params, grad_clip: float | None, what: str = "loss"
) -> None:
    """One optimiser step on ``loss``, refused (nothing changes) if the loss or its gradient is not finite."""
    checked_backward(optimizer, loss, params, grad_clip, what)
    optimizer.step()
