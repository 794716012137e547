"""Which CPU kernels the learner runs on: pinned, so that the same seed gives the same numbers on
other machines.

torch picks its elementwise kernels by CPU capability (AVX-512, AVX2 or the default build: the
vector ones fuse multiply-adds and use other exp/log approximations), MKL picks its matrix kernels
by CPU, and oneDNN's convolutions pick theirs by instruction set.  Each choice changes the last bits
of a loss, and after a few hundred updates a different policy.  The choice is pinned before torch
loads, by ``TORCHRL_NAV_KERNELS`` in the environment:

- ``portable`` (the default): ATen's AVX2 kernels and MKL's AVX2 path (``MKL_CBWR=AVX2``): the same
  numbers on every x86-64 CPU with AVX2 and FMA (Intel since 2013, AMD since 2015), AVX-512 ones
  included, at about the speed of the native kernels;
- ``strict``: ATen's default kernels and MKL's SSE2 path (``MKL_CBWR=COMPATIBLE``): every x86-64 CPU,
  at about twice the learner's cost;
- ``native``: whatever this CPU picks, fastest, reproducible on this CPU only.

In the first two, convolutions go through torch's own im2col and the pinned MKL instead of oneDNN.
run.json records what a run actually ran with (:func:`kernel_record`): a CPU without AVX2 cannot run
the portable kernels, and its record says ``portable: false``.
"""

from __future__ import annotations

import os
import sys

from torchrl_nav.errors import ConfigError

MODE_VARIABLE = "TORCHRL_NAV_KERNELS"
# what each mode pins (torch then reports the pinned ATen capability, upper-cased)
MODES: dict[str, dict[str, str]] = {
    "portable": {"ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "AVX2"},
    "strict": {"ATEN_CPU_CAPABILITY": "default", "MKL_CBWR": "COMPATIBLE"},
    "native": {},
}


def mode() -> str:
    """The mode asked for (an unknown value is refused by :func:`check_mode` and runs as portable)."""
    value = os.environ.get(MODE_VARIABLE, "portable")
    return value if value in MODES else "portable"


def check_mode() -> None:
    value = os.environ.get(MODE_VARIABLE, "portable")
    if value not in MODES:
        raise ConfigError(MODE_VARIABLE, value, f"choose one of {', '.join(MODES)} (environment variable)")


def pin_kernels() -> None:
    """Set the mode's variables for torch, if it has not loaded yet (its kernels are chosen then);
    child processes (collector workers, sweep jobs) inherit them."""
    if "torch" not in sys.modules:
        os.environ.update(MODES[mode()])


def worker_environment() -> dict[str, str]:
    """The variables a process on another machine (a Ray worker) needs to run as this one does."""
    return {MODE_VARIABLE: mode(), **MODES[mode()]}


def configure_torch() -> None:
    """The part of the mode that is a torch setting rather than a variable read at load: oneDNN's
    convolutions choose their kernels by instruction set, torch's own go through the pinned MKL."""
    import torch

    torch.backends.mkldnn.enabled = mode() == "native"  # type: ignore[assignment]


def kernel_record() -> dict:
    """What the learner runs with, for run.json: the mode asked for and what torch has."""
    import torch

    capability = torch.backends.cpu.get_cpu_capability()
    cbwr = os.environ.get("MKL_CBWR")
    pinned = MODES[mode()]
    portable = (
        mode() != "native"
        and capability == pinned["ATEN_CPU_CAPABILITY"].upper()  # a CPU without AVX2 falls back to the default
        and cbwr == pinned["MKL_CBWR"]
        and not torch.backends.mkldnn.enabled
    )
    return {
        "mode": mode(),
        "portable": portable,
        "aten_cpu_capability": capability,
        "mkl_cbwr": cbwr,
        "onednn": bool(torch.backends.mkldnn.enabled),
        "torch_threads": torch.get_num_threads(),
    }
