# @package _global_
# The paper's DQN: the 5 discrete actions (hover, up, down, two tilts with d = 0.0006), each held
# for 5 frames; env.action_mode follows from algo=dqn.  python launch/train.py experiment=drone2d_dqn
# Tuned as experiment=drone2d_dqn_grid5: Huber TD loss, dueling head, 3-step returns, [128, 128],
# tau 0.005. Seed 0, 1M steps: best evaluation 46.15 balloons/100 s at 860k, last 41.75 (the paper's DQN:
# a mean episode reward of 345 at best; with the l2 loss and [64, 64] ours peaked at 13.2 and ended at 1.1).
defaults:
  - override /env: drone2d
  - override /algo: dqn
algo:
  buffer_size: 1_000_000
  tau: 0.005
  lr: 5.0e-4
  eps_annealing_frames: 200_000
  loss_function: smooth_l1
  dueling: true
  n_step: 3
  hidden: [128, 128]
total_frames: 1_000_000      # the paper: 1M steps
