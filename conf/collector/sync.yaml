# one batched env in the training process (TorchRL Collector)
name: sync
num_workers: 1
