# A 12 oz (355 ml) soda can, full.
name: can
description: Full 355 ml aluminium soda can standing upright (r = 33 mm, h = 122 mm).
why: >
  The paper's easiest object: rotationally symmetric, and the hand only has to envelop it, so its goal
  region is large and orientation is irrelevant.
mass_kg: 0.37
rotational_symmetry: true
friction: 0.6
pieces:
  - {kind: cylinder, name: body, radius_m: 0.033, length_m: 0.122, xyz_m: [0, 0, 0.061]}
goal_grasp:
  # Side grasp from -x: H z = +x_O (toward the can), H y = +y_O, H x = -z_O. The palm touches the can
  # (palm surface at x = -0.033), fingers wrap it at mid height (F1 at z=0.09, F3 at 0.065, F2 at 0.04).
  # With the palm 5 mm off, the fingertips met the can behind its axis and the squeeze (a fixed angle past
  # first contact) was used up pulling the can into the palm, so a can 4 mm farther than assumed slipped
  # out when lifted; against the palm the squeeze grips it.
  xyz_m: [-0.113, 0, 0.065]
  rpy_deg: [0, 90, 0]
  spread_deg: 0
  # Approach along H (1, 0, 1): forward and down from a stand-off 0.15 m back and above, so the transit
  # from the start pose ends clear of the object and the table (with a level stand-off 0.10 m back the
  # open fingers swept into the object or the table during the transit).
  approach: {direction: [1, 0, 1], distance_m: 0.15}
  # On the WAM a short approach entered from above (wam_approach): straight down to 3 cm back and 3 cm up,
  # then along H (1, 0, 1) to the grasp. The floating hand's stand-off (10.6 cm back and up) is out of the
  # arm's reach with the can 10 cm nearer the base straight ahead (the wrist folds past its limit), though
  # the grasp is not; `wrt-drake reach` counts the goal over 99.5 % of the high prior with it (98.2 % before).
  # (A steep stand-off, 3 cm back and 15 cm up, reached as far, but its palm came down on the top edge of
  # an object 8 mm nearer than assumed; the last 4.2 cm at 45 deg push it as the floating hand's does.)
  wam_approach: {direction: [1, 0, 1], distance_m: 0.0424, rise_m: 0.12}
  # Verified (floating hand and WAM): offsets of +-0.8 and +-1.0 half-width in x or y are lifted whenever
  # they end in the region. x is the depth along the approach: with the can more than ~7 mm farther than
  # assumed the fingers pull it onto the palm (so it still ends near dx = 0) but the squeeze is spent and
  # it drops, so x stays at 6 mm; across (y) it holds to +-22 mm.
  tolerance: {x_m: 0.006, y_m: 0.02, theta_deg: 180}
  # W_G: the grasp displacements (object off the pose the goal WRT is instantiated at) that still end
  # inside the tolerance and hold, every corner checked on the floating hand by
  # `wrt-drake calibrate-goal --object can`; the risk counts this box as success.
  offset_tolerance: {x_m: 0.0098, y_m: 0.0184, theta_deg: 180.0, center: {x_m: 0.0022, y_m: 0.002, theta_deg: 0.0}, shape: ellipsoid}
