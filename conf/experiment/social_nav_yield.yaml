# @package _global_
# PPO that leaves a person's line before the person arrives: social_nav_scenarios with a penalty on the
# constant-velocity time to collision with people (env.reward.time_to_collision: per step, x (1 - ttc / 4 s)),
# so a fast person walking at the robot costs from the moment the collision is foreseeable, not only at the
# contact; collisions at -50, and the workers weighted to the encounters the policies fail most (two in the
# frontal corridor, one in random rooms, one in each other family).
# python launch/train.py experiment=social_nav_yield init_from=<a social_nav PPO run>
defaults:
  - social_nav_scenarios
env:
  reward:
    collision: -50.0
    time_to_collision: -1.0
    ttc_horizon: 4.0
collector:
  worker_env:
    - {}
    - {layout_file: scenarios/social_nav/frontal_corridor.yaml}
    - {layout_file: scenarios/social_nav/frontal_corridor.yaml}
    - {layout_file: scenarios/social_nav/fast_people.yaml}
    - {layout_file: scenarios/social_nav/doorway.yaml}
    - {layout_file: scenarios/social_nav/dense_room.yaml, max_people: 10}
    - {layout_file: scenarios/social_nav/groups.yaml, max_people: 6}
    - {layout_file: scenarios/social_nav/junction_crossing.yaml}
    - {layout_file: scenarios/social_nav/overtaking.yaml}
