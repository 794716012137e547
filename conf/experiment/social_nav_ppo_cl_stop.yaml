# @package _global_
# PPO + the four-stage curriculum on a robot with a LiDAR safety stop (torchrl_nav/sim/safety_stop.py):
# the policy's (v, w) is shortened whenever it would carry the protective field into what the scan sees.
# Same PPO settings and frame budget as experiment=social_nav_ppo_cl; the stop is on in training and in
# every evaluation of the run.   python launch/train.py experiment=social_nav_ppo_cl_stop
defaults:
  - social_nav_ppo_cl
env:
  safety_stop:
    enabled: true
    penalty: -0.5            # per shortened step: without it, 2M frames of plain PPO (seed 0, the earlier
                             # footprint-centred field) learnt to lean on the stop (0 collisions, but 13-21%
                             # timeouts in its last 6 evaluations)
