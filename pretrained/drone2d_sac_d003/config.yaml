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
  name: sac
  total_frames: 400000
  frames_per_batch: 2048
  buffer_size: 1000000
  batch_size: 512
  utd_ratio: 0.0625
  warmup_frames: 4096
  actor_lr: 0.001
  critic_lr: 0.001
  alpha_lr: 0.001
  alpha_init: 0.05
  gamma: 0.99
  tau: 0.05
  grad_clip: null
  reward_scale: 0.01
  hidden:
  - 64
  - 64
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
total_frames: 5000000
torch_threads: 1
progress: true
run_dir: outputs/2026-12-14/01-41-13_drone2d_sac_s0
resume: null
init_from: null
checkpoint:
  interval: 10
  keep_last: 2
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
