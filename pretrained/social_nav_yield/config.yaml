env:
  name: social_nav
  num_envs: 8
  nthread: 0
  action_mode: auto
  mjcf: turtlebot3_waffle.xml
  room:
  - 6.0
  - 6.0
  wall_thickness: 0.1
  obstacles:
  - shape: box
    size:
    - 0.25
    - 0.25
  - shape: box
    size:
    - 0.4
    - 0.15
  - shape: box
    size:
    - 0.2
    - 0.3
  - shape: cylinder
    radius: 0.2
  - shape: cylinder
    radius: 0.25
  - shape: cylinder
    radius: 0.15
  - shape: box
    size:
    - 0.3
    - 0.2
  obstacle_height: 0.5
  min_gap: 0.6
  layout_file: null
  num_people: 4
  max_people: 5
  observed_people: 3
  people_speed:
  - 0.3
  - 1.4
  crowd: {}
  lidar:
    beams: 360
    range_min: 0.12
    range_max: 3.5
    policy_beams: 40
    scale: log
  ctrl_dt: 0.2
  episode_seconds: 60.0
  max_linear: 0.26
  max_angular: 1.82
  reverse: false
  safety_stop:
    enabled: false
    margin: 0.02
    response_time: 0.1
    penalty: 0.0
  expert:
    enabled: false
  collision_radius: 0.21
  goal_radius: 0.3
  goal_min_distance: 2.0
  progress_distance: path
  goal_observation: path
  spawn_clearance: 0.3
  reward_terms:
    safety: true
    efficiency: true
    social: true
  reward:
    collision: -50.0
    proximity: -0.2
    safety_margin: 0.25
    progress: 10.0
    goal: 20.0
    time: -0.01
    personal: -0.1
    intimate: -1.0
    front_cut: -0.05
    personal_zone: 1.2
    intimate_zone: 0.45
    front_angle: 0.5236
    robot_intrusion: -0.5
    time_to_collision: 0.0
    ttc_horizon: 4.0
algo:
  name: ppo
  total_frames: 4000000
  frames_per_batch: 9216
  lr: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 0.001
  critic_coeff: 0.5
  epochs: 10
  minibatch_size: 512
  grad_clip: 1.0
  reward_scale: 0.1
  hidden:
  - 128
  - 128
  distribution: normal
  activation: tanh
curriculum:
  name: none
collector:
  name: multisync
  num_workers: 9
  worker_env:
  - {}
  - layout_file: scenarios/social_nav/frontal_corridor.yaml
  - layout_file: scenarios/social_nav/frontal_corridor.yaml
  - layout_file: scenarios/social_nav/fast_people.yaml
  - layout_file: scenarios/social_nav/doorway.yaml
  - layout_file: scenarios/social_nav/dense_room.yaml
    max_people: 10
  - layout_file: scenarios/social_nav/groups.yaml
    max_people: 6
  - layout_file: scenarios/social_nav/junction_crossing.yaml
  - layout_file: scenarios/social_nav/overtaking.yaml
logger:
  backends:
  - csv
  - rerun
seed: 9
total_frames: 3000000
torch_threads: 1
progress: false
run_dir: outputs/ship/social_nav_yield_scratch_s9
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
  interval: 20
  episodes: 100
  seed: 1000
  record_envs: 3
  env: {}
