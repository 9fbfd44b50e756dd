name: cooler
description: >
  Small picnic cooler (350 x 230 x 250 mm body, 360 x 240 mm lid) with its bail handle locked upright:
  a 24 mm bar 75 mm above the lid on two posts.
why: >
  Large box whose body is far too wide for the hand; only the thin handle bar is graspable, so a small
  feature on a big object has to be localised.
mass_kg: 2.2
friction: 0.6
pieces:
  # The body as four quarters overlapping by 1 mm (their union is exactly the 350 x 230 x 250 mm box): with point
  # contact each piece meets the table at its own point, so it rests on four points instead of pivoting
  # and creeping on the single contact point a box-on-table pair gets.
  - {kind: box, name: body_0, size_m: [0.1755, 0.1155, 0.25], xyz_m: [-0.08725, -0.05725, 0.125]}
  - {kind: box, name: body_1, size_m: [0.1755, 0.1155, 0.25], xyz_m: [0.08725, -0.05725, 0.125]}
  - {kind: box, name: body_2, size_m: [0.1755, 0.1155, 0.25], xyz_m: [-0.08725, 0.05725, 0.125]}
  - {kind: box, name: body_3, size_m: [0.1755, 0.1155, 0.25], xyz_m: [0.08725, 0.05725, 0.125]}
  - {kind: cylinder, name: bar, radius_m: 0.012, length_m: 0.20, xyz_m: [0, 0, 0.37], rpy_deg: [0, 90, 0]}
  - {kind: box, name: lid, size_m: [0.36, 0.24, 0.035], xyz_m: [0, 0, 0.2655]}
  - {kind: box, name: post_left, size_m: [0.02, 0.03, 0.09], xyz_m: [-0.09, 0, 0.325]}
  - {kind: box, name: post_right, size_m: [0.02, 0.03, 0.09], xyz_m: [0.09, 0, 0.325]}
goal_grasp:
  # Top grasp on the bar: H z = -z_O, H y = -y_O, H x = +x_O (the start pose's orientation, so the transit only translates) (across the bar), palm 8 mm above the bar; the
  # fingertips sweep down past the bar (clearing the lid) and hook under it. (With the palm 25 mm above
  # the bar it sat loose between the fingers and a bar 6 mm off in y ended up to 26 mm off in the hand;
  # with the palm on the bar the fingertips met the lid.)
  xyz_m: [0, 0, 0.470]
  rpy_deg: [180, 0, 0]
  spread_deg: 0
  # Approach along H (1, 0, 1): forward and down from a stand-off 0.15 m back and above, so the transit
  # from the start pose ends clear of the object and the table (with a level stand-off 0.10 m back the
  # open fingers swept into the object or the table during the transit).
  approach: {direction: [1, 0, 1], distance_m: 0.15}
  tolerance: {x_m: 0.035, y_m: 0.012, theta_deg: 10}
  # On the WAM the palm stops 3 mm higher (0.473 m). At 0.470 the fingertips' lowest point, reached at an
  # inner angle of 1.06 rad, passes 0.07 mm inside the lid's top (66 mm either side of the bar): the gantry,
  # within 0.1 mm of the pose, closes past it; the WAM's hand, 2 mm below the pose when the fingers begin to
  # close (its joints overshoot the end of the approach and settle over 0.3 s), stopped two or three
  # fingertips on the lid, and the hand lifted without the cooler. 3 mm back, all three fingers close round the bar.
  wam_backoff_m: 0.003
  # W_G: the grasp displacements (object off the pose the goal WRT is instantiated at) that still end
  # inside the tolerance and hold, every corner checked on the floating hand by
  # `wrt-drake calibrate-goal --object cooler`; the risk counts this box as success.
  offset_tolerance: {x_m: 0.0358, y_m: 0.0071, theta_deg: 12.8, center: {x_m: 0.0, y_m: -0.0008, theta_deg: 0.0}, shape: diamond}
