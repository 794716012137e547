# several worker processes, each with its own batched env (TorchRL MultiSyncCollector);
# env.nthread is divided among them
name: multisync
num_workers: 2
