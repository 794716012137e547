# Frontal passing in a corridor: a 10 x 3 m corridor with two pillars; people walk towards the robot at
# 1.0-1.4 m/s (one of them sometimes with a companion beside), starting anywhere on the first 60% of their
# way. Seeded family: the robot's start and goal, each person's speed, waypoints (+-0.4 m), starting point
# and group size are drawn per episode.
room: [10.0, 3.0]
obstacles:
  - {shape: cylinder, radius: 0.2, pos: [-1.5, 0.8]}
  - {shape: cylinder, radius: 0.2, pos: [1.5, -0.8]}
start: {x: [-4.6, -4.0], y: [-0.8, 0.8], heading: [-0.4, 0.4]}
goal: {x: [4.0, 4.6], y: [-0.8, 0.8]}
people:
  - {route: [[4.6, 0.2], [-4.6, 0.2]], speed: [1.0, 1.4], jitter: 0.4, start_along: [0.0, 0.6], group: [1, 2]}
  - {route: [[4.6, -0.6], [-4.6, -0.6]], speed: [1.0, 1.4], jitter: 0.3, start_along: [0.2, 0.8]}
