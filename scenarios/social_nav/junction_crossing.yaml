# Crossing at a junction: two 2.5-m corridors cross in an 8 x 8 m space; the robot drives west to east while
# people cross from south to north and north to south at 0.8-1.3 m/s, timed (by where they start) to meet
# the robot near the middle or not.
room: [8.0, 8.0]
walls:                             # the four corners of the crossing
  - [1.25, 1.25, 4.0, 1.25]
  - [1.25, 1.25, 1.25, 4.0]
  - [-1.25, 1.25, -4.0, 1.25]
  - [-1.25, 1.25, -1.25, 4.0]
  - [1.25, -1.25, 4.0, -1.25]
  - [1.25, -1.25, 1.25, -4.0]
  - [-1.25, -1.25, -4.0, -1.25]
  - [-1.25, -1.25, -1.25, -4.0]
start: {x: [-3.7, -3.2], y: [-0.7, 0.7], heading: [-0.3, 0.3]}
goal: {x: [3.2, 3.7], y: [-0.7, 0.7]}
people:
  - {route: [[-0.3, -3.7], [-0.3, 3.7]], speed: [0.8, 1.3], jitter: 0.3, start_along: [0.0, 0.5]}
  - {route: [[0.4, 3.7], [0.4, -3.7]], speed: [0.8, 1.3], jitter: 0.3, start_along: [0.0, 0.5]}
