# TorchRL's Ray collector (Collector(backend="ray")): one Ray actor per worker, each a TorchRL Collector
# over its own batched env; the policy weights (and the curriculum stage) reach a worker before each rollout.
# Several machines: `ray start --head --node-ip-address=<ip>` on one, `ray start --address=<ip>:6379` on
# the others, then collector=ray collector.ray.address=auto (see README, "Distributed and sweeps").
name: ray
num_workers: 2
sync: true                   # true: a batch stacks one rollout of every worker (frames_per_batch / num_workers
                             # each); false: the first-ready worker's whole frames_per_batch
worker_env: []               # one {env key: value} per worker, replacing those keys of its env; [] = env as it is
ray:
  address: null              # null: start a local Ray listening on 127.0.0.1 only (stopped with the run);
                             # auto: join the cluster `ray start` made on this machine; or <host>:<port>
  num_cpus: 1                # Ray CPUs per worker; its env gets this many MuJoCo threads (or env.nthread / num_workers)
  memory_mb: 1024            # memory Ray reserves per worker (a drone2d worker of 256 envs: 0.53 GB RSS)
  object_store_mb: 200       # a local Ray's shared object store (batches pass through it); ignored when joining
