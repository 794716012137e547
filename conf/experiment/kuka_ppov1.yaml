# @package _global_
# PPOv1 (docs/papers/kuka_grasp.md): 84 x 84 images, BatchNorm after each convolution, Xavier
# initialisation, LeakyReLU.   python launch/train.py experiment=kuka_ppov1
defaults:
  - kuka_ppo
env:
  image_size: 84
algo:
  batch_norm: true
  init: xavier
  activation: leaky_relu
  conv: [[16, 8, 4], [32, 4, 2], [32, 3, 1]]   # 84 px -> 20 -> 9 -> 7
