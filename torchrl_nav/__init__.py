"""torchrl_nav: robotics RL in batched MuJoCo on TorchRL."""

from torchrl_nav.kernels import pin_kernels

pin_kernels()  # before anything loads torch: its CPU kernels are chosen when it loads

from torchrl_nav.tasks import register_gym_ids  # noqa: E402

register_gym_ids()  # cheap: the ids point at entry points; no task is imported until one is made
