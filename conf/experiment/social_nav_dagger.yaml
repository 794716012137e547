# @package _global_
# A student that gives way, taught by a privileged teacher: DAgger (algo=imitation) on the labels of
# tasks/social_nav/expert.py, which searches plans (step aside, wait, go) against the sim's own map and
# crowd. Nine worker processes (TorchRL's MultiSyncCollector): two in random rooms, one in each family of
# scenarios/social_nav/, so the student meets frontal passing, crossings, overtaking, a doorway, groups, a
# dense room and fast people beside open rooms. The families draw their cases from the run's seed and the
# workers' env ids, never from the suite's evaluation seed. The student sees what the PPO policies see
# (LiDAR sectors, odometry, goal, the 3 nearest tracked people); only its labels come from the teacher.
# python launch/train.py experiment=social_nav_dagger
defaults:
  - override /env: social_nav
  - override /algo: imitation
  - override /collector: multisync
env:
  num_envs: 8                # per worker: 9 x 8 = 72 simulations
  expert:
    enabled: true
    wall_margin: 0.15        # m: the teacher skims geometry at 5 cm by default; a student copying it
                             # imperfectly hit obstacles in half its episodes, so it is taught a wider berth
algo:
  frames_per_batch: 9216     # 72 envs x 128 steps
  utd_ratio: 0.25            # 2304 gradient steps per batch: labels cost ~70 s a batch, updates ~10 s
  hidden: [512, 512]
  beta_decay: 0.8            # the teacher drives less each batch: the student's own states get labelled
total_frames: 460_800        # 50 batches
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
eval:
  episodes: 100
  interval: 10
  env:
    expert: {enabled: false}   # the student is scored alone; labels would only cost time
