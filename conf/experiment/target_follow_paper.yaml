# @package _global_
# The paper's DDPG: its actor and critic (torchrl_nav/models/ddpg_paper.py), replay buffer 1e6,
# minibatch 200, soft update tau 0.001, gamma 0.99, OU noise std 0.2, and its reward exactly (no per-step
# offset).   python launch/train.py experiment=target_follow_paper
defaults:
  - target_follow_ddpg
env:
  robot: kinematic
  observation: paper
  reward:
    step_offset: 0.0
algo:
  model: paper
  buffer_size: 1_000_000
  batch_size: 200
  tau: 0.001
  gamma: 0.99
  ou_sigma: 0.2
  actor_lr: 1.0e-4
  critic_lr: 1.0e-3
total_frames: 600_000
