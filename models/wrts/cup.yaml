# Information WRTs of the cup (the goal WRT comes from models/objects/cup.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
object: cup
wrts:
  - name: side_touch_minus_y
    kind: info
    description: >-
      The -y side of the cup at z = 0.06, palm first sweeping toward +y; the cup is symmetric: y and,
      through the fingers closing round it, x.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, -0.216, 0.3], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.216, 0.06], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.056, 0.06], rpy_deg: [0, -90, -90]}
  - name: side_touch_plus_y
    kind: info
    description: >-
      The +y side of the cup at z = 0.06, palm first sweeping toward -y; y and, through the fingers, x.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, 0.216, 0.3], rpy_deg: [0, -90, 90]}
      - {xyz_m: [0, 0.216, 0.06], rpy_deg: [0, -90, 90]}
      - {xyz_m: [0, 0.056, 0.06], rpy_deg: [0, -90, 90]}
