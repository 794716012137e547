# @package _global_
# The paper's best run, "SAC_2": SAC with the larger differential thrust d = 0.003.
# python launch/train.py experiment=drone2d_sac_d003
defaults:
  - override /env: drone2d
  - override /algo: sac
env:
  differential: 0.003
algo:
  buffer_size: 1_500_000     # the whole run
total_frames: 1_500_000      # env steps of 5 frames; the paper trained 5M steps
