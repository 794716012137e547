# @package _global_
# PPO from the 48 x 48 RGB camera image, continuous (dx, dy, d_angle) (docs/papers/kuka_grasp.md).
# python launch/train.py experiment=kuka_ppo
defaults:
  - override /env: kuka_grasp
  - override /algo: ppo
env:
  num_envs: 32
total_frames: 102_400        # 100 batches; ~12.8k grasp episodes (at most 8 steps each)
algo:
  frames_per_batch: 1024     # 32 envs x 32 steps
  minibatch_size: 256
  epochs: 4
  lr: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  entropy_coeff: 0.01
  reward_scale: 1.0          # reward 1 for a lifted object, else 0
  hidden: [128]
  activation: relu
  conv: [[16, 8, 4], [32, 4, 2]]   # (channels, kernel, stride): 48 px -> 11 -> 4, 512 features
eval:
  episodes: 100              # test-set objects
  interval: 10
