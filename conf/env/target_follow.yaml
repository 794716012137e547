# target_follow: a differential-drive robot chases a moving target (docs/papers/target_follow.md).
# SI units; every constant of the paper's task and reward is here (see torchrl_nav/tasks/target_follow/task.py).
name: target_follow
num_envs: 64                 # simulations stepped together in one mujoco.batch.Batch
nthread: 0                   # MuJoCo threads for the batch (0 = all CPUs)
action_mode: auto            # (V, W) is continuous; there is no discrete set
mjcf: null                   # null: envs_mjcf/diffdrive_<robot>.xml; or a file in envs_mjcf/, or a path
robot: kinematic             # kinematic: the paper's "mathematical model" (pre-training, cheap);
                             # wheeled: its "physics simulator" (two driven wheels, a caster, friction)
pattern: mixed               # noisy_circle | circle | segment | mixed (one of the three per episode) | csv
                             # | spline | varying_speed | evasive | hard (one of these three per episode)
                             # | all (one of the paper's three or the hard three per episode)
path_file: null              # CSV of timed waypoints, header t,x,y (s, m, m), for pattern=csv: linear
                             # between waypoints, held at the last one after the end
circle_radius: 3.0           # m (paper: 3)
center_range: [2.0, 9.0]     # m: the circle's centre x_c and y_c, each uniform in it (paper: [2, 9])
noise: 0.1                   # m: noisy_circle's deviation per axis, uniform, fresh each step (paper: +-0.1)
angle_step: 0.1              # rad/s: the circle's angular speed, 0.3 m/s on the 3-m circle. The paper's
                             # "a = a + 1 each step" fits neither unit: 1 rad per step jumps 2.9 m along
                             # the circle, 1 deg per 0.1-s step is 0.52 m/s, faster than the robot;
                             # 0.1 rad/s keeps the target at 60% of the robot's top speed, so it can catch up
segment_range: [2.0, 10.0]   # m: the segment pattern moves along x or y (random) between these bounds,
                             # from a random start in a random direction; the other coordinate is uniform in them
target_speed: 0.3            # m/s along the segment (as fast as on the circle)
ctrl_dt: 0.1                 # s per action (physics at 5 ms: 20 substeps)
episode_seconds: 120.0       # time limit (truncation): 1200 steps; the paper allows up to 5000 steps
max_linear: 0.5              # m/s: the robot's top speed, faster than the target's 0.3
max_angular: 2.0             # rad/s
reverse: false               # the action's V covers [0, max_linear]; true: [-max_linear, max_linear]
observation: egocentric      # paper: its 15 world-frame values (position, quaternion, velocities, target);
                             # egocentric: 9 values in the robot's frame (target offset, distance, heading
                             # error, speed, yaw rate, target velocity), what the 15 imply, ready for the policy
                             # egocentric_lidar: those 9, then the LiDAR fan's sectors (env.lidar; needed to see obstacles)
success_radius: 0.5          # m: reaching the target region ends the episode as a success
end_on_reach: true           # paper: reaching ends the episode; false: chase on to the time limit (success =
                             # reached once), and the evaluation reports the tracking share after the first reach
spline_waypoints: 8          # spline / varying_speed: a smooth curve through this many random waypoints
                             # (uniform in segment_range^2), walked back and forth
spline_speed: 0.3            # m/s along the spline
speed_range: [0.5, 1.3]      # varying_speed: its speed swings between these fractions of max_linear (a sine)
speed_period: 20.0           # s: one swing
wander_speed: 0.6            # evasive: x max_linear while the robot is farther than evade_radius
evade_speed: 0.9             # evasive: x max_linear while fleeing (below 1: catchable)
evade_radius: 2.0            # m: the evasive target turns away from a robot nearer than this
evade_turn: 1.0              # rad/s: its turn rate (it stays in the 12 x 12 m arena from (0, 0))
path_noise: 0.0              # m: pattern=csv's uniform deviation per axis and step
path_time_offset: 0.0        # s: pattern=csv starts each episode at a uniform time in [0, this] of the file
obstacles: 0                 # static round obstacles per episode, each where the target walks behind it
                             # (between a point of its path and the start); touching one ends the episode
                             # as a collision (a failure). 0: the paper's empty floor. Not with evasive/hard/all
obstacle_radius: 0.4         # m
obstacle_gap: [0.3, 1.0]     # m between the target's path and an obstacle's edge, uniform
robot_radius: 0.12           # m: the footprint's radius, for the obstacle collisions
lidar: {}                    # observation=egocentric_lidar's fan: beams, policy_beams, range_min, range_max,
                             # fov, scale (default 360 beams pooled into 40 log-scaled sectors, 0.12-3.5 m)
reward:
  distance_max: 17.0         # distance term: +17 when the distance shrinks by >= 0.08 m in a step,
                             # -17 when it grows by >= 1.28 m (the thresholds make the ramp continuous)
  distance_offset: 15.0      # the ramp 15 - 25 (d_new - d_old): 15 when the distance does not change
  distance_slope: 25.0       # per m of growth in one step
  heading_max: 17.0          # heading term: +17 at gamma = 0, -17 for |gamma| >= heading_limit
  heading_offset: 16.0       # the ramp 16 - 20.4 |gamma| ...
  heading_slope: 20.4        # ... per rad (-16.04 at pi/2)
  heading_limit: 1.5707963267948966  # rad (pi/2): where the ramp ends
  heading_tolerance: 0.01    # rad within which gamma counts as 0 (+17)
  reach: 400.0               # on reaching the target region (ends the episode)
  step_offset: -34.0         # per step. The two terms earn up to +34 a step, so hovering next to the target
                             # out-earns the +400 for reaching it (at gamma 0.99: ~3400 vs 400); -34 makes
                             # every step cost and reaching the best outcome. 0 = the paper's exact values
  collision: -2000.0         # on touching an obstacle (env.obstacles > 0; it ends the episode): more than
                             # the -34 a step it would save, so crashing never pays
