name: brita_pitcher
description: >
  Water-filter pitcher, partly full: 150 x 105 x 260 mm body with a spout, and a 25 x 30 mm handle
  grip 45 mm behind the body on the -x side, joined by two bridges.
why: >
  The goal grasp is by the handle, a thin feature off the body's centre: the hand has to thread its
  fingers into the 45 mm gap between handle and body, so both position and orientation matter.
mass_kg: 1.1
friction: 0.6
pieces:
  # The body as four quarters overlapping by 1 mm (their union is exactly the 150 x 105 x 260 mm box): with point
  # contact each piece meets the table at its own point, so it rests on four points instead of pivoting
  # and creeping on the single contact point a box-on-table pair gets.
  - {kind: box, name: body_0, size_m: [0.0755, 0.053, 0.26], xyz_m: [-0.03725, -0.026, 0.13]}
  - {kind: box, name: body_1, size_m: [0.0755, 0.053, 0.26], xyz_m: [0.03725, -0.026, 0.13]}
  - {kind: box, name: body_2, size_m: [0.0755, 0.053, 0.26], xyz_m: [-0.03725, 0.026, 0.13]}
  - {kind: box, name: body_3, size_m: [0.0755, 0.053, 0.26], xyz_m: [0.03725, 0.026, 0.13]}
  - {kind: box, name: spout, size_m: [0.03, 0.06, 0.02], xyz_m: [0.085, 0, 0.245]}
  - {kind: box, name: handle_grip, size_m: [0.025, 0.03, 0.17], xyz_m: [-0.1325, 0, 0.16]}
  - {kind: box, name: handle_top, size_m: [0.058, 0.03, 0.025], xyz_m: [-0.101, 0, 0.2325]}
  - {kind: box, name: handle_bottom, size_m: [0.058, 0.03, 0.02], xyz_m: [-0.101, 0, 0.085]}
goal_grasp:
  # Wrap grasp of the handle grip from behind (-x): H z = +x_O, H y = -y_O, H x = +z_O. The palm lies 3 mm
  # off the back of the grip at z = 0.158 (the fingers span z = 0.12..0.195, clear of both bridges); the
  # fingers pass either side of the 30 mm grip and curl round it into the 45 mm gap to the body.
  xyz_m: [-0.228, 0, 0.158]
  rpy_deg: [0, -90, 180]
  spread_deg: 0
  approach: {direction: [0, 0, 1], distance_m: 0.10}
  tolerance: {x_m: 0.01, y_m: 0.012, theta_deg: 10}
