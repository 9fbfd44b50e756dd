name: giant_tea_cup
description: >
  Oversized ceramic tea cup (body r = 65 mm, 110 mm tall on a r = 45 mm foot) with a thin ring handle
  (10 mm thick ring, 30 mm centre-line radius) on its +x side.
why: >
  Rotationally symmetric except for a thin handle: the handle is the only orientation cue and is thin
  enough (modelled as eight 5 mm capsules, so its thinness is real) to defeat a coarse collision-depth
  computation, as in the paper's failure case.
mass_kg: 0.6
friction: 0.6
pieces:
  - {kind: cylinder, name: foot, radius_m: 0.045, length_m: 0.014, xyz_m: [0, 0, 0.007]}
  - {kind: cylinder, name: body, radius_m: 0.065, length_m: 0.098, xyz_m: [0, 0, 0.061]}
  # Ring handle in the x-z plane, centre (0.091, 0, 0.064), centre-line radius 0.030: eight chords.
  - {kind: capsule, name: handle_0, radius_m: 0.005, length_m: 0.0230, xyz_m: [0.1166, 0.0, 0.0746], rpy_deg: [0, -22.5, 0]}
  - {kind: capsule, name: handle_1, radius_m: 0.005, length_m: 0.0230, xyz_m: [0.1016, 0.0, 0.0896], rpy_deg: [0, -67.5, 0]}
  - {kind: capsule, name: handle_2, radius_m: 0.005, length_m: 0.0230, xyz_m: [0.0804, 0.0, 0.0896], rpy_deg: [0, -112.5, 0]}
  - {kind: capsule, name: handle_3, radius_m: 0.005, length_m: 0.0230, xyz_m: [0.0654, 0.0, 0.0746], rpy_deg: [0, -157.5, 0]}
  - {kind: capsule, name: handle_4, radius_m: 0.005, length_m: 0.0230, xyz_m: [0.0654, 0.0, 0.0534], rpy_deg: [0, 157.5, 0]}
  - {kind: capsule, name: handle_5, radius_m: 0.005, length_m: 0.0230, xyz_m: [0.0804, 0.0, 0.0384], rpy_deg: [0, 112.5, 0]}
  - {kind: capsule, name: handle_6, radius_m: 0.005, length_m: 0.0230, xyz_m: [0.1016, 0.0, 0.0384], rpy_deg: [0, 67.5, 0]}
  - {kind: capsule, name: handle_7, radius_m: 0.005, length_m: 0.0230, xyz_m: [0.1166, 0.0, 0.0534], rpy_deg: [0, 22.5, 0]}
goal_grasp:
  # Side grasp of the body from -x (opposite the handle), palm 5 mm from the body; the fingertips end
  # on the handle side, so a large orientation error puts the handle under a finger.
  xyz_m: [-0.150, 0, 0.065]
  rpy_deg: [0, 90, 0]
  spread_deg: 0
  # Approach along H (1, 0, 1): forward and down from a stand-off 0.15 m back and above, so the transit
  # from the start pose ends clear of the object and the table (with a level stand-off 0.10 m back the
  # open fingers swept into the object or the table during the transit).
  approach: {direction: [1, 0, 1], distance_m: 0.15}
  # On the WAM a short approach entered from above (wam_approach): straight down to 4.2 cm back and 4.2 cm
  # up, then along H (1, 0, 1) to the grasp. The floating hand's stand-off (10.6 cm back and up) is out of
  # the arm's reach with the cup 10 cm nearer the base or turned +36 deg there; the can's 3 cm (from 12 cm
  # up) lost the far cell turned -72 deg; `wrt-drake reach` counts the goal over 98.8 % of the high prior
  # with this one (97.8 % before). The rest is the cell 10 cm nearer the base and 10 cm toward it in y
  # (1.1 %): there the arm reaches no hand pose behind the grasp farther than 4 cm back, and none 5 cm
  # clear of the cup, where a transit must end.
  wam_approach: {direction: [1, 0, 1], distance_m: 0.06, rise_m: 0.10}
  tolerance: {x_m: 0.015, y_m: 0.02, theta_deg: 30}
  # W_G: the grasp displacements (object off the pose the goal WRT is instantiated at) that still end
  # inside the tolerance and hold, every corner checked on the floating hand by
  # `wrt-drake calibrate-goal --object giant_tea_cup`; the risk counts this box as success.
  offset_tolerance: {x_m: 0.0169, y_m: 0.0184, theta_deg: 24.6, center: {x_m: 0.0089, y_m: 0.002, theta_deg: 0.0}, shape: diamond}
