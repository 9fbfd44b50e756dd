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
  - {kind: box, name: battery, size_m: [0.115, 0.08, 0.075], xyz_m: [0.01, 0, 0.0375]}
  - {kind: cylinder, name: grip, radius_m: 0.021, length_m: 0.125, xyz_m: [0, 0, 0.1325]}
  - {kind: cylinder, name: motor, radius_m: 0.032, length_m: 0.19, xyz_m: [0.035, 0, 0.215], rpy_deg: [0, 90, 0]}
  - {kind: cylinder, name: chuck, radius_m: 0.021, length_m: 0.052, xyz_m: [0.155, 0, 0.215], rpy_deg: [0, 90, 0]}
  - {kind: box, name: trigger, size_m: [0.016, 0.012, 0.031], xyz_m: [0.026, 0, 0.1705]}
goal_grasp:
  # Side grasp of the grip from the drill's -y side: H z = +y_O, H y = -x_O, H x = -z_O. So F3 wraps
  # the back of the grip at z = 0.145, and F1 (z = 0.17) / F2 (z = 0.12) wrap the front: F1 lies on the
  # trigger (z = 0.155..0.183). Palm 6 mm from the grip, below the motor's round underside.
  xyz_m: [0, -0.107, 0.145]
  rpy_deg: [0, 90, 90]
  spread_deg: 0
  tolerance: {x_m: 0.012, y_m: 0.012, theta_deg: 8}
