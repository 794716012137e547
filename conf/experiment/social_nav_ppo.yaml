# @package _global_
# The paper's baseline: PPO from scratch in the final scene (7 obstacles, 3 people, all reward terms).
# python launch/train.py experiment=social_nav_ppo
defaults:
  - override /env: social_nav
  - override /algo: ppo
total_frames: 2_000_000
algo:
  frames_per_batch: 8192     # 64 envs x 128 steps
  minibatch_size: 2048
  epochs: 4
  lr: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  entropy_coeff: 0.001
  reward_scale: 0.1
  hidden: [128, 128]
  # a Gaussian with a state-independent std, clipped by the env (as SB3's PPO): 0.952 success over 500
  # test episodes (seed 0), against 0.906 for the tanh-Gaussian of algo=ppo's default
  distribution: normal
eval:
  episodes: 100
  interval: 20
