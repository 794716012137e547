# torchrl_nav training: python launch/train.py [group=option ...] [key=value ...]
# With no arguments: PPO on drone2d (4M env steps, about 3 minutes on 2 cores; PPO runs on every task,
# images included). `make train` adds algo=sac: SAC on drone2d, which beats the paper's PID in 5 minutes.
defaults:
  - env: drone2d
  - algo: ppo
  - curriculum: none
  - collector: sync
  - logger: default
  - _self_
  - experiment: null
  - override hydra/job_logging: stdout
  - override hydra/help: torchrl_nav

seed: 0
total_frames: ${algo.total_frames}  # env steps (one step = env.frame_skip physics frames); each algo has a default
torch_threads: 1             # torch threads for the learner; more fight MuJoCo's pool on 2 cores (measured 15x slower updates)
progress: true               # tqdm bar: frames, fps, return, score
# every run gets its own folder; an existing one is never overwritten (continue it with resume=)
run_dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}_${env.name}_${algo.name}_s${seed}
resume: null                 # a run folder to continue from its newest checkpoint
init_from: null              # a run folder or checkpoint whose network weights start this run

checkpoint:
  interval: 10               # iterations between checkpoints (a crash loses at most this many)
  keep_last: 2
  keep_best: true            # checkpoints/best: the networks of the best periodic evaluation (best.json: which)
  fallback: false            # on resume, if the newest checkpoint cannot be read: false = stop and say so,
                             # true = continue from the newest readable one
early_stop:                  # the kuka paper's stop: end training once the mean of metric over the last
  enabled: false             # `episodes` training episodes reaches threshold (then the final evaluation)
  metric: success            # success | return
  threshold: 0.5
  episodes: 100
eval:
  interval: 10               # iterations between evaluations
  episodes: 20               # one episode per env, the same cases for every agent
  seed: 1000                 # evaluation episodes are drawn from this seed, not the training seed
  record_envs: 3             # episodes recorded to rollouts/*.rrd at the end
  env: {}                    # env keys that differ for evaluation, e.g. {robot: wheeled}: a kinematic
                             # pre-training scored on the wheeled robot (target_follow_transfer)

hydra:
  run:
    dir: .                   # the run folder is ours (run_dir), created only after the config is checked
  output_subdir: null
  job:
    chdir: false
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
