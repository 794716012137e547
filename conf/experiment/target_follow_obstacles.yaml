# @package _global_
# A pursuer that goes around obstacles: DDPG on spline targets walking behind 4 round obstacles, with a
# LiDAR fan in the observation (observation=egocentric_lidar: the 9 egocentric values + 24 sectors of 72
# beams, 4 m), chasing on after the first reach; pre-trained on the kinematic model, then fine-tuned on
# wheels as the paper does:
#   python launch/train.py experiment=target_follow_obstacles                                        # 1. kinematic
#   python launch/train.py experiment=target_follow_obstacles env.robot=wheeled init_from=<run 1> total_frames=200000
defaults:
  - target_follow_transfer
env:
  pattern: spline
  obstacles: 4
  observation: egocentric_lidar
  lidar: {beams: 72, policy_beams: 24, range_max: 4.0}
  end_on_reach: false
  episode_seconds: 60.0      # training episodes: twice as many per frame as the evaluation's 120 s
eval:
  interval: 30               # every 61k frames: an evaluation of 100 chase-on episodes is 120k env steps
  env:
    robot: wheeled
    end_on_reach: false
    episode_seconds: 120.0
total_frames: 300_000
