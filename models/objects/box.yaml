name: box
description: Long cardboard box (300 x 60 x 80 mm, long along x) lying on a long face, e.g. crackers.
why: >
  Long along its x axis and grasped from above in the middle: the goal grasp only touches the long
  sides, so it says nothing about the displacement along the long axis, which still matters for a
  centred grasp -- information WRTs must probe the ends (the paper's case for RRG-Info over RRG-Goal).
mass_kg: 0.45
friction: 0.5
pieces:
  - {kind: box, name: box, size_m: [0.30, 0.06, 0.08], xyz_m: [0, 0, 0.04]}
goal_grasp:
  # Top grasp at the middle: H z = -z_O, H y = +y_O (squeeze across the 60 mm width). The palm is 40 mm
  # above the top face: closing fingertips sweep ~0.11 m below the palm before turning in, so any lower
  # and they strike the table; from here they pinch the long sides low down.
  xyz_m: [0, 0, 0.20]
  rpy_deg: [0, 180, 0]
  spread_deg: 0
  tolerance: {x_m: 0.02, y_m: 0.025, theta_deg: 8}
