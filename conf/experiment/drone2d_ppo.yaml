# @package _global_
# PPO for comparison (the paper has none): the default run, longer.
# python launch/train.py experiment=drone2d_ppo
defaults:
  - override /env: drone2d
  - override /algo: ppo
total_frames: 8_000_000
