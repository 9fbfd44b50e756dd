name: tea_box
description: Cardboard box of 20 tea bags standing on its end (75 x 65 x 125 mm).
why: >
  A small light box: flat faces give crisp contact normals, but the goal region is only about a
  centimetre, on the order of the belief-grid cell (the paper's hardest small object).
mass_kg: 0.10
friction: 0.5
pieces:
  - {kind: box, name: box, size_m: [0.075, 0.065, 0.125], xyz_m: [0, 0, 0.0625]}
goal_grasp:
  # Side grasp from -x on the 65 x 125 mm face; fingers squeeze the 65 mm width along y_O.
  xyz_m: [-0.1215, 0, 0.065]
  rpy_deg: [0, 90, 0]
  spread_deg: 0
  tolerance: {x_m: 0.012, y_m: 0.01, theta_deg: 8}
