# several worker processes, each with its own batched env (TorchRL MultiAsyncCollector); every batch
# is the first-ready worker's whole frames_per_batch, so a batch may come from weights one update old;
# env.nthread is divided among them
name: multiasync
num_workers: 2
