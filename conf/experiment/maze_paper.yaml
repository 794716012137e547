# @package _global_
# The paper's method: reinforcement learning on the expert-following reward (dist + lid_rot + v +
# 0.0015 w^2 + 0.3 impasse + 10 finish - 0.8 rot_e - C - 1.5 isdone) with the C_max stop, here with
# PPO (the paper used MATLAB's actor-critic agent). Evaluated alone: benchmarks/maze_student.py.
# python launch/train.py experiment=maze_paper
defaults:
  - override /env: maze
  - override /algo: ppo
env:
  mode: follow_expert
total_frames: 3_014_656      # 184 batches
algo:
  frames_per_batch: 16384    # 64 envs x 256 steps
  minibatch_size: 4096
  epochs: 4
  lr: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  entropy_coeff: 0.001
  reward_scale: 0.01         # steps earn up to ~5 (the dist term grows with the distance from the start)
  hidden: [128, 128]
eval:
  episodes: 100
  interval: 20
