name: power_drill
description: >
  Cordless drill standing on its battery pack (115 x 80 x 75 mm): a r = 21 mm grip 110 mm long up to a
  r = 32 mm motor body along +x with a chuck, and a trigger on the front of the grip just under the body.
why: >
  The paper's showcase: the goal grasp wraps a near-cylindrical handle, which tells little about the
  orientation needed to put a finger on the trigger, so information WRTs on the body/battery are needed.
mass_kg: 1.4
friction: 0.7
pieces:
  # The battery as four quarters overlapping by 1 mm (their union is exactly the 115 x 80 x 75 mm box): with point
  # contact each piece meets the table at its own point, so it rests on four points instead of pivoting
  # and creeping on the single contact point a box-on-table pair gets.
  - {kind: box, name: battery_0, size_m: [0.058, 0.0405, 0.075], xyz_m: [-0.0185, -0.01975, 0.0375]}
  - {kind: box, name: battery_1, size_m: [0.058, 0.0405, 0.075], xyz_m: [0.0385, -0.01975, 0.0375]}
  - {kind: box, name: battery_2, size_m: [0.058, 0.0405, 0.075], xyz_m: [-0.0185, 0.01975, 0.0375]}
  - {kind: box, name: battery_3, size_m: [0.058, 0.0405, 0.075], xyz_m: [0.0385, 0.01975, 0.0375]}
  - {kind: cylinder, name: grip, radius_m: 0.021, length_m: 0.125, xyz_m: [0, 0, 0.1325]}
  - {kind: cylinder, name: motor, radius_m: 0.032, length_m: 0.19, xyz_m: [0.035, 0, 0.215], rpy_deg: [0, 90, 0]}
  - {kind: cylinder, name: chuck, radius_m: 0.021, length_m: 0.052, xyz_m: [0.155, 0, 0.215], rpy_deg: [0, 90, 0]}
  - {kind: box, name: trigger, size_m: [0.016, 0.012, 0.031], xyz_m: [0.026, 0, 0.1705]}
goal_grasp:
  # Power grasp of the grip from behind (-x, the side facing the robot): H z = +x_O, H y = +y_O, H x = -z_O.
  # The palm (centre at z = 0.136) lies 3 mm off the back of the grip, between the battery (top at 0.075;
  # the palm disc reaches down to 0.0915) and the motor (underside at 0.183; the palm's upper rim is 2.5 mm
  # below it, so the motor rests on the hand if the drill slips). The fingers wrap round the grip to its
  # front: F3 (z = 0.136) on the +y_O side, F1 (z = 0.161) and F2 (z = 0.111) on the -y_O side, so F1's
  # fingertip lies on the trigger (z = 0.155..0.186), as in the paper's Fig. 3. The straight approach
  # starts 0.16 m back: nearer, the floating hand's transit swings the open fingers into the drill when it
  # sits 1 cm nearer than assumed; farther (0.17 m) is out of the WAM's reach.
  xyz_m: [-0.104, 0, 0.136]
  rpy_deg: [0, 90, 0]
  spread_deg: 0
  approach: {direction: [0, 0, 1], distance_m: 0.16}
  # On the WAM the same level approach from 0.12 m back (wam_approach; the arm's transit is collision-checked,
  # so the floating hand's reason for 0.16 m does not apply): `wrt-drake reach` counts the goal over 98.8 %
  # of the high prior (97.4 % from 0.16 m) and its executable fraction 97.7 % (92.0 %: from 0.16 m back, with
  # the drill 10 cm toward the base in y, no arm configuration 5 cm clear of the table reached the stand-off).
  # From 0.11 m the stand-off's open fingers are within the transit's 5 cm of the drill (68.9 % executable);
  # from 0.13 m the far cells are lost. The rest: with the drill 10 cm nearer the base and toward it in y
  # (1.1 %) the arm reaches the grasp but no pose behind it 5 cm clear of the drill.
  wam_approach: {direction: [0, 0, 1], distance_m: 0.12}
  tolerance: {x_m: 0.012, y_m: 0.012, theta_deg: 8}
  # W_G: the grasp displacements (object off the pose the goal WRT is instantiated at) that still end
  # inside the tolerance and hold, every corner checked on the floating hand by
  # `wrt-drake calibrate-goal --object power_drill`; the risk counts this box as success.
  offset_tolerance: {x_m: 0.0197, y_m: 0.0098, theta_deg: 7.4, center: {x_m: 0.0043, y_m: 0.0, theta_deg: 0.8}, shape: diamond}
