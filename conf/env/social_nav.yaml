# social_nav: a Turtlebot3-Waffle-sized robot reaches goals among obstacles and walking people
# (docs/papers/social_nav.md). SI units; every constant of our reward definition is here.
name: social_nav
num_envs: 64                 # simulations stepped together in one mujoco.batch.Batch
nthread: 0                   # MuJoCo threads for the batch (0 = all CPUs)
action_mode: auto            # (v, w) is continuous; there is no discrete set
mjcf: turtlebot3_waffle.xml  # the robot, in envs_mjcf/ (the room is added by torchrl_nav/tasks/social_nav/rooms.py)
room: [6.0, 6.0]             # inner width and depth (m)
wall_thickness: 0.1
obstacles:                   # the paper's 7 static obstacles: shape and size; pose random per episode
  - {shape: box, size: [0.25, 0.25]}     # box sizes are half extents (m)
  - {shape: box, size: [0.4, 0.15]}
  - {shape: box, size: [0.2, 0.3]}
  - {shape: cylinder, radius: 0.2}
  - {shape: cylinder, radius: 0.25}
  - {shape: cylinder, radius: 0.15}
  - {shape: box, size: [0.3, 0.2]}
obstacle_height: 0.5
min_gap: 0.6                 # m between obstacles' bounding circles and from walls (> robot diameter: always solvable)
layout_file: null            # a YAML room (see torchrl_nav/tasks/social_nav/rooms.py): replaces room, obstacles and people
num_people: 3                # walking people (the paper's final stage: 3); may change between episodes
max_people: 5                # person slots in the scene and the observation
observed_people: 3           # the nearest people in the observation (padded, with a mask; at most max_people)
people_speed: [0.3, 0.8]     # preferred walking speed per person, uniform (m/s)
crowd: {}                    # social-force constants (torchrl_nav/tasks/social_nav/pedestrians.py CrowdParams)
lidar:
  beams: 360                 # Turtlebot3 LDS-01: 360 beams, 0.12-3.5 m
  range_min: 0.12
  range_max: 3.5
  policy_beams: 40           # sectors the policy sees (nearest return in each 9-degree sector)
  scale: log                 # log(d / range_min) / log(range_max / range_min): fine resolution near obstacles
ctrl_dt: 0.2                 # s per action (physics at 0.02 s)
episode_seconds: 60.0        # time limit (truncation)
max_linear: 0.26             # m/s, Turtlebot3 Waffle
max_angular: 1.82            # rad/s, Turtlebot3 Waffle
reverse: false               # the action's v covers [0, max_linear]; true: [-max_linear, max_linear]
safety_stop:                 # a LiDAR protective field (torchrl_nav/sim/safety_stop.py): (v, w) is shortened so
  enabled: false             # no step carries the field into what the last scan saw (off: the paper's robot)
  margin: 0.02               # m; the field is a disc about the axle, radius collision_radius + 64 mm axle offset
                             # + margin: what turning in place sweeps, so a halted robot can always turn away
  response_time: 0.1         # s, the servos' time constant (envs_mjcf/turtlebot3_waffle.xml kv)
  penalty: 0.0               # safety reward per step whose command the stop shortened (<= 0)
expert:                      # a privileged teacher (torchrl_nav/tasks/social_nav/expert.py) that labels every
  enabled: false             # state for algo=imitation: it searches plans against the sim's own map and crowd,
                             # so it is a teacher, never an entrant (its other keys: ExpertParams)
  label: always              # which states it labels: always, near_people (a person within near_people m of the
  near_people: 3.0           # footprint; others NaN) or never (NaN: a worker that must carry the key, unlabelled)
collision_radius: 0.21       # m, the footprint's half-diagonal (281 x 306 mm)
goal_radius: 0.3             # m, reaching the goal = the footprint centre within this distance
goal_min_distance: 2.0       # m between start and goal
progress_distance: straight  # the distance the progress reward counts: straight (the line to the goal) or path
                             # (a field per episode around walls and obstacles: no local minimum at a wall)
goal_observation: straight   # the goal distance and bearing the policy observes: the straight line's, or path: the
                             # path's length and the way it leaves the robot (a global planner's guidance, from the map)
policy_features: none        # approach: the policy's networks also see each tracked person's closest approach if both
                             # kept their velocities (point and time; tasks/social_nav/observation.py); the observation is unchanged
spawn_clearance: 0.3         # m of free space around the start, the goal and people when drawn
reward_terms: {safety: true, efficiency: true, social: true}   # switch terms off here (or by curriculum)
reward:
  collision: -20.0           # safety: on any collision (ends the episode)
  proximity: -0.2            # safety: per step, x (margin - clearance) / margin of the nearest LiDAR return
  safety_margin: 0.25        # m of clearance (beyond the footprint) where proximity starts
  progress: 10.0             # efficiency: per m of goal distance gained (potential-based)
  goal: 20.0                 # efficiency: on reaching the goal
  time: -0.01                # efficiency: per step
  personal: -0.1             # social: per step and person, x depth into the personal zone / its size
  intimate: -1.0             # social: per step and person, x depth into the intimate zone / its size
  front_cut: -0.05           # social: per step and walking person the robot stands in front of
  personal_zone: 1.2         # m, footprint to footprint
  intimate_zone: 0.45        # m
  front_angle: 0.5236        # rad (30 deg) either side of a person's walking direction
  robot_intrusion: 0.0       # social: per step inside someone's intimate zone while the robot's own velocity
                             # closes the distance to that person (the robot-attributable intrusion)
  time_to_collision: 0.0     # social: per step, x (1 - ttc / ttc_horizon) with ttc the time to collision with the
                             # nearest-in-time person if both kept their velocities (the min_ttc metric's)
  ttc_horizon: 4.0           # s; a collision further ahead than this costs nothing
