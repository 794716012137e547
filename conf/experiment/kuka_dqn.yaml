# @package _global_
# DQN (docs/papers/kuka_grasp.md): the paper's 7 discrete actions (no-op, +-dx, +-dy, +-d_angle)
# from a grayscale 48 x 48 image through a CNN; double DQN, soft target.   python launch/train.py experiment=kuka_dqn
defaults:
  - override /env: kuka_grasp
  - override /algo: dqn
env:
  num_envs: 32
  grayscale: true
total_frames: 102_400
algo:
  frames_per_batch: 256      # 32 envs x 8 steps
  buffer_size: 102_400
  batch_size: 128
  utd_ratio: 0.125           # 32 gradient steps per batch
  warmup_frames: 2048
  lr: 3.0e-4
  gamma: 0.99
  tau: 0.01
  eps_start: 1.0
  eps_end: 0.05
  eps_annealing_frames: 40_000
  reward_scale: 1.0
  hidden: [128]
  conv: [[16, 8, 4], [32, 4, 2]]
eval:
  episodes: 100
  interval: 40
