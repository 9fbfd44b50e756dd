name: tea_box
description: Cardboard box of 20 tea bags standing on its end (75 x 65 x 125 mm).
why: >
  A small light box: flat faces give crisp contact normals, but the goal region is only about a
  centimetre, on the order of the belief-grid cell (the paper's hardest small object).
mass_kg: 0.10
friction: 0.5
pieces:
  # The box as four quarters overlapping by 1 mm (their union is exactly the 75 x 65 x 125 mm box): with point
  # contact each piece meets the table at its own point, so it rests on four points instead of pivoting
  # and creeping on the single contact point a box-on-table pair gets.
  - {kind: box, name: box_0, size_m: [0.038, 0.033, 0.125], xyz_m: [-0.0185, -0.016, 0.0625]}
  - {kind: box, name: box_1, size_m: [0.038, 0.033, 0.125], xyz_m: [0.0185, -0.016, 0.0625]}
  - {kind: box, name: box_2, size_m: [0.038, 0.033, 0.125], xyz_m: [-0.0185, 0.016, 0.0625]}
  - {kind: box, name: box_3, size_m: [0.038, 0.033, 0.125], xyz_m: [0.0185, 0.016, 0.0625]}
goal_grasp:
  # Side grasp from -x on the 65 x 125 mm face; fingers squeeze the 65 mm width along y_O. The palm is
  # 0.2 mm off the face: the fingertips wrap the far corners and the squeeze pulls the box ~1 cm into the
  # (soft point-contact) palm, so with the palm further off the grasp ends outside the x tolerance.
  xyz_m: [-0.1177, 0, 0.065]
  rpy_deg: [0, 90, 0]
  spread_deg: 0
  # Approach along H (1, 0, 1): forward and down from a stand-off 0.15 m back and above, so the transit
  # from the start pose ends clear of the object and the table (with a level stand-off 0.10 m back the
  # open fingers swept into the object or the table during the transit).
  approach: {direction: [1, 0, 1], distance_m: 0.15}
  # On the WAM a short approach entered from above (wam_approach): straight down to 3 cm back and 3 cm up,
  # then along H (1, 0, 1) to the grasp. The floating hand's stand-off (10.6 cm back and up) is out of the
  # arm's reach with the box 10 cm nearer the base straight ahead (the wrist folds past its limit), though
  # the grasp is not; `wrt-drake reach` counts the goal over 99.5 % of the high prior with it (98.2 % before).
  # (A steep stand-off, 3 cm back and 15 cm up, reached as far, but its palm came down on the top edge of
  # an object 8 mm nearer than assumed; the last 4.2 cm at 45 deg push it as the floating hand's does.)
  wam_approach: {direction: [1, 0, 1], distance_m: 0.0424, rise_m: 0.12}
  # x is the depth along the approach: with the box 10-12 mm farther than assumed the fingertips pull it
  # onto the palm (it still ends near dx = 0) but the squeeze is spent and the WAM dropped it, so x is
  # 8 mm (held to +9 mm with both robots).
  tolerance: {x_m: 0.008, y_m: 0.01, theta_deg: 8}
  # W_G: the grasp displacements (object off the pose the goal WRT is instantiated at) that still end
  # inside the tolerance and hold, every corner checked on the floating hand by
  # `wrt-drake calibrate-goal --object tea_box`; the risk counts this box as success.
  offset_tolerance: {x_m: 0.0115, y_m: 0.0059, theta_deg: 10.2, center: {x_m: 0.0016, y_m: 0.0008, theta_deg: 0.0}, shape: diamond}
