# Information WRTs of the spray_bottle (the goal WRT comes from models/objects/spray_bottle.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
object: spray_bottle
wrts:
  - name: side_touch_minus_y
    kind: info
    description: >-
      The flat -y side of the body at z = 0.085, palm first sweeping toward +y, fingers spread along x so
      they close on the rounded ends; informs y and theta (the flat side) and x.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, -0.2075, 0.4], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.2075, 0.085], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.0475, 0.085], rpy_deg: [0, -90, -90]}
  - name: side_touch_plus_y
    kind: info
    description: >-
      The flat +y side of the body at z = 0.085, palm first sweeping toward -y; informs y, theta and x
      like side_touch_minus_y.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, 0.2075, 0.4], rpy_deg: [0, -90, 90]}
      - {xyz_m: [0, 0.2075, 0.085], rpy_deg: [0, -90, 90]}
      - {xyz_m: [0, 0.0475, 0.085], rpy_deg: [0, -90, 90]}
  - name: front_touch_plus_x
    kind: info
    robots: [floating]   # the far side: out of the WAM's reach (wrt-drake reach)
    description: >-
      The rounded front (+x) end of the body at z = 0.085, palm first sweeping toward -x from the far
      side; informs x, which the goal grasp from behind gets only from the palm (floating hand only).
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0.23, 0, 0.4], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.23, 0, 0.085], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.07, 0, 0.085], rpy_deg: [0, 90, -180]}
  # No top touch with the fingers along x here: on this tall, narrow object an open finger lands on the top's
  # edge before the palm when the estimate is off, and the fingers closing from there knock it over
  # (measured on the WAM, issue 15); along y the palm lands first.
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
      - {xyz_m: [0.01, 0, 0.423], rpy_deg: [180, 0, 180]}
      - {xyz_m: [0.01, 0, 0.263], rpy_deg: [180, 0, 180]}
  - name: wam_back_touch_plus_x
    kind: info
    robots: [wam]   # the WAM's own replacement for front_touch_plus_x (the far side)
    description: >-
      WAM only: the rounded back (-x) end of the body at z = 0.085, palm first sweeping toward +x from the
      robot's side in the goal grasp's orientation (fingers spread along y), then the fingers close round the
      body's flats; informs x, as front_touch_plus_x does from the far side the arm cannot reach, and y from
      the fingers. It descends 0.10 m behind the back end from 0.25 m (just above the head): from 0.40 m the
      arm could not reach it with the bottle 10 cm nearer the base (`wrt-drake reach`: 97.4 % of the high prior
      with this height, 89.6 % from 0.40 m).
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.23, 0, 0.25], rpy_deg: [0, 90, 0]}
      - {xyz_m: [-0.23, 0, 0.085], rpy_deg: [0, 90, 0]}
      - {xyz_m: [-0.07, 0, 0.085], rpy_deg: [0, 90, 0]}
