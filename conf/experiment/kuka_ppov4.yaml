# @package _global_
# PPOv4: PPOv3 with a self-attention layer over the feature map's positions after the convolutions.
# python launch/train.py experiment=kuka_ppov4
defaults:
  - kuka_ppov3
algo:
  attention: true
