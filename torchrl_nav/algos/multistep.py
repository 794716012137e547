"""N-step returns for the off-policy losses, on TorchRL's ``MultiStep``.

``MultiStep`` sums up to n discounted rewards, moves ``("next", obs)`` n steps ahead and sets
``steps_to_next_obs``, which TorchRL's TD(0) estimator turns into gamma ** k.  It keeps the
done flags of the window's first step, though: a window that runs into a crash would then
bootstrap from the crashed state.  ``n_step_batch`` takes the flags of the window's last step.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data.postprocs import MultiStep

DONE_KEYS = ("done", "terminated", "truncated")


class NStep:
    def __init__(self, gamma: float, n: int):
        self.n = int(n)
        self.multistep = MultiStep(gamma=gamma, n_steps=self.n) if self.n > 1 else None

    def __call__(self, batch: TensorDictBase) -> TensorDictBase:
        """``batch`` as collected, time last: [..., T].  Windows stop at the batch's end."""
        if self.multistep is None:
            return batch
        out = self.multistep(batch)
        steps = out["steps_to_next_obs"].reshape(*batch.shape)
        last = torch.arange(batch.shape[-1]).expand(*batch.shape) + steps - 1
        for key in DONE_KEYS:
            if ("next", key) in batch.keys(True):
                flag = batch["next", key]
                index = last.reshape(*last.shape, *([1] * (flag.ndim - last.ndim))).expand_as(flag)
                out["next", key] = flag.gather(batch.ndim - 1, index)
        return out
