# A doorway: two 4 x 5 m rooms joined by a 1.0-m door; people come through it the other way (0.6-1.1 m/s),
# one of them sometimes with a companion, so the robot must wait or time its passage.
room: [8.0, 5.0]
walls:
  - [0.0, -2.5, 0.0, -0.5]
  - [0.0, 0.5, 0.0, 2.5]
start: {x: [-3.4, -2.4], y: [-1.8, 1.8], heading: [-0.5, 0.5]}
goal: {x: [2.4, 3.4], y: [-1.8, 1.8]}
people:
  - {route: [[3.0, 1.2], [0.0, 0.0], [-3.0, -1.2]], speed: [0.6, 1.1], jitter: 0.3, start_along: [0.0, 0.7], group: [1, 2]}
  - {route: [[3.2, -1.5], [0.0, 0.0], [-3.2, 1.5]], speed: [0.6, 1.1], jitter: 0.3, start_along: [0.0, 0.5]}
