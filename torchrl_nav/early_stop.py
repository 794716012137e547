"""The kuka paper's early stop, for any task: end training once the mean of an episode metric over
the last N finished training episodes reaches a threshold (off unless ``early_stop.enabled``)."""

from __future__ import annotations

from collections import deque

from torchrl_nav.errors import ConfigError
from torchrl_nav.schema import Bool, Choice, Float, Int

METRICS = {"success": "success", "return": "episode_return"}  # name -> the env's info key
EARLY_STOP_KEYS = {"enabled": Bool(), "metric": Choice(*METRICS), "threshold": Float(), "episodes": Int(ge=1)}


class EarlyStop:
    def __init__(self, metric: str, threshold: float, episodes: int):
        if metric not in METRICS:
            raise ConfigError("early_stop.metric", metric, f"choose {' or '.join(METRICS)}")
        if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
            raise ConfigError("early_stop.episodes", episodes, "it must be an integer >= 1")
        if not isinstance(threshold, (int, float)) or isinstance(threshold, bool):
            raise ConfigError("early_stop.threshold", threshold, "it must be a number")
        self.key, self.threshold = METRICS[metric], float(threshold)
        self.recent: deque[float] = deque(maxlen=episodes)

    @classmethod
    def from_config(cls, cfg) -> EarlyStop | None:
        es = cfg.get("early_stop") or {}
        if not es.get("enabled", False):
            return None
        return cls(es.get("metric", "success"), es.get("threshold", 0.5), es.get("episodes", 100))

    def state_dict(self) -> dict:
        return {"recent": list(self.recent)}

    def load_state_dict(self, state: dict) -> None:
        self.recent.clear()
        self.recent.extend(float(v) for v in state["recent"])

    def observe(self, batch) -> bool:
        """Add the batch's finished episodes; True once the window is full and its mean reaches the threshold."""
        nxt = batch["next"]
        done = nxt["done"].squeeze(-1)
        info = nxt["info"]
        if self.key in info.keys():
            self.recent.extend(info[self.key][done].float().tolist())
        full = len(self.recent) == self.recent.maxlen
        return full and sum(self.recent) / len(self.recent) >= self.threshold
