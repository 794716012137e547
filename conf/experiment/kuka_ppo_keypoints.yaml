# @package _global_
# Ours: PPO whose trunk ends in a spatial softmax (one (x, y) keypoint per channel, Levine et al.)
# instead of flattening, with stride-2 small kernels that keep the 3-4 px objects of the 48 x 48 view.
# python launch/train.py experiment=kuka_ppo_keypoints
defaults:
  - kuka_ppo
algo:
  conv: [[16, 5, 2], [32, 3, 1]]   # 48 px -> 22 -> 20; 32 keypoints -> 64 features
  spatial_softmax: true
  hidden: [128, 128]
  lr: 5.0e-4
