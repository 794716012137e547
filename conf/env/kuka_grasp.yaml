# kuka_grasp: top-down vision grasping of diverse objects with a KUKA-iiwa-like arm
# (docs/papers/kuka_grasp.md, after PyBullet's KukaDiverseObjectEnv). SI units; heights are
# measured from the tray floor. See torchrl_nav/tasks/kuka_grasp/task.py and envs_mjcf/kuka_iiwa.xml.
# observation: the camera image, uint8 (3, H, W) channels first, or (1, H, W) with grayscale.
name: kuka_grasp
num_envs: 16                 # simulations stepped (and rendered) together; each env step is 80 physics substeps
nthread: 0                   # MuJoCo threads for the batch (0 = all CPUs)
action_mode: auto            # continuous (dx, dy, d_angle) in [-1, 1]^3, or discrete: the paper's 7 actions
                             # (no-op, +-dx, +-dy, +-d_angle); auto: what algo needs (dqn -> discrete)
mjcf: kuka_iiwa.xml          # the arm, gripper, table, tray, lights and camera (objects are added in code)
object_split: train          # train | test: shapes 0-899 train, 900-999 are held out (evaluation uses test)
num_shapes: 1000             # paper: 1000 procedurally generated shapes (half convex hulls, half compounds)
test_shapes: 100             # paper: the last 100 are the test set
shape_seed: 0                # the shape family: shape i is a pure function of (shape_seed, i)
max_steps: 8                 # paper: at most 8 steps (the grasp is forced at the last)
ctrl_dt: 0.3333333333333333  # s per action (paper: 80 substeps of 1/240 s)
move_step: 0.06              # paper: dx, dy = 0.06 m per unit action
rotate_step: 0.25            # paper: 0.25 rad of wrist rotation per unit action
descent: 0.06                # paper: the end effector descends 0.06 m by itself each step (the "height hack")
start_height: 0.58           # m of the end effector (the palm's underside) above the floor at the start
                             # (0.58 - 8 x 0.06 = 0.10: the grasp height is reached at the 8th step)
grasp_height: 0.1            # paper: at or below 0.1 m the gripper closes and lifts, and the episode ends
lift_height: 0.2             # paper: reward 1 if an object's centre ends above 0.2 m, else 0
lift_to: 0.45                # m: the scripted lift raises the end effector to this height
close_seconds: 0.3           # s to close the fingers (then the lift, then 0.2 s of holding)
lift_seconds: 0.6            # s to lift
workspace_half: 0.12         # m: the end effector stays within +-this of the tray centre (the tray is +-0.15 inside)
max_yaw: 1.5708              # rad: the wrist angle is clipped to +-this (the jaw is symmetric)
drop_half: 0.08              # m: the 5 objects are dropped within +-this of the tray centre, at random orientations
                             # (random actions then succeed in ~22% of episodes; the paper's env: 20-30%)
drop_spacing: 0.02           # m of air between the bounding spheres of objects stacked for the drop (no overlap)
settle_seconds: 0.8          # s of physics after the drop
image_size: 48               # px, square (paper: 48 x 48; PPOv1 and later: 84)
grayscale: false             # one luma channel (the paper's DQN)
camera_jitter: 0.0           # m: per-episode random offset of the camera's look-at point (paper: an optional small
                             # perturbation); the camera itself (pose, fov 20 deg) is tray_cam in the MJCF
camera_jitter_deg: 0.0       # deg: per-episode random change of the camera's azimuth and elevation
