# An office corner for social_nav: two rooms joined by a doorway, desks, two people on fixed routes.
# python launch/train.py env=social_nav env.layout_file=scenarios/rooms/office.yaml
# python launch/evaluate.py run=<run dir> 'env_overrides={layout_file: scenarios/rooms/office.yaml}'
room: [7.0, 5.0]                   # inner width (x) and depth (y), m
walls:                             # interior walls: x0, y0, x1, y1 (m); a 1.2-m doorway at y in [0.3, 1.5]
  - [0.0, -2.5, 0.0, 0.3]
  - [0.0, 1.5, 0.0, 2.5]
obstacles:                         # desks (half extents) and a pillar
  - {shape: box, size: [0.6, 0.3], pos: [-2.2, -1.2], yaw: 0.0}
  - {shape: box, size: [0.6, 0.3], pos: [-2.2, 1.4], yaw: 0.0}
  - {shape: box, size: [0.3, 0.6], pos: [2.4, -1.0], yaw: 0.3}
  - {shape: cylinder, radius: 0.2, pos: [1.5, 1.2]}
start: [-2.8, 0.1, 0.0]            # x, y, heading (rad); leave out for a random start
goal: [2.8, 1.6]                   # leave out for a random goal
people:
  - {route: [[-1.0, 0.9], [1.2, 0.9], [2.5, -2.0]], speed: 0.7}
  - {route: [[3.0, 0.3], [-3.0, -0.4]], speed: 0.5}
