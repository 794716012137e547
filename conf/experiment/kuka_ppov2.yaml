# @package _global_
# PPOv2: PPOv1 with parallel environments: two worker processes of 32 batched envs each
# (TorchRL MultiSyncCollector).   python launch/train.py experiment=kuka_ppov2
defaults:
  - kuka_ppov1
  - override /collector: multisync
collector:
  num_workers: 2
algo:
  frames_per_batch: 2048     # 2 workers x 32 envs x 32 steps
  minibatch_size: 512
