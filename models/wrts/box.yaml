# Information WRTs of the box (the goal WRT comes from models/objects/box.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
object: box
wrts:
  - name: end_touch_minus_x
    kind: info
    description: >-
      The -x end face (toward the robot): turn the hand high above, descend behind the end, then palm first
      along +x at 55 mm (the palm clears the table) onto the face; informs the displacement along the long
      axis (x), which the goal grasp of the middle cannot see. (A 45-degree touch onto the top edge, which
      the WAM can reach, left the estimator an edge normal to fit and misled it; this one is for the
      floating hand, the side touch below serves the WAM.)
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.33, 0, 0.355], rpy_deg: [0, 90, 0]}
      - {xyz_m: [-0.33, 0, 0.055], rpy_deg: [0, 90, 0]}
      - {xyz_m: [-0.21, 0, 0.055], rpy_deg: [0, 90, 0]}
  - name: end_touch_plus_x
    kind: info
    robots: [floating]   # the far side: out of the WAM's reach (wrt-drake reach)
    description: >-
      The +x end face (far side), horizontal palm-first touch at mid height sweeping toward -x; informs x
      (and theta through the fingers closing on the long sides). Out of the WAM's reach.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0.33, 0, 0.3], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.33, 0, 0.058], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.17, 0, 0.058], rpy_deg: [0, 90, -180]}
  - name: side_touch_minus_y
    kind: info
    description: >-
      The -y long face near the -x end (x = -0.09), horizontal palm-first touch at mid height sweeping
      toward +y; informs y at that end, hence theta together with the goal grasp's pinch of the middle;
      the fingertips may also find the end face.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.09, -0.21, 0.3], rpy_deg: [0, -90, -90]}
      - {xyz_m: [-0.09, -0.21, 0.058], rpy_deg: [0, -90, -90]}
      - {xyz_m: [-0.09, -0.05, 0.058], rpy_deg: [0, -90, -90]}
  - name: wam_top_touch_fingers_x
    kind: info
    robots: [wam]
    description: >-
      WAM only: palm down onto the top at the bounding box's centre, the open fingers spread along x_O,
      then they close on the sides they meet; informs the displacement along x (from the fingers) and
      across it and the turn (from where the palm lands). A top touch turns with the object about the
      vertical, which the WAM's wrist follows over the whole high-uncertainty prior, where side touches of
      one face reach only the turns that keep the face toward the arm.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, 0, 0.26], rpy_deg: [180, 0, 90]}
      - {xyz_m: [0, 0, 0.13], rpy_deg: [180, 0, 90]}
  - name: wam_top_touch_fingers_y
    kind: info
    robots: [wam]
    description: >-
      WAM only: palm down onto the top at the bounding box's centre, the open fingers spread along y_O,
      then they close on the sides they meet; informs the displacement along y (from the fingers) and
      across it and the turn (from where the palm lands). A top touch turns with the object about the
      vertical, which the WAM's wrist follows over the whole high-uncertainty prior, where side touches of
      one face reach only the turns that keep the face toward the arm.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, 0, 0.26], rpy_deg: [180, 0, 180]}
      - {xyz_m: [0, 0, 0.13], rpy_deg: [180, 0, 180]}
