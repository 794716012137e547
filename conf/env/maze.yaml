# maze: a LiDAR diff-drive student learns to exit mazes by following a right-hand expert
# (docs/papers/maze_imitation.md). SI units; every constant of the task and the paper's final reward
# is here (see torchrl_nav/tasks/maze/: task.py, generator.py and right_hand.py).
name: maze
num_envs: 64                 # simulations stepped together in one mujoco.batch.Batch
nthread: 0                   # MuJoCo threads for the batch (0 = all CPUs)
action_mode: auto            # (v, w) is continuous; there is no discrete set
mjcf: turtlebot3_waffle.xml  # the student, in envs_mjcf/ (the maze is added by torchrl_nav/tasks/maze/generator.py)
mode: follow_expert          # follow_expert: the paper's training (C_max stop, heading and distance penalties);
                             # solo: no expert (same observation; success = reaching the exit)
maze_file: null              # a text maze (# wall, S start, E exit, space or . free; e.g. scenarios/mazes/small.txt)
maze_set: train              # generated mazes: train (even maze seeds) | test (odd seeds); evaluation uses test
cells: [5, 5]                # columns, rows of generated mazes (may change between episodes, up to max_cells)
max_cells: null              # wall slots in the model for at most this grid (null: cells)
corridor: 1.0                # m, corridor width (2.4 robot diameters: room to turn and to cut corners)
wall_thickness: 0.1          # m
wall_height: 0.3             # m (the scan plane is 0.172 m up)
loops: 0.0                   # fraction of standing interior walls removed: loops and short dead ends (0: perfect)
start_distance: 0.5          # the start is >= this x the largest passage distance from the exit
cell_size: null              # m per character of a text maze (null: corridor)
lidar:                       # a forward fan, the paper's 25 beams
  beams: 25
  fov: 3.141592653589793     # rad (180 deg: the side walls are seen, for centring)
  range_min: 0.12            # m (Turtlebot3 LDS-01)
  range_max: 3.5
  policy_beams: 25
  scale: linear              # range / range_max
ctrl_dt: 0.1                 # s per action, the paper's step (physics at 0.02 s)
episode_seconds: 400.0       # time limit (truncation); the expert alone needs 30-240 s on a 5 x 5 maze
max_linear: 0.26             # m/s, Turtlebot3 Waffle
max_angular: 1.82            # rad/s
reverse: false               # the action's v covers [0, max_linear]; true: [-max_linear, max_linear]
robot_radius: 0.21           # m, the footprint's half-diagonal (281 x 306 mm): LiDAR and wall-contact stop
label_lookahead: 0.5         # m: imitation labels pursue the expert's walk this far beyond the student
max_expert_distance: 1.0     # C_max (m; paper: 0.3 in its units): about one cell pitch (1.1 m)
expert_speed: 0.2            # m/s with the student close (below the student's 0.26, so it can catch up)
expert_stop_distance: 0.8    # m: expert speed = expert_speed x clip(1 - d / 0.8, 0, 1); it waits short of C_max
stall_steps: 20              # stall: the sum of every stall_stride-th of the last stall_steps |v| ...
stall_stride: 4
stop_speed: 0.01             # ... below this (m/s) is the paper's "sum is 0" (also the impasse's "stopped")
impasse_steps: 5             # impasse: stopped and turning over the last 5 steps
turn_speed: 0.05             # rad/s: a sum of |w| above this is "turning"
reward:                      # r = dist + lid_rot + v + 0.0015 w^2 + 0.3 impasse + 10 finish - 0.8 rot_e - C - 1.5 isdone
  dist: 1.0                  # x distance from the start (m)
  lid_rot: 1.0               # x (mean of the 5 central beams - corridor width) (m)
  speed: 1.0                 # x v (m/s)
  turn: 0.0015               # x w^2
  impasse: 0.3               # x impasse ...
  impasse_value: 0.5         # ... = +0.5 stopped and turning, -0.5 stopped and not turning
  finish: 10.0               # on reaching the exit
  heading: -0.8              # x rot_e, the heading difference to the expert (rad); 0 in solo
  distance: -1.0             # x C, the distance to the expert (m); 0 in solo
  failure: -1.5              # on a failure stop (stall, collision, lost)
