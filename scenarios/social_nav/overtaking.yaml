# Overtaking a slower person: a 10 x 2.5 m corridor; one person ahead of the robot walks the same way at
# 0.08-0.18 m/s (slower than the robot's 0.26 m/s: someone pushing a cart), another comes the other way.
room: [10.0, 2.5]
start: {x: [-4.6, -4.2], y: [-0.5, 0.5], heading: [-0.3, 0.3]}
goal: {x: [4.2, 4.6], y: [-0.5, 0.5]}
people:
  - {route: [[-3.2, 0.0], [4.6, 0.0]], speed: [0.08, 0.18], jitter: 0.3, start_along: [0.0, 0.15]}
  - {route: [[4.6, 0.6], [-4.6, 0.6]], speed: [0.6, 1.0], jitter: 0.3, start_along: [0.0, 0.3]}
