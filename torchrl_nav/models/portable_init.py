"""Initial weights with the same bits on every CPU.

torch's ``uniform_(a, b)`` maps its random bits to ``a + (b - a) * u`` in a kernel that ATen picks by
CPU capability: the AVX2 and AVX-512 kernels fuse the multiply and the add, the default one does
not, so ``nn.Linear``'s Kaiming-uniform weights differ in their last bits between machines (and
under ``ATEN_CPU_CAPABILITY``).  Inside :func:`portable_init`, every uniform initialiser draws the
same bits (``torch.rand``'s map of [0, 1) is exact) and scales them in float64 with separate
multiply and add kernels, then rounds once to the parameter's dtype.  Initialisers whose values go
through transcendental functions or LAPACK (normal, truncated normal, orthogonal, sparse) have no
such form here and are refused, so that no network can be built on a CPU-dependent start.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager

import torch
from torch import nn
from torch.overrides import TorchFunctionMode

REFUSED = {
    torch.nn.init.normal_,
    torch.nn.init.trunc_normal_,
    torch.nn.init.kaiming_normal_,
    torch.nn.init.xavier_normal_,
    torch.nn.init.orthogonal_,
    torch.nn.init.sparse_,
    torch.Tensor.normal_,
    torch.Tensor.log_normal_,
    torch.Tensor.cauchy_,
    torch.Tensor.exponential_,
}


def fill_uniform(tensor: torch.Tensor, low: float, high: float, generator: torch.Generator | None = None):
    """Fill ``tensor`` with U(low, high) from torch's generator, the same bits on every CPU."""
    bits = torch.rand(tensor.shape, generator=generator, dtype=torch.float32, device=tensor.device)
    value = bits.double() * (float(high) - float(low))
    value = value + float(low)
    with torch.no_grad():
        return tensor.copy_(value.to(tensor.dtype))


def _kaiming_bound(tensor, a=0.0, mode="fan_in", nonlinearity="leaky_relu") -> float:
    fan = nn.init._calculate_correct_fan(tensor, mode)
    return nn.init.calculate_gain(nonlinearity, a) * math.sqrt(3.0 / fan)


def _xavier_bound(tensor, gain=1.0) -> float:
    fan_in, fan_out = nn.init._calculate_fan_in_and_fan_out(tensor)
    return gain * math.sqrt(6.0 / float(fan_in + fan_out))


class _PortableInit(TorchFunctionMode):
    def __torch_function__(self, func, types, args=(), kwargs=None):
        kwargs = dict(kwargs or {})
        if args == () and "tensor" in kwargs:  # nn.init's functions called by keyword
            args = (kwargs.pop("tensor"),)
        if func in REFUSED:
            name = getattr(func, "__qualname__", str(func))
            raise NotImplementedError(f"{name} has no CPU-independent form; initialise with a uniform draw")
        if func in (torch.Tensor.uniform_, torch.nn.init.uniform_):
            tensor, *rest = args
            names = ("from", "to") if func is torch.Tensor.uniform_ else ("a", "b")
            low = rest[0] if len(rest) > 0 else kwargs.get(names[0], 0.0)
            high = rest[1] if len(rest) > 1 else kwargs.get(names[1], 1.0)
            return fill_uniform(tensor, low, high, kwargs.get("generator"))
        if func is torch.nn.init.kaiming_uniform_:
            tensor, *rest = args
            generator = kwargs.pop("generator", None)
            bound = _kaiming_bound(tensor, *rest, **kwargs)
            return fill_uniform(tensor, -bound, bound, generator)
        if func is torch.nn.init.xavier_uniform_:
            tensor, *rest = args
            generator = kwargs.pop("generator", None)
            bound = _xavier_bound(tensor, *rest, **kwargs)
            return fill_uniform(tensor, -bound, bound, generator)
        return func(*args, **kwargs)


@contextmanager
def portable_init() -> Iterator[None]:
    """Build networks inside this block to give them CPU-independent initial weights."""
    with _PortableInit():
        yield
