# People faster than the robot: 3-5 people walking between random waypoints at 1.0-1.5 m/s (4-6 times the
# robot's top speed) in a 7 x 6 m room with two obstacles; random start and goal.
room: [7.0, 6.0]
obstacles:
  - {shape: cylinder, radius: 0.25, pos: [1.5, 1.2]}
  - {shape: box, size: [0.4, 0.2], pos: [-1.5, -1.0], yaw: 0.3}
random_people: {count: [3, 5], speed: [1.0, 1.5]}
