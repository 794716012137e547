# Groups walking side by side: an 8 x 5 m hall; a group of 2-3 walks towards the robot and another group
# of 2-3 crosses its way (0.6-1.1 m/s); passing between group members cuts through the group.
room: [8.0, 5.0]
obstacles:
  - {shape: cylinder, radius: 0.25, pos: [0.0, 1.6]}
start: {x: [-3.6, -3.0], y: [-1.5, 1.0], heading: [-0.4, 0.4]}
goal: {x: [3.0, 3.6], y: [-1.5, 1.0]}
people:
  - {route: [[3.6, -0.3], [-3.6, -0.3]], speed: [0.6, 1.0], jitter: 0.3, start_along: [0.0, 0.4], group: [2, 3]}
  - {route: [[-1.0, 2.2], [1.0, -2.2]], speed: [0.7, 1.1], jitter: 0.3, start_along: [0.0, 0.3], group: [2, 3]}
