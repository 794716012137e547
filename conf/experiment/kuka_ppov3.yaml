# @package _global_
# PPOv3: tuned, one convolutional trunk shared by the actor and the critic (TorchRL
# ActorValueOperator), 48 x 48 RGB.   python launch/train.py experiment=kuka_ppov3
defaults:
  - kuka_ppo
algo:
  shared_trunk: true
  lr: 5.0e-4
  entropy_coeff: 0.005
  epochs: 6
