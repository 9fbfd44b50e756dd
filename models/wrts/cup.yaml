# Information WRTs of the cup (the goal WRT comes from models/objects/cup.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
object: cup
wrts:
  - name: side_touch_minus_y
    kind: info
    robots: [floating]   # the WAM's own: wam_side_touch_minus_xy (this one reaches 74 % of the high prior)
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
  # The WAM's side touches come from its side of the table: a touch of one face turns with the cup's
  # believed turn (a symmetric cup's turn is whatever the belief says), and from -y or +y the arm reaches
  # only the turns that keep the face toward it (74 % and 38 % of the high prior); from -x and from 36 deg
  # round toward -y it reaches 97.4 % and 97.7 % (`wrt-drake reach`), descending from 0.25 m. (From 40 deg
  # round the count flipped between 93.3 % and 95.9 % when the pose moved by 1e-9 m: cells at the edge of
  # the arm's reach, where the IK's success from its few seeds is not a smooth function of the pose.)
  - name: wam_side_touch_minus_x
    kind: info
    robots: [wam]
    description: >-
      WAM only: the -x side of the cup at z = 0.06 (the goal grasp's side and orientation), palm first
      sweeping toward +x; x and, through the fingers closing round it, y.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.215, 0, 0.25], rpy_deg: [0, 90, 0]}
      - {xyz_m: [-0.215, 0, 0.06], rpy_deg: [0, 90, 0]}
      - {xyz_m: [-0.055, 0, 0.06], rpy_deg: [0, 90, 0]}
  - name: wam_side_touch_minus_xy
    kind: info
    robots: [wam]   # the WAM's own replacement for side_touch_minus_y
    description: >-
      WAM only: the cup's side 36 deg round from -x toward -y (outward normal (-0.809, -0.588)) at z = 0.06,
      palm first along (0.809, 0.588); the displacement along that normal (y with x) and, through the
      fingers, across it: with wam_side_touch_minus_x both x and y.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.1739, -0.1264, 0.25], rpy_deg: [0, 90, 36]}
      - {xyz_m: [-0.1739, -0.1264, 0.06], rpy_deg: [0, 90, 36]}
      - {xyz_m: [-0.0445, -0.0323, 0.06], rpy_deg: [0, 90, 36]}
