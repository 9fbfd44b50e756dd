# Information WRTs of the cooler (the goal WRT comes from models/objects/cooler.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
object: cooler
wrts:
  - name: end_touch_minus_x
    kind: info
    description: >-
      The -x end of the cooler (toward the robot): palm first along +x and 45 deg down onto the lid's -x
      edge (x = -0.18, z = 0.283); informs x along the bar, which the goal grasp of the bar cannot see.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.3073, 0, 0.4103], rpy_deg: [180, 45, 180]}
      - {xyz_m: [-0.2012, 0, 0.3042], rpy_deg: [180, 45, 180]}
  - name: side_touch_minus_y
    kind: info
    description: >-
      The -y side of the body at z = 0.13, near the -x end (x = -0.09), palm first sweeping toward +y;
      informs y and, the fingertips reaching the -x end, x.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.09, -0.295, 0.6], rpy_deg: [0, -90, -90]}
      - {xyz_m: [-0.09, -0.295, 0.13], rpy_deg: [0, -90, -90]}
      - {xyz_m: [-0.09, -0.135, 0.13], rpy_deg: [0, -90, -90]}
  - name: end_touch_plus_x
    kind: info
    robots: [floating]   # the far side: out of the WAM's reach (wrt-drake reach)
    description: >-
      The +x end of the body at z = 0.13, palm first sweeping toward -x from the far side, after rising
      straight up and passing high over the handle; informs x (floating hand only).
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.3, 0, 0.75], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.355, 0, 0.75], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.355, 0, 0.13], rpy_deg: [0, 90, -180]}
      - {xyz_m: [0.195, 0, 0.13], rpy_deg: [0, 90, -180]}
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
      - {xyz_m: [0, 0, 0.562], rpy_deg: [180, 0, 90]}
      - {xyz_m: [0, 0, 0.402], rpy_deg: [180, 0, 90]}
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
      - {xyz_m: [0, 0, 0.562], rpy_deg: [180, 0, 180]}
      - {xyz_m: [0, 0, 0.402], rpy_deg: [180, 0, 180]}
