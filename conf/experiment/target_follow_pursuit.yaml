# @package _global_
# A pursuer for targets that are hard to catch: DDPG on every target family (pattern=all: the paper's
# three and spline, varying_speed, evasive), chasing on after the first reach so staying with the target
# pays; pre-trained on the kinematic model, then fine-tuned on wheels as the paper does:
#   python launch/train.py experiment=target_follow_pursuit                                        # 1. kinematic
#   python launch/train.py experiment=target_follow_pursuit env.robot=wheeled init_from=<run 1> total_frames=200000
defaults:
  - target_follow_transfer
env:
  pattern: all
  end_on_reach: false
  episode_seconds: 60.0      # training episodes: twice as many per frame as the evaluation's 120 s
eval:
  interval: 30               # every 61k frames: an evaluation of 100 chase-on episodes is 120k env steps
  env:
    robot: wheeled
    pattern: all
    end_on_reach: false
    episode_seconds: 120.0
total_frames: 300_000
