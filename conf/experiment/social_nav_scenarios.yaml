# @package _global_
# PPO that gives way, trained on the suite's scenario families beside random rooms: social_nav_give_way's
# reward and people, and 9 worker processes (TorchRL's MultiSyncCollector), two in random rooms and one in
# each family of scenarios/social_nav/, so every batch mixes open rooms with frontal passing in a corridor,
# crossings, overtaking, a doorway, groups, a dense room and people faster than the robot. The families
# draw their cases from the run's seed and the workers' env ids, never from the suite's evaluation seed.
# python launch/train.py experiment=social_nav_scenarios
defaults:
  - social_nav_give_way
  - override /collector: multisync
env:
  num_envs: 8                # per worker: 9 x 8 = 72 simulations
algo:
  frames_per_batch: 9216     # 72 envs x 128 steps
collector:
  num_workers: 9
  worker_env:
    - {}
    - {}
    - {layout_file: scenarios/social_nav/dense_room.yaml, max_people: 10}
    - {layout_file: scenarios/social_nav/doorway.yaml}
    - {layout_file: scenarios/social_nav/fast_people.yaml}
    - {layout_file: scenarios/social_nav/frontal_corridor.yaml}
    - {layout_file: scenarios/social_nav/groups.yaml, max_people: 6}
    - {layout_file: scenarios/social_nav/junction_crossing.yaml}
    - {layout_file: scenarios/social_nav/overtaking.yaml}
