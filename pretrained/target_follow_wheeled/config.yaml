env:
  name: target_follow
  num_envs: 64
  nthread: 0
  action_mode: auto
  mjcf: null
  robot: wheeled
  pattern: mixed
  path_file: null
  circle_radius: 3.0
  center_range:
  - 2.0
  - 9.0
  noise: 0.1
  angle_step: 0.1
  segment_range:
  - 2.0
  - 10.0
  target_speed: 0.3
  ctrl_dt: 0.1
  episode_seconds: 120.0
  max_linear: 0.5
  max_angular: 2.0
  reverse: false
  observation: egocentric
  success_radius: 0.5
  reward:
    distance_max: 17.0
    distance_offset: 15.0
    distance_slope: 25.0
    heading_max: 17.0
    heading_offset: 16.0
    heading_slope: 20.4
    heading_limit: 1.5707963267948966
    heading_tolerance: 0.01
    reach: 400.0
    step_offset: -34.0
algo:
  name: ddpg
  total_frames: 400000
  frames_per_batch: 2048
  buffer_size: 400000
  batch_size: 512
  utd_ratio: 0.0625
  warmup_frames: 4096
  actor_lr: 0.001
  critic_lr: 0.001
  gamma: 0.99
  tau: 0.01
  ou_sigma: 0.2
  ou_theta: 0.15
  noise_annealing_frames: 100000
  noise_end: 0.1
  grad_clip: null
  reward_scale: 0.01
  model: default
  hidden:
  - 128
  - 128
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
total_frames: 60000
torch_threads: 1
progress: false
run_dir: /work/main/outputs/transfer_study/finetune_s0
resume: null
init_from: /work/main/outputs/transfer_study/kinematic_s0
checkpoint:
  interval: 10
  keep_last: 2
  fallback: false
eval:
  interval: 5
  episodes: 100
  seed: 1000
  record_envs: 3
