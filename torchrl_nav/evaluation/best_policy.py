"""The policy of a run's best periodic evaluation, kept beside its rotating checkpoints.

Off-policy learners on drone2d score well at one evaluation and poorly at the next, so the
last checkpoint is not always the policy to ship.  ``checkpoints/best`` holds the agent's
networks (the loss module: what ``launch/evaluate.py checkpoint=...`` and ``launch/export.py``
load) from the evaluation with the highest headline score so far, and ``checkpoints/best.json``
says which one.  The score was measured on the evaluation episodes themselves, so a fair
number for it comes from a fresh evaluation seed (``launch/evaluate.py ... eval.seed=...``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from torchrl_nav.checkpoints import VerifiedCheckpoint

BEST, BEST_INFO = "best", "best.json"  # in a run's checkpoints/ folder


def best_info(checkpoint: Path) -> dict | None:
    """What ``best.json`` says of ``checkpoint`` if it is a run's best one (metric, score, iteration, frames)."""
    info = checkpoint.parent / BEST_INFO
    return json.loads(info.read_text()) if checkpoint.name == BEST and info.is_file() else None


class BestPolicy:
    def __init__(self, checkpoints: Path, metric: str):
        self.path = checkpoints / BEST
        self.info_path = checkpoints / BEST_INFO
        self.key = f"eval/{metric}"
        # a resumed run keeps competing with the best it had saved
        self.score = json.loads(self.info_path.read_text())["score"] if self.info_path.is_file() else -math.inf

    def offer(self, scalars: dict[str, float], loss, iteration: int, frames: int) -> bool:
        """Save ``loss``'s networks if ``scalars`` beat the best score so far."""
        value = scalars.get(self.key)
        if value is None or not value > self.score:
            return False
        # TorchRL stages the folder and swaps it in: a crash mid-save leaves the previous best readable
        VerifiedCheckpoint(loss=loss).save(self.path)
        self.score = float(value)
        self.info_path.write_text(
            json.dumps({"metric": self.key, "score": self.score, "iteration": iteration, "frames": frames})
        )
        return True
