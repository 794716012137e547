# @package _global_
# PPO for the close encounters, trained on the suite's scenario families beside random rooms:
# social_nav_scenarios' reward and people, collisions at -50, the workers weighted to the encounters the
# policies fail most (two in the frontal corridor, one in random rooms, one in each other family), and the
# progress reward counted along the path around walls and obstacles (env.progress_distance=path), so a
# goal behind the doorway's wall no longer pays the robot for waiting at the wall, and the path's length and
# bearing observed in place of the straight line's (env.goal_observation=path: where the door is).
# pretrained/social_nav_yield is this experiment from scratch (its manifest: seed 9, 3M frames).
# python launch/train.py experiment=social_nav_yield seed=9 total_frames=3000000
defaults:
  - social_nav_scenarios
env:
  progress_distance: path
  goal_observation: path
  reward:
    collision: -50.0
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
