# @package _global_
# DQN beyond the paper's action set: 25 discrete actions, (a0, a1) on a 5 x 5 grid of the SAC
# thrust formula with d = 0.003 (env.discrete_set=grid5), so thrust and tilt change in the same step
# (the paper's 5 actions cannot; the PID rounded to this grid still scores 59.3 balloons).
# Huber TD loss, a dueling head and 3-step returns: with the l2 loss (a crash's -1000 dominates the
# squared TD error) it stayed under 15 balloons/100 s in 1.5M frames; with these three, 60.6 at
# 1.23M frames and 69.15 at 1.47M (seed 0; the PID scores 58.4).
# A slow target network (tau 0.005: with tau 0.05 and 128 updates per batch the target tracked the
# online net within a batch and the Q-loss grew to thousands) and a longer epsilon schedule.
# python launch/train.py experiment=drone2d_dqn_grid5
defaults:
  - override /env: drone2d
  - override /algo: dqn
env:
  discrete_set: grid5
algo:
  buffer_size: 1_000_000
  tau: 0.005
  lr: 5.0e-4
  eps_annealing_frames: 200_000
  loss_function: smooth_l1
  dueling: true
  n_step: 3
  hidden: [128, 128]
total_frames: 1_500_000
