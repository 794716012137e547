# @package _global_
# PPO + the paper's four-stage curriculum, with the same PPO settings and frame budget as
# experiment=social_nav_ppo.   python launch/train.py experiment=social_nav_ppo_cl
defaults:
  - social_nav_ppo
  - override /curriculum: four_stage
