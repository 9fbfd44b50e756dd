# Information and re-orientation WRTs of the power_drill (the goal WRT comes from models/objects/power_drill.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
# The paper's Fig. 3 set, five WRTs in all: the goal grasp, info_1, info_2, a battery side touch and a
# re-orientation. info_2 constrains two dimensions (y, theta: palm on the motor's side near its front) and acts as
# a funnel for info_1, which informs all three (x, y, theta: palm on the grip's front and the trigger,
# fingers round the grip) but only when the hand arrives roughly centred on the grip.
object: power_drill
wrts:
  - name: info_1_grip_front_touch
    kind: info
    robots: [floating]   # the far side: out of the WAM's reach (wrt-drake reach)
    description: >-
      Info WRT 1 (Fig. 3): palm first onto the front of the grip and the trigger from the far side (+x) at
      z = 0.124, descending in front of the chuck and sweeping toward -x under the motor, then the fingers
      (spread along y) close round the grip; informs all three dimensions: x from the palm, y from the
      fingers on the grip, theta from where the trigger meets the palm - most often when info WRT 2 has
      already fixed y and theta roughly (floating hand only).
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0.374, 0, 0.45], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.374, 0, 0.1235], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.074, 0, 0.1235], rpy_deg: [0, 90, -180]}
  - name: info_2_motor_side_touch
    kind: info
    description: >-
      Info WRT 2 (Fig. 3), the funnel: palm first onto the -y side of the motor body near its front (x =
      0.12, z = 0.215), sweeping toward +y; 0.12 m in front of the grip the motor's side moves 6 cm across
      y for a 30 deg turn, so this informs two dimensions, y and theta (where the trigger points), which
      centres info WRT 1 on the grip and so makes it effective more often.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0.12, -0.212, 0.45], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0.12, -0.212, 0.215], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0.12, -0.052, 0.215], rpy_deg: [0, -90, -90]}
  - name: battery_side_wrap
    kind: info
    description: >-
      Palm first onto the battery's flat -y side at z = 0.058, sweeping toward +y, fingers spread along x
      so they close round the battery's -x and +x ends; informs y, and x and theta when the hand arrives
      roughly centred on the battery (the WAM can run it).
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, -0.2, 0.4], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.2, 0.058], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.06, 0.058], rpy_deg: [0, -90, -90]}
  - name: reorient_plus_30
    kind: reorient
    robots: [floating]   # the WAM's own: wam_reorient_plus_30
    description: >-
      Re-orientation: grasp the motor body from above over the centre of mass (x = 0.026) with the fingers
      across it, then turn the drill by +30 deg about the vertical through its centre of mass, so that a
      goal WRT out of the WAM's reach becomes feasible.
    spread_deg: 0
    preshape_deg: 0
    reorientation_angle_deg: 30
    waypoints:
      - {xyz_m: [0.026, 0, 0.427], rpy_deg: [180, 0, 180]}
      - {xyz_m: [0.026, 0, 0.307], rpy_deg: [180, 0, 180]}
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
      - {xyz_m: [0.0605, 0, 0.427], rpy_deg: [180, 0, 90]}
      - {xyz_m: [0.0605, 0, 0.267], rpy_deg: [180, 0, 90]}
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
      - {xyz_m: [0.0605, 0, 0.427], rpy_deg: [180, 0, 180]}
      - {xyz_m: [0.0605, 0, 0.267], rpy_deg: [180, 0, 180]}
  - name: wam_reorient_plus_30
    kind: reorient
    robots: [wam]
    description: >-
      WAM only: the top grasp of reorient_plus_30 (the motor body from above over the centre of mass, x =
      0.026, the fingers across it), turning the drill by +30 deg about the vertical through its centre of
      mass, but reached from 0.60 m: the WAM's transit from the start (a straight line in joint space,
      0.40 m high) tilts the open hand by up to 24 deg and dips it, and from a first waypoint at 0.43 m F3
      struck the motor on the way and knocked the drill over; from 0.60 m the fingers pass well above it.
    spread_deg: 0
    preshape_deg: 0
    reorientation_angle_deg: 30
    waypoints:
      - {xyz_m: [0.026, 0, 0.60], rpy_deg: [180, 0, 180]}
      - {xyz_m: [0.026, 0, 0.307], rpy_deg: [180, 0, 180]}
