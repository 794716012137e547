# @package _global_
# The paper's run 2: SAC with the small differential thrust d = 0.0006.
# python launch/train.py experiment=drone2d_sac_d0006
defaults:
  - override /env: drone2d
  - override /algo: sac
env:
  differential: 0.0006
algo:
  # the schedule these numbers were measured with (conf/algo/sac.yaml's defaults before the learner work)
  batch_size: 512
  utd_ratio: 0.0625
  actor_lr: 1.0e-3
  critic_lr: 1.0e-3
  n_step: 1
  buffer_size: 1_500_000
total_frames: 1_500_000      # env steps of 5 frames; the paper trained 3.3M steps
