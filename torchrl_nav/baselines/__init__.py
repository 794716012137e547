"""Baselines the tasks are measured against, outside the TorchRL training loop (e.g. grid_q: the
maze paper's tabular Q-learning)."""
