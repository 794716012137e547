"""torchrl_nav: robotics RL in batched MuJoCo on TorchRL."""
import torchrl_nav.envs.registry  # noqa: F401  (registers the Gymnasium ids)
