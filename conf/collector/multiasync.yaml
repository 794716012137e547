# several worker processes, each with its own batched env (TorchRL MultiAsyncCollector); every batch
# is the first-ready worker's whole frames_per_batch, so a batch may come from weights one update old;
# env.nthread is divided among them
name: multiasync
num_workers: 2
worker_env: []               # one {env key: value} per worker, replacing those keys of its env (e.g. a layout_file
                             # each, so every batch mixes rooms); [] = every worker runs env as it is
