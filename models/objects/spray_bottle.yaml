name: spray_bottle
description: >
  500 ml trigger spray bottle: stadium-section body 100 x 55 x 170 mm (wide along x, the way its
  nozzle points, as on real trigger bottles), neck, and a trigger head whose nozzle points along +x
  (243 mm tall overall).
why: >
  Tall and top-heavy with a non-convex head: the body is symmetric under a half turn but the head and
  trigger are not, so the hand must tell front from back; its rounded ends give curved contacts unlike
  the boxes.
mass_kg: 0.6
friction: 0.5
pieces:
  - {kind: box, name: body_core, size_m: [0.045, 0.055, 0.17], xyz_m: [0, 0, 0.085]}
  - {kind: cylinder, name: body_back, radius_m: 0.0275, length_m: 0.17, xyz_m: [-0.0225, 0, 0.085]}
  - {kind: cylinder, name: body_front, radius_m: 0.0275, length_m: 0.17, xyz_m: [0.0225, 0, 0.085]}
  - {kind: cylinder, name: neck, radius_m: 0.016, length_m: 0.032, xyz_m: [0, 0, 0.184]}
  - {kind: box, name: head, size_m: [0.075, 0.04, 0.045], xyz_m: [0.015, 0, 0.2205]}
  - {kind: cylinder, name: nozzle, radius_m: 0.008, length_m: 0.02, xyz_m: [0.06, 0, 0.23], rpy_deg: [0, 90, 0]}
  # Hangs from the head in front of the neck, 2 mm above the body's front shoulder.
  - {kind: box, name: trigger, size_m: [0.012, 0.02, 0.028], xyz_m: [0.04, 0, 0.186]}
goal_grasp:
  # Power grasp of the body from -x (the back, opposite the nozzle, facing the robot), as a hand holds a
  # spray bottle: H z = +x_O, H y = +y_O, H x = -z_O; palm 3 mm off the rounded back end at z = 0.10 (near
  # the centre of mass), the fingers closing across the 55 mm flats (F3 on +y_O, F1/F2 on -y_O) until the
  # fingertips hook round the rounded front end and pull the bottle toward the palm. (Across the 100 mm
  # width the inner links met the body while still leaning outward, so their push drove the bottle out
  # of the hand and the floating hand dropped it.)
  xyz_m: [-0.133, 0, 0.10]
  rpy_deg: [0, 90, 0]
  spread_deg: 0
  # Approach along H (1, 0, 1): forward and down from a stand-off 0.15 m back and above, so the transit
  # from the start pose ends clear of the object and the table (with a level stand-off 0.10 m back the
  # open fingers swept into the object or the table during the transit).
  approach: {direction: [1, 0, 1], distance_m: 0.15}
  # On the WAM a short approach entered from high above (wam_approach): straight down to 3 cm back and 3 cm
  # up, then along H (1, 0, 1) to the grasp; the descent starts 0.18 m above the grasp, over the head's
  # height, so the transit ends clear of the bottle. `wrt-drake reach` counts the goal over 98.8 % of the
  # high prior with it (98.2 % before; executable 98.3 %, 97.6 % before); the cell 10 cm nearer the base
  # and toward it in y (1.1 %) has no hand pose behind the grasp 5 cm clear of the bottle within reach.
  wam_approach: {direction: [1, 0, 1], distance_m: 0.0424, rise_m: 0.15}
  tolerance: {x_m: 0.012, y_m: 0.02, theta_deg: 12}
  # W_G: the grasp displacements (object off the pose the goal WRT is instantiated at) that still end
  # inside the tolerance and hold, every corner checked on the floating hand by
  # `wrt-drake calibrate-goal --object spray_bottle`; the risk counts this box as success.
  offset_tolerance: {x_m: 0.0169, y_m: 0.0131, theta_deg: 7.9, center: {x_m: 0.0071, y_m: 0.0, theta_deg: 0.0}, shape: diamond}
