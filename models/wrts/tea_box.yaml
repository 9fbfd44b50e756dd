# Information WRTs of the tea_box (the goal WRT comes from models/objects/tea_box.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
object: tea_box
wrts:
  - name: side_touch_minus_y
    kind: info
    description: >-
      The -y face at mid height, palm first sweeping toward +y, fingers spread along x so they close on
      the +-x faces; informs y, and x and theta through the fingertips.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, -0.2125, 0.3], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.2125, 0.0625], rpy_deg: [0, -90, -90]}
      - {xyz_m: [0, -0.0525, 0.0625], rpy_deg: [0, -90, -90]}
  - name: side_touch_plus_y
    kind: info
    description: >-
      The +y face at mid height, palm first sweeping toward -y; informs y, and x and theta through the
      fingertips on the +-x faces.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, 0.2125, 0.3], rpy_deg: [0, -90, 90]}
      - {xyz_m: [0, 0.2125, 0.0625], rpy_deg: [0, -90, 90]}
      - {xyz_m: [0, 0.0525, 0.0625], rpy_deg: [0, -90, 90]}
  - name: top_touch
    kind: info
    description: >-
      Palm down onto the top face, then the fingers (spread along x) close on the -x and +x faces; informs
      x and theta, which the goal grasp's palm on the -x face only partly sees.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, 0, 0.305], rpy_deg: [180, 0, 90]}
      - {xyz_m: [0, 0, 0.165], rpy_deg: [180, 0, 90]}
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
      - {xyz_m: [0, 0, 0.305], rpy_deg: [180, 0, 180]}
      - {xyz_m: [0, 0, 0.145], rpy_deg: [180, 0, 180]}
