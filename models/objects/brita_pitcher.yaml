name: brita_pitcher
description: >
  Water-filter pitcher, partly full: 150 x 105 x 260 mm body with a spout, and a 25 x 30 mm handle
  grip 45 mm behind the body, joined by two bridges. It stands turned by -30 degrees about z, so the
  handle faces the robot's side of the table (-x) diagonally, toward (-0.87, +0.5).
why: >
  The goal grasp is by the handle, a thin feature off the body's centre: the hand has to thread its
  fingers into the 45 mm gap between handle and body, so both position and orientation matter.
mass_kg: 1.1
friction: 0.6
# Why turned: with the handle straight toward -x the hand has to point +x only 0.52 m from the WAM's
# base, where the arm is folded and the WAM reaches the grasp only within x >= -0.24 m and z <= 0.22 m
# (the 0.10 m stand-off behind the handle was out of reach). Turned 15-75 degrees the same grasp and
# its stand-off are well inside the workspace; -30 keeps the handle on the robot's side.
pieces:
  # All pieces are the pitcher's own layout (body centred on O, handle on its -x side, spout on +x)
  # turned by -30 deg about O's z axis: xyz_m = Rz(-30) p, rpy_deg = [0, 0, -30]. In the pitcher's own
  # frame: body quarters at (+-0.03725, +-0.026, 0.13), spout (0.085, 0, 0.245), grip (-0.1325, 0, 0.16),
  # bridges (-0.101, 0, 0.2325) and (-0.101, 0, 0.085).
  # The body as four quarters overlapping by 1 mm (their union is exactly the 150 x 105 x 260 mm box): with point
  # contact each piece meets the table at its own point, so it rests on four points instead of pivoting
  # and creeping on the single contact point a box-on-table pair gets.
  - {kind: box, name: body_0, size_m: [0.0755, 0.053, 0.26], xyz_m: [-0.045259, -0.003892, 0.13], rpy_deg: [0, 0, -30]}
  - {kind: box, name: body_1, size_m: [0.0755, 0.053, 0.26], xyz_m: [0.019259, -0.041142, 0.13], rpy_deg: [0, 0, -30]}
  - {kind: box, name: body_2, size_m: [0.0755, 0.053, 0.26], xyz_m: [-0.019259, 0.041142, 0.13], rpy_deg: [0, 0, -30]}
  - {kind: box, name: body_3, size_m: [0.0755, 0.053, 0.26], xyz_m: [0.045259, 0.003892, 0.13], rpy_deg: [0, 0, -30]}
  - {kind: box, name: spout, size_m: [0.03, 0.06, 0.02], xyz_m: [0.073612, -0.0425, 0.245], rpy_deg: [0, 0, -30]}
  - {kind: box, name: handle_grip, size_m: [0.025, 0.03, 0.17], xyz_m: [-0.114748, 0.06625, 0.16], rpy_deg: [0, 0, -30]}
  - {kind: box, name: handle_top, size_m: [0.058, 0.03, 0.025], xyz_m: [-0.087469, 0.0505, 0.2325], rpy_deg: [0, 0, -30]}
  - {kind: box, name: handle_bottom, size_m: [0.058, 0.03, 0.02], xyz_m: [-0.087469, 0.0505, 0.085], rpy_deg: [0, 0, -30]}
goal_grasp:
  # Wrap grasp of the handle grip from behind, along the handle's axis: in the pitcher's own frame H z = +x,
  # H y = -y, H x = +z (rpy [0, -90, 180]), here turned by -30 deg (yaw 150). The palm lies 0.5 mm off the
  # back of the grip at z = 0.158 (own-frame position (-0.2255, 0, 0.158)); the fingers (z = 0.12..0.195,
  # clear of both bridges) pass either side of the 30 mm grip and close on it, and the palm carries the
  # grip when the heavy body swings. (With the palm 10-20 mm back the pitcher swung out of the
  # fingertips when lifted.)
  xyz_m: [-0.195289, 0.11275, 0.158]
  rpy_deg: [0, -90, 150]
  spread_deg: 0
  # Straight along the handle's axis from 0.10 m behind it.
  approach: {direction: [0, 0, 1], distance_m: 0.10}
  # x_O has a large component (cos 30) along the handle's axis: with the grip 7-9 mm farther from the palm
  # than assumed the fingers pull it in only part way, the grasp ends at dx = -7..-9 mm and the pitcher
  # swings out when lifted, so x is 6 mm (verified with both robots at +-0.8 and +-1.0 half-width).
  tolerance: {x_m: 0.006, y_m: 0.012, theta_deg: 10}
  # W_G: the grasp displacements (object off the pose the goal WRT is instantiated at) that still end
  # inside the tolerance and hold, every corner checked on the floating hand by
  # `wrt-drake calibrate-goal --object brita_pitcher`; the risk counts this box as success.
  offset_tolerance: {x_m: 0.0091, y_m: 0.0101, theta_deg: 6.7, center: {x_m: 0.0029, y_m: -0.0028, theta_deg: -1.8}, shape: diamond}
