# The paper's four-stage social_nav curriculum (docs/papers/social_nav.md).
# python launch/train.py env=social_nav algo=ppo curriculum=four_stage
# Stages are env parameters, applied at each simulation's next reset; the env config is the
# final scene (3 people, all terms), which is also what evaluation always uses.
name: four_stage
window: 100                  # N: episodes per window of the stability test
regress_below: null          # step back a stage when success over the window falls below this (off)
stages:
  - {num_people: 0, reward_terms: {safety: true, efficiency: true, social: false}}  # 1: obstacles only
  - {num_people: 1, reward_terms: {safety: true, efficiency: true, social: false}}  # 2: + 1 person
  - {num_people: 1, reward_terms: {safety: true, efficiency: true, social: true}}   # 3: + social term
  - {num_people: 3, reward_terms: {safety: true, efficiency: true, social: true}}   # 4: 3 people
gates:                       # leaving stage i: the paper's stability test (eps_i, delta_i), plus
  # a success floor (arena-rosnav advances at 85%) and a frame budget so a stage cannot stall
  - {eps: 3.0, delta: 20.0, success: 0.85, max_frames: 500_000}
  - {eps: 3.0, delta: 20.0, success: 0.85, max_frames: 500_000}
  - {eps: 3.0, delta: 20.0, success: 0.85, max_frames: 500_000}
