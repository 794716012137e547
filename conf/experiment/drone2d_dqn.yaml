# @package _global_
# The paper's DQN: the 5 discrete actions (hover, up, down, two tilts with d = 0.0006), each held
# for 5 frames; env.action_mode follows from algo=dqn.  python launch/train.py experiment=drone2d_dqn
defaults:
  - override /env: drone2d
  - override /algo: dqn
algo:
  buffer_size: 1_000_000
total_frames: 1_000_000      # the paper: 1M steps
