env:
  name: maze
  num_envs: 64
  nthread: 0
  action_mode: auto
  mjcf: turtlebot3_waffle.xml
  mode: solo
  maze_file: null
  maze_set: train
  cells:
  - 5
  - 5
  max_cells: null
  corridor: 1.0
  wall_thickness: 0.1
  wall_height: 0.3
  loops: 0.0
  start_distance: 0.5
  cell_size: null
  lidar:
    beams: 25
    fov: 3.141592653589793
    range_min: 0.12
    range_max: 3.5
    policy_beams: 25
    scale: linear
  ctrl_dt: 0.1
  episode_seconds: 400.0
  max_linear: 0.26
  max_angular: 1.82
  reverse: false
  robot_radius: 0.21
  label_lookahead: 0.5
  max_expert_distance: 1.0
  expert_speed: 0.2
  expert_stop_distance: 0.8
  stall_steps: 20
  stall_stride: 4
  stop_speed: 0.01
  impasse_steps: 5
  turn_speed: 0.05
  reward:
    dist: 1.0
    lid_rot: 1.0
    speed: 1.0
    turn: 0.0015
    impasse: 0.3
    impasse_value: 0.5
    finish: 10.0
    heading: -0.8
    distance: -1.0
    failure: -1.5
algo:
  name: imitation
  total_frames: 606208
  frames_per_batch: 16384
  buffer_size: 2000000
  batch_size: 512
  utd_ratio: 0.015625
  lr: 0.001
  loss_function: l2
  beta_start: 1.0
  beta_decay: 0.7
  beta_min: 0.0
  noise_std: 0.1
  grad_clip: 1.0
  hidden:
  - 256
  - 256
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
total_frames: 606208
torch_threads: 1
progress: false
run_dir: /work/main/outputs/benchmarks/maze/dagger_s0
resume: null
init_from: null
checkpoint:
  interval: 10
  keep_last: 2
  fallback: false
eval:
  interval: 10
  episodes: 100
  seed: 1000
  record_envs: 3
