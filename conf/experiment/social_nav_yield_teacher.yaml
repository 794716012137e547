# @package _global_
# social_nav_yield's PPO guided by the privileged teacher (tasks/social_nav/expert.py) where the policies
# fail most: in the frontal corridor and among people faster than the robot, each state with a person
# within 3 m is labelled with the teacher's action, and algo.bc_coeff pulls the policy's deterministic
# action towards that label beside the PPO loss (algos/ppo.py). The teacher reads the sim's own crowd,
# so it only teaches: the policy still acts on what it senses. The other workers carry unlabelled (NaN)
# states and cost nothing extra.
# python launch/train.py experiment=social_nav_yield_teacher init_from=<a social_nav_yield run>
defaults:
  - social_nav_yield
env:
  expert:
    enabled: true
    label: never
algo:
  bc_coeff: 1.0
collector:
  worker_env:                # social_nav_yield's workers, restated: a Hydra list is replaced, never merged
    - {}
    - {layout_file: scenarios/social_nav/frontal_corridor.yaml, expert: {label: near_people}}
    - {layout_file: scenarios/social_nav/frontal_corridor.yaml, expert: {label: near_people}}
    - {layout_file: scenarios/social_nav/fast_people.yaml, expert: {label: near_people}}
    - {layout_file: scenarios/social_nav/doorway.yaml}
    - {layout_file: scenarios/social_nav/dense_room.yaml, max_people: 10}
    - {layout_file: scenarios/social_nav/groups.yaml, max_people: 6}
    - {layout_file: scenarios/social_nav/junction_crossing.yaml}
    - {layout_file: scenarios/social_nav/overtaking.yaml}
