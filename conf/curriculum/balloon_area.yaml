# A drone2d curriculum: balloons start close to the drone and spread to the paper's area.
# python launch/train.py env=drone2d algo=sac curriculum=balloon_area
name: balloon_area
window: 200                  # N: episodes per window of the stability test
regress_below: null
stages:
  - {balloon_half_extent: 2.0}   # m (the paper's area is +-6.81 m around the start)
  - {balloon_half_extent: 4.0}
  - {balloon_half_extent: 6.81}
gates:                       # returns per 20-s episode; the budget keeps a stage from stalling
  - {eps: 50.0, delta: 400.0, max_frames: 300_000}
  - {eps: 50.0, delta: 400.0, max_frames: 300_000}
