# Slurm through Hydra's submitit launcher: one job per sweep run.
#   python launch/train.py -m hydra/launcher=slurm algo=sac,dqn seed=0,1,2 \
#       hydra.launcher.partition=<yours> run_dir='${hydra:sweep.dir}/${hydra:sweep.subdir}'
# Every submitit_slurm key can be overridden (hydra.launcher.<key>=...); the ones a run here needs:
defaults:
  - submitit_slurm
partition: null              # your cluster's partition (sinfo lists them); null = the cluster's default
cpus_per_task: 4             # MuJoCo threads for the batched env (env.nthread=0 uses all of them)
mem_gb: 8                    # a default run: ~1-2 GB (replay buffer of 400k frames included)
timeout_min: 60              # a default run is 3-10 min on 2 cores; 60 leaves room for larger total_frames
gpus_per_node: 0             # CPU only (torch CPU build)
tasks_per_node: 1
nodes: 1
array_parallelism: 64        # sweep runs running at once
submitit_folder: ${hydra.sweep.dir}/.submitit/%j   # Slurm logs and pickled jobs, beside the runs
