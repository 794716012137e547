env:
  name: drone2d
  num_envs: 256
  nthread: 0
  action_mode: auto
  mjcf: drone2d.xml
  mode: train
  episode_seconds: 20.0
  game_seconds: 100.0
  respawn_seconds: 3.0
  frame_skip: 5
  differential: 0.003
  discrete_differential: 0.0006
  discrete_set: grid5
  gravity: 9.81
  px_per_m: 29.358
  hit_radius: 1.703
  crash_distance: 34.06
  balloon_half_extent: 6.81
  reward:
    alive: 0.016666666666666666
    distance: -0.00016666666666666666
    balloon: 100.0
    crash: -1000.0
algo:
  name: dqn
  total_frames: 400000
  frames_per_batch: 2048
  buffer_size: 1000000
  batch_size: 512
  utd_ratio: 0.0625
  warmup_frames: 4096
  lr: 0.0005
  gamma: 0.99
  n_step: 3
  tau: 0.005
  eps_start: 1.0
  eps_end: 0.05
  eps_annealing_frames: 200000
  grad_clip: 10.0
  loss_function: smooth_l1
  reward_scale: 0.01
  hidden:
  - 128
  - 128
  dueling: true
  activation: relu
curriculum:
  name: none
collector:
  name: sync
  num_workers: 1
logger:
  backends:
  - csv
  - rerun
seed: 0
total_frames: 1500000
torch_threads: 1
progress: true
run_dir: outputs/2026-12-14/04-56-49_drone2d_dqn_s0
resume: null
init_from: null
checkpoint:
  interval: 10
  keep_last: 2
  keep_best: true
  fallback: false
early_stop:
  enabled: false
  metric: success
  threshold: 0.5
  episodes: 100
eval:
  interval: 10
  episodes: 20
  seed: 1000
  record_envs: 3
  env: {}
