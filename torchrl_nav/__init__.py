"""torchrl_nav: robotics RL in batched MuJoCo on TorchRL."""

from torchrl_nav.tasks import register_gym_ids

register_gym_ids()  # cheap: the ids point at entry points; no task is imported until one is made
