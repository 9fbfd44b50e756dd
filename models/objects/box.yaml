name: box
description: Long cardboard box (300 x 60 x 80 mm, long along x) lying on a long face, e.g. crackers.
why: >
  Long along its x axis and grasped from above in the middle: the goal grasp only touches the long
  sides, so it says nothing about the displacement along the long axis, which still matters for a
  centred grasp -- information WRTs must probe the ends (the paper's case for RRG-Info over RRG-Goal).
mass_kg: 0.45
friction: 0.5
# The box is modelled as four quarters (they overlap by 1 mm, so their union is exactly the 300 x 60 x 80 mm
# box): with point contact each piece touches the table at its own point, so the box rests on four points
# instead of pivoting and creeping in yaw on the single contact point a box-on-table pair gets.
pieces:
  - {kind: box, name: quarter_0, size_m: [0.1505, 0.0305, 0.08], xyz_m: [-0.07475, -0.01475, 0.04]}
  - {kind: box, name: quarter_1, size_m: [0.1505, 0.0305, 0.08], xyz_m: [0.07475, -0.01475, 0.04]}
  - {kind: box, name: quarter_2, size_m: [0.1505, 0.0305, 0.08], xyz_m: [-0.07475, 0.01475, 0.04]}
  - {kind: box, name: quarter_3, size_m: [0.1505, 0.0305, 0.08], xyz_m: [0.07475, 0.01475, 0.04]}
goal_grasp:
  # Top grasp at the middle: H z = -z_O, H y = -y_O, H x = +x_O (squeeze across the 60 mm
  # width; the start pose's orientation, so the transit only translates). The palm is
  # 40 mm above the top face: closing fingertips sweep ~0.11 m below the palm before turning in, so any
  # lower and they strike the table; from here they pinch the long sides low down.
  xyz_m: [0, 0, 0.20]
  rpy_deg: [180, 0, 0]
  spread_deg: 0
  # Approach along H (1, 0, 1): forward and down from a stand-off 0.15 m back and above, so the transit
  # from the start pose ends clear of the object and the table (with a level stand-off 0.10 m back the
  # open fingers swept into the object or the table during the transit).
  approach: {direction: [1, 0, 1], distance_m: 0.15}
  tolerance: {x_m: 0.02, y_m: 0.025, theta_deg: 8}
  # W_G: the grasp displacements (object off the pose the goal WRT is instantiated at) that still end
  # inside the tolerance and hold, every corner checked on the floating hand by
  # `wrt-drake calibrate-goal --object box`; the risk counts this box as success.
  offset_tolerance: {x_m: 0.0164, y_m: 0.0262, theta_deg: 8.2, center: {x_m: 0.0, y_m: -0.0058, theta_deg: 0.0}, shape: diamond}
