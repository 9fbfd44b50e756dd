name: toblerone
description: >
  Triangular-prism chocolate box (360 g bar: 300 mm long, 65 mm equilateral cross-section) lying on one
  rectangular face, long along x. The prism is a mesh piece, authored standing on end and laid down by
  `resting`.
why: >
  Unlike every paper object, two of its faces slope at 60 degrees, so contact normals are neither
  horizontal nor vertical and one touch couples y with height; it is also long, so like the box a
  centred top grasp reveals nothing along its axis.
mass_kg: 0.38
# Pinched on its 60-degree faces from above, it can only be lifted if friction exceeds tan(30 deg) = 0.58
# (the squeeze pushes it down as hard as friction can lift it), so the coated board's 0.7 matters.
friction: 0.7
resting: {rpy_deg: [0, 90, 0], origin: bbox}
pieces:
  - {kind: mesh, name: prism, file: meshes/triangular_prism.obj, scale: [0.065, 0.065, 0.30]}
  # Four 30 x 20 x 4 mm pads inside the prism, flush with its bottom face (authored +x face), near the
  # ends: they do not change the solid (the union is still the prism), but with point contact the single
  # contact point a long convex piece gets on the table lets the bar sink ~1 cm and creep in yaw; each
  # pad adds its own support point, so it rests flat on four.
  - {kind: box, name: pad_0, size_m: [0.004, 0.02, 0.03], xyz_m: [0.016764, -0.018, 0.035]}
  - {kind: box, name: pad_1, size_m: [0.004, 0.02, 0.03], xyz_m: [0.016764, 0.018, 0.035]}
  - {kind: box, name: pad_2, size_m: [0.004, 0.02, 0.03], xyz_m: [0.016764, -0.018, 0.265]}
  - {kind: box, name: pad_3, size_m: [0.004, 0.02, 0.03], xyz_m: [0.016764, 0.018, 0.265]}
goal_grasp:
  # Top grasp at mid-length: H z = -z_O, H y = -y_O, H x = +x_O (the start pose's orientation, so the transit only translates); palm at z = 0.12 (64 mm above the ridge) so the
  # closing fingertips clear the table and pinch both sloped faces.
  xyz_m: [0, 0, 0.20]
  rpy_deg: [180, 0, 0]
  spread_deg: 0
  # Approach along H (1, 0, 1): forward and down from a stand-off 0.15 m back and above, so the transit
  # from the start pose ends clear of the object and the table (with a level stand-off 0.10 m back the
  # open fingers swept into the object or the table during the transit).
  approach: {direction: [1, 0, 1], distance_m: 0.15}
  tolerance: {x_m: 0.03, y_m: 0.012, theta_deg: 8}
