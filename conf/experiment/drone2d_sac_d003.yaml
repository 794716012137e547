# @package _global_
# The paper's best run, "SAC_2": SAC with the larger differential thrust d = 0.003.
# python launch/train.py experiment=drone2d_sac_d003
# Measured (seed 0, 2 cores): first 66 balloons/100 s at 2.31M env steps (30 min of training); best
# evaluation 74.9 at 4.63M; that policy scores 74.4 +- 1.6 on unseen games (pretrained/drone2d_sac_d003).
defaults:
  - override /env: drone2d
  - override /algo: sac
env:
  differential: 0.003
algo:
  # the schedule these numbers were measured with (conf/algo/sac.yaml's defaults before the learner work)
  batch_size: 512
  utd_ratio: 0.0625
  actor_lr: 1.0e-3
  critic_lr: 1.0e-3
  n_step: 1
  buffer_size: 1_000_000     # the last 1M env steps (as SB3's default buffer)
total_frames: 5_000_000      # env steps of 5 frames: the paper's 5M
