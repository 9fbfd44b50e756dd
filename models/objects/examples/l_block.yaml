# Example user object built from a mesh file: load it with `--object-file models/objects/examples/l_block.yaml`.
# The OBJ is in millimetres and off-centre; `scale` converts to metres and `resting` puts it on the table
# with its bounding-box centre over O. Being non-convex, it is split into convex parts by CoACD (cached).
name: l_block
description: L-shaped wooden block (90 x 40 x 15 mm base with a 40 x 40 x 100 mm upright at its +x end).
why: Shows a user mesh (OBJ in millimetres) going through scale, resting placement and convex decomposition.
mass_kg: 0.25
friction: 0.6
resting: {rpy_deg: [0, 0, 0], origin: bbox}
pieces:
  - {kind: mesh, file: l_block.obj, scale: 0.001}
goal_grasp:
  # Side grasp of the upright from -x, over the base: palm 4 mm from the upright's -x face.
  xyz_m: [-0.079, 0, 0.065]
  rpy_deg: [0, 90, 0]
  tolerance: {x_m: 0.01, y_m: 0.012, theta_deg: 10}
