# drone2d: the planar quadrotor balloon game (docs/papers/drone2d.md), SI units.
# Scale: 1 m = 29.358 px and 60 Hz frames, so the game's 0.08 px/frame^2 gravity is 9.81 m/s^2.
name: drone2d
num_envs: 256                # simulations stepped together in one mujoco.batch.Batch
nthread: 0                   # MuJoCo threads for the batch (0 = all CPUs)
action_mode: auto            # auto | continuous | discrete (auto: what algo needs; dqn -> the 5 paper actions)
mjcf: drone2d.xml            # in envs_mjcf/, or a path
mode: train                  # train: 20-s episodes ending on a crash; game: the 100-s balloon game
episode_seconds: 20.0        # paper: training episodes of 20 s
game_seconds: 100.0          # paper: the balloon game lasts 100 s
respawn_seconds: 3.0         # paper: a crash puts the drone out for 3 s
frame_skip: 5                # paper: each action is held for 5 frames of 1/60 s
differential: 0.003          # paper's d (hover thrust = 0.04): 0.0006 = SAC run 2, 0.003 = SAC_2
discrete_differential: 0.0006  # the DQN tilt actions (0.0406, 0.0394)
discrete_set: paper          # DQN actions: paper (the 5 above) or grid5 ((a0, a1) on a 5 x 5 grid, d = differential)
gravity: 9.81                # m/s^2 (paper: 0.08 px/frame^2)
px_per_m: 29.358             # the length scale, used to keep the reward in the paper's pixel units
hit_radius: 1.703            # paper: 50 px
crash_distance: 34.06        # paper: 1000 px from the balloon
balloon_half_extent: 6.81    # paper: balloons uniform in [200, 600) px, i.e. +-200 px around the start
reward:                      # per-frame terms in the paper's units, summed over the 5 frames of a step
  alive: 0.016666666666666666    # +1/60 per frame alive
  distance: -0.00016666666666666666  # -distance_px / (100 * 60) per frame
  balloon: 100.0             # per balloon reached
  crash: -1000.0             # on a crash (ends a training episode)
