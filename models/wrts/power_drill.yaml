# Information and re-orientation WRTs of the power_drill (the goal WRT comes from models/objects/power_drill.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
# The paper's Fig. 3 set, five WRTs in all: the goal grasp, info_1, info_2, a far-side chuck touch and a
# re-orientation. info_2 constrains two dimensions (y, theta: palm on the motor, fingers on its sides) and acts as
# a funnel for info_1, which informs all three (x, y, theta: palm on the battery's flat side, fingertips
# round both ends) but only when the hand arrives roughly centred on the battery.
object: power_drill
wrts:
  - name: info_1_battery_side_wrap
    kind: info
    description: >-
      Info WRT 1 (Fig. 3): palm first onto the battery's flat -y side at z = 0.058, sweeping toward +y,
      fingers spread along x so they close round the battery's -x and +x ends; informs x, y and theta at
      once, but only when the hand arrives roughly centred on the battery (else a finger meets an end or
      the grip first) - info WRT 2 funnels it.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, -0.2, 0.4], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.2, 0.058], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.06, 0.058], rpy_deg: [0, -90, -90]}
  - name: info_2_motor_top_touch
    kind: info
    description: >-
      Info WRT 2 (Fig. 3), the funnel: palm down onto the top of the motor body in front of the grip (x =
      0.07), then the fingers (spread along y) close on the motor's sides; informs two dimensions, y and
      theta of the motor axis (where the trigger points), which centres info WRT 1 on the battery and so
      makes it effective more often.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0.07, 0, 0.427], rpy_deg: [180, 0, 180]}
      - {xyz_m: [0.07, 0, 0.297], rpy_deg: [180, 0, 180]}
  - name: chuck_touch_plus_x
    kind: info
    description: >-
      The chuck's tip (x = 0.181, z = 0.215), palm first sweeping toward -x from the far side; informs x
      along the motor axis (floating hand only).
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0.361, 0, 0.45], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.361, 0, 0.215], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.201, 0, 0.215], rpy_deg: [0, 90, -180]}
  - name: reorient_plus_30
    kind: reorient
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
