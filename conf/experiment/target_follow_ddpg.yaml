# @package _global_
# DDPG on target_follow with the small default networks (the efficient default).
# python launch/train.py experiment=target_follow_ddpg [env.robot=wheeled]
defaults:
  - override /env: target_follow
  - override /algo: ddpg
total_frames: 200_000
algo:
  frames_per_batch: 2048     # 64 envs x 32 steps
  buffer_size: 400_000
  batch_size: 512
  utd_ratio: 0.0625
  tau: 0.01
  gamma: 0.99
  ou_sigma: 0.2
  noise_annealing_frames: 100_000
  reward_scale: 0.01
  hidden: [128, 128]
eval:
  episodes: 100
  interval: 5                # every 10k frames: the transfer study reads time-to-success from these
