name: toblerone
description: >
  Triangular-prism chocolate box (200 g bar: 210 mm long, 65 mm equilateral cross-section) standing on
  one triangular end, one rectangular face toward +y and the opposite edge toward -y. The prism is a mesh
  piece, authored standing on end and turned by `resting`.
why: >
  Unlike every paper object its cross-section is a triangle: the fingers meet a flat face on one side
  and a single edge on the other, and the two sloped faces have normals at 60 degrees to both x and y,
  so a touch on one of them couples x with y. Tall on a small base, it also has to be grasped without
  being pushed over.
# Lying on a rectangular face, as the bar is usually put down, a top pinch of the two 60-degree faces
# cannot lift it: the faces form a wedge that narrows upward, so any slip under the squeeze loosens the
# grip, and it only holds at all if friction exceeds tan(30 deg) = 0.58. Stood on end its faces are
# vertical, the squeeze is horizontal and friction carries the weight, as a person would pick it up
# from the top. Shortened from the 360 g, 300 mm box so that it stands steadily (it tips at 10 degrees).
# Its cross-section is an equilateral triangle: turned by 120 deg about its long axis it is the same solid,
# so a grasp at a pose 120 deg off is the same grasp (checked against the geometry when it is built). The
# axis is the centroid, 9.4 mm from the bounding-box centre O sits on.
symmetry_order: 3
mass_kg: 0.2
friction: 0.7
# The WAM closes (and opens) its fingers on the prism at 1 rad/s, not the execution's 3 rad/s: a finger that
# meets a face stops on it only after an impact that grows with its speed, and at 3 rad/s the goal grasp at an
# offset of 2-3 cm or 25-30 deg pushed the 200 g, 21 cm prism 5-18 mm and over (2 of 8 true poses in physics on the
# WAM, the floating hand as often); at 1 rad/s it moved it <= 2 mm and 7 deg at the same poses, and the goal
# grasp still lifts it at every corner of its tolerance (issue 15, docs/history.md). The floating hand keeps 3 rad/s.
wam_finger_speed_rad_s: 1.0
resting: {rpy_deg: [0, 0, 90], origin: bbox}
pieces:
  - {kind: mesh, name: prism, file: meshes/triangular_prism.obj, scale: [0.065, 0.065, 0.21]}
  # Three 6 x 6 x 4 mm pads inside the prism, flush with its bottom end (authored z = 0), one near each
  # corner: they do not change the solid (the union is still the prism), but with point contact the
  # single contact point a convex piece gets on the table would let the bar rock; with a pad per corner
  # it stands on three points.
  - {kind: box, name: pad_0, size_m: [0.006, 0.006, 0.004], xyz_m: [0.01126, -0.0195, 0.002]}
  - {kind: box, name: pad_1, size_m: [0.006, 0.006, 0.004], xyz_m: [0.01126, 0.0195, 0.002]}
  - {kind: box, name: pad_2, size_m: [0.006, 0.006, 0.004], xyz_m: [-0.02252, 0, 0.002]}
goal_grasp:
  # Top grasp of the upper end: H z = -z_O, H y = -y_O, H x = +x_O (the start pose's orientation, so the
  # transit only translates); palm 10 mm above the top (z = 0.30). F1/F2 (on +y_O) close onto the flat
  # face, F3 (on -y_O) onto the opposite edge; the fingertips meet the vertical faces about 85 mm below the
  # top, so the squeeze is horizontal.
  xyz_m: [0, 0, 0.30]
  rpy_deg: [180, 0, 0]
  spread_deg: 0
  # Straight down from 0.10 m above (the start pose's height).
  approach: {direction: [0, 0, 1], distance_m: 0.10}
  # Simulated: offsets of +-1 cm in x or y and +-8 deg still lift it inside the region; at +-2 cm in x the
  # fingertips catch the corners of the top and turn or tip it.
  tolerance: {x_m: 0.012, y_m: 0.012, theta_deg: 8}
  # W_G: the grasp displacements (object off the pose the goal WRT is instantiated at) that still end
  # inside the tolerance and hold, every corner checked on the floating hand by
  # `wrt-drake calibrate-goal --object toblerone`; the risk counts this box as success.
  offset_tolerance: {x_m: 0.0098, y_m: 0.0123, theta_deg: 8.2, center: {x_m: 0.0, y_m: 0.0, theta_deg: 0.0}, shape: ellipsoid}
