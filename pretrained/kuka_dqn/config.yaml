env:
  name: kuka_grasp
  num_envs: 32
  nthread: 0
  action_mode: auto
  mjcf: kuka_iiwa.xml
  object_split: train
  num_shapes: 1000
  test_shapes: 100
  shape_seed: 0
  max_steps: 8
  ctrl_dt: 0.3333333333333333
  move_step: 0.06
  rotate_step: 0.25
  descent: 0.06
  start_height: 0.58
  grasp_height: 0.1
  lift_height: 0.2
  lift_to: 0.45
  close_seconds: 0.3
  lift_seconds: 0.6
  workspace_half: 0.12
  max_yaw: 1.5708
  drop_half: 0.08
  drop_spacing: 0.02
  settle_seconds: 0.8
  image_size: 48
  grayscale: true
  camera_jitter: 0.0
  camera_jitter_deg: 0.0
algo:
  name: dqn
  total_frames: 400000
  frames_per_batch: 256
  buffer_size: 102400
  batch_size: 128
  utd_ratio: 0.125
  warmup_frames: 2048
  lr: 0.0003
  gamma: 0.99
  tau: 0.01
  eps_start: 1.0
  eps_end: 0.05
  eps_annealing_frames: 40000
  grad_clip: 10.0
  reward_scale: 1.0
  hidden:
  - 128
  activation: relu
  conv:
  - - 16
    - 8
    - 4
  - - 32
    - 4
    - 2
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
total_frames: 102400
torch_threads: 1
progress: false
run_dir: /tmp/runs/kuka_dqn
resume: null
init_from: null
checkpoint:
  interval: 10
  keep_last: 2
  fallback: false
eval:
  interval: 40
  episodes: 100
  seed: 1000
  record_envs: 3
