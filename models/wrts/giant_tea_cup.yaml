# Information WRTs of the giant_tea_cup (the goal WRT comes from models/objects/giant_tea_cup.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
object: giant_tea_cup
wrts:
  - name: body_touch_minus_y
    kind: info
    description: >-
      The -y side of the body at z = 0.08  palm first sweeping toward +y, fingers spread along x (F3
      toward the handle); informs y and x of the body; the handle side fingertip may feel the handle.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, -0.225, 0.3], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.225, 0.08], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.085, 0.08], rpy_deg: [0, -90, -90]}
  - name: handle_touch_plus_y
    kind: info
    description: >-
      The handle's +y side (x = 0.095, z = 0.065), palm first sweeping toward -y from the +y side; the
      handle's position across y fixes the cup's orientation (theta), which the goal grasp of the body
      cannot see.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0.095, 0.185, 0.4], rpy_deg: [0, -90, 90]}
      - {xyz_m: [0.095, 0.185, 0.065], rpy_deg: [0, -90, 90]}
      - {xyz_m: [0.095, 0.025, 0.065], rpy_deg: [0, -90, 90]}
  - name: handle_touch_plus_x
    kind: info
    robots: [floating]   # the far side: out of the WAM's reach (wrt-drake reach)
    description: >-
      The outer end of the handle (x = 0.126) at z = 0.065, palm first sweeping toward -x from the far
      side; informs x and, with the body, theta (floating hand only).
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0.306, 0, 0.4], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.306, 0, 0.065], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.146, 0, 0.065], rpy_deg: [0, 90, -180]}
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
      - {xyz_m: [0.0305, 0, 0.29], rpy_deg: [180, 0, 90]}
      - {xyz_m: [0.0305, 0, 0.13], rpy_deg: [180, 0, 90]}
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
      - {xyz_m: [0.0305, 0, 0.29], rpy_deg: [180, 0, 180]}
      - {xyz_m: [0.0305, 0, 0.13], rpy_deg: [180, 0, 180]}
