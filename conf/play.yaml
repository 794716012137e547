# python launch/play.py env=drone2d        fly one 100-s balloon game from the keyboard
# keys: UP/W both rotors up, DOWN/S both down, LEFT/A left rotor down, RIGHT/D right rotor down
defaults:
  - env: drone2d
  - _self_
  - override hydra/job_logging: stdout

seed: 1000              # the evaluation seed: the human meets the evaluation's first balloon sequence
hold_seconds: 0.25      # a key press acts this long (the viewer reports presses, never releases)
climb: 1.0              # UP/DOWN: change of both rotors as a fraction of hover (1 = the paper's DQN up/down)
drop: null              # LEFT/RIGHT: drop of one rotor as a fraction of hover; null: the DQN tilt's turn,
                        # 2 env.discrete_differential / 0.04 = 0.03; at most 2 env.differential / 0.04 = 0.15
countdown_seconds: 3.0  # the drone hovers at the start this long before the clock runs
end_seconds: 3.0        # the final score stays on screen this long
show_ui: false          # MuJoCo's side panels (Tab and Shift+Tab toggle them in the window)
camera_distance: 22.0   # m; the balloon area is 13.6 m wide

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
