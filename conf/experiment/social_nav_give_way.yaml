# @package _global_
# PPO that gives way: social_nav_ppo_fast's updates, a per-step penalty for the intrusions the robot causes
# (inside someone's intimate zone while its own velocity closes the distance: env.reward.robot_intrusion),
# and people walking at 0.3-1.4 m/s (the random rooms' default is 0.3-0.8), 4 of them.
# python launch/train.py experiment=social_nav_give_way
defaults:
  - social_nav_ppo_fast
env:
  num_people: 4
  people_speed: [0.3, 1.4]
  reward:
    robot_intrusion: -0.5
