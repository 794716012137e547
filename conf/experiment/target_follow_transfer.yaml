# @package _global_
# The paper's method: pre-train on the kinematic model, then fine-tune on the wheeled robot.
#   python launch/train.py experiment=target_follow_transfer                       # 1. kinematic
#   python launch/train.py experiment=target_follow_transfer env.robot=wheeled init_from=<run 1> total_frames=200000
#   python -m benchmarks.target_follow_transfer                                     # both + from scratch, compared
defaults:
  - target_follow_ddpg
env:
  robot: kinematic
eval:
  env:
    robot: wheeled             # every run of the method is scored on the wheeled robot, pre-training too
total_frames: 100_000
