env:
  name: target_follow
  num_envs: 64
  nthread: 0
  action_mode: auto
  mjcf: null
  robot: wheeled
  pattern: spline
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
  episode_seconds: 60.0
  max_linear: 0.5
  max_angular: 2.0
  reverse: false
  observation: egocentric_lidar
  success_radius: 0.5
  end_on_reach: false
  spline_waypoints: 8
  spline_speed: 0.3
  speed_range:
  - 0.5
  - 1.3
  speed_period: 20.0
  wander_speed: 0.6
  evade_speed: 0.9
  evade_radius: 2.0
  evade_turn: 1.0
  path_noise: 0.0
  path_time_offset: 0.0
  obstacles: 4
  obstacle_radius: 0.4
  obstacle_gap:
  - 0.3
  - 1.0
  robot_radius: 0.12
  lidar:
    beams: 72
    policy_beams: 24
    range_max: 4.0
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
    collision: -2000.0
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
  n_step: 1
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
  compile: false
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
total_frames: 300000
torch_threads: 1
progress: false
run_dir: outputs/ship/target_follow_obstacles_s0
resume: null
init_from: outputs/ship/target_follow_obstacles_kin_s0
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
  interval: 30
  episodes: 100
  seed: 1000
  record_envs: 3
  env:
    robot: wheeled
    end_on_reach: false
    episode_seconds: 120.0
