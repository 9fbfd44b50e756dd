# A tapered 8 oz paper cup with a drink in it; the taper is four stacked cylinders.
name: cup
description: Tapered 8 oz paper cup (bottom r = 29 mm, top r = 38 mm, h = 92 mm) holding a drink.
why: >
  Small and rotationally symmetric; the paper notes its goal set (about 1 cm) is on the order of the
  belief-grid cell, so it needs precise localisation. The stepped taper makes contact height informative.
mass_kg: 0.25
rotational_symmetry: true
friction: 0.5
pieces:
  - {kind: cylinder, name: band_0, radius_m: 0.029, length_m: 0.023, xyz_m: [0, 0, 0.0115]}
  - {kind: cylinder, name: band_1, radius_m: 0.032, length_m: 0.025, xyz_m: [0, 0, 0.0335]}
  - {kind: cylinder, name: band_2, radius_m: 0.035, length_m: 0.025, xyz_m: [0, 0, 0.0565]}
  - {kind: cylinder, name: band_3, radius_m: 0.038, length_m: 0.025, xyz_m: [0, 0, 0.0795]}
goal_grasp:
  # Side grasp from -x at z = 0.055 (band r = 35 mm), palm 4 mm from the cup.
  xyz_m: [-0.119, 0, 0.055]
  rpy_deg: [0, 90, 0]
  spread_deg: 0
  # Approach along H (1, 0, 1): forward and down from a stand-off 0.15 m back and above, so the transit
  # from the start pose ends clear of the object and the table (with a level stand-off 0.10 m back the
  # open fingers swept into the object or the table during the transit).
  approach: {direction: [1, 0, 1], distance_m: 0.15}
  # On the WAM a short approach entered from above (wam_approach): straight down to 3 cm back and 3 cm up,
  # then along H (1, 0, 1) to the grasp. The floating hand's stand-off (10.6 cm back and up) is out of the
  # arm's reach with the cup 10 cm nearer the base straight ahead (the wrist folds past its limit), though
  # the grasp is not; `wrt-drake reach` counts the goal over 99.9 % of the high prior with it (98.2 % before).
  # (A steep stand-off, 3 cm back and 15 cm up, reached as far, but its palm came down on the top edge of
  # an object 8 mm nearer than assumed; the last 4.2 cm at 45 deg push it as the floating hand's does.)
  wam_approach: {direction: [1, 0, 1], distance_m: 0.0424, rise_m: 0.12}
  tolerance: {x_m: 0.01, y_m: 0.012, theta_deg: 180}
  # W_G: the grasp displacements (object off the pose the goal WRT is instantiated at) that still end
  # inside the tolerance and hold, every corner checked on the floating hand by
  # `wrt-drake calibrate-goal --object cup`; the risk counts this box as success.
  offset_tolerance: {x_m: 0.018, y_m: 0.0138, theta_deg: 180.0, center: {x_m: 0.002, y_m: 0.0015, theta_deg: 0.0}, shape: ellipsoid}
