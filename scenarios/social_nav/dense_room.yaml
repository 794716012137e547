# A dense room: 8-10 people walking between random waypoints (0.3-0.8 m/s) in a 6 x 6 m room with two
# pillars; the robot's start and goal are random.
room: [6.0, 6.0]
obstacles:
  - {shape: cylinder, radius: 0.2, pos: [-1.2, 1.0]}
  - {shape: box, size: [0.3, 0.2], pos: [1.3, -1.1], yaw: 0.5}
random_people: {count: [8, 10], speed: [0.3, 0.8]}
