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
  - {kind: box, name: body, size_m: [0.15, 0.105, 0.26], xyz_m: [0, 0, 0.13]}
  - {kind: box, name: spout, size_m: [0.03, 0.06, 0.02], xyz_m: [0.085, 0, 0.245]}
  - {kind: box, name: handle_grip, size_m: [0.025, 0.03, 0.17], xyz_m: [-0.1325, 0, 0.16]}
  - {kind: box, name: handle_top, size_m: [0.058, 0.03, 0.025], xyz_m: [-0.101, 0, 0.2325]}
  - {kind: box, name: handle_bottom, size_m: [0.058, 0.03, 0.02], xyz_m: [-0.101, 0, 0.085]}
goal_grasp:
  # Hook grasp of the grip from behind (-x): H z = +x_O, H y = +y_O. The palm is 55 mm behind the grip
  # so the fingers (z = 0.133..0.183) pass either side of it and their tips curl into the 45 mm gap,
  # hooking the grip from the inside; with the palm closer the tips would land on the body instead.
  xyz_m: [-0.280, 0, 0.158]
  rpy_deg: [0, 90, 0]
  spread_deg: 0
  tolerance: {x_m: 0.01, y_m: 0.012, theta_deg: 10}
