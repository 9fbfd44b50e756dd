# Information and re-orientation WRTs of the brita_pitcher (the goal WRT comes from models/objects/brita_pitcher.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
object: brita_pitcher
wrts:
  - name: body_touch_minus_v
    kind: info
    description: >-
      The body's long flat side facing -v (v = (0.5, 0.866), the side away from the handle) at z = 0.12,
      palm first along +v, fingers spread along the body's long axis so they close on its ends; informs
      the displacement across the body and, with the fingertips, along it and its turn.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.1165, -0.2018, 0.45], rpy_deg: [0, -90, -120]}
      - {xyz_m: [-0.1165, -0.2018, 0.12], rpy_deg: [0, -90, -120]}
      - {xyz_m: [-0.0365, -0.0632, 0.12], rpy_deg: [0, -90, -120]}
  - name: top_touch
    kind: info
    description: >-
      Palm down onto the lid over the body's centre, then the fingers (spread across the body, along v)
      close on its long flat sides; informs the offset across the body and its orientation theta.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, 0, 0.44], rpy_deg: [180, 0, 150]}
      - {xyz_m: [0, 0, 0.31], rpy_deg: [180, 0, 150]}
  - name: spout_end_touch
    kind: info
    robots: [floating]   # the far side: out of the WAM's reach (wrt-drake reach)
    description: >-
      The body's spout end (the +u end face, u = (0.866, -0.5)) at z = 0.12, palm first along -u from the
      far side; informs the displacement along the body's long axis (floating hand only).
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0.2213, -0.1277, 0.45], rpy_deg: [0, 90, 150]}
      - {xyz_m: [0.2213, -0.1277, 0.12], rpy_deg: [0, 90, 150]}
      - {xyz_m: [0.0827, -0.0477, 0.12], rpy_deg: [0, 90, 150]}
  - name: reorient_plus_45
    kind: reorient
    robots: [floating]   # the WAM's own: wam_reorient_plus_45
    description: >-
      Re-orientation: grasp the body from above over its centre of mass and turn the pitcher by +45 deg
      about the vertical through its centre of mass, bringing a handle that faces away back toward the
      robot. The palm stops 2 cm above the lid (the body is wider than the knuckles: with the palm on the
      lid the inner links would land on it), F1 and F2 spread by 90 deg point along the body's long axis
      u and close on the lid's ends, F3 presses on the lid's long side. (With the fingers across the body,
      along v, F3 and F1/F2 pinch the two long edges: the floating hand turns it, but the WAM's turn rolled
      the pitcher over that edge.)
    spread_deg: 90
    preshape_deg: 0
    reorientation_angle_deg: 45
    waypoints:
      - {xyz_m: [-0.004, 0.002, 0.44], rpy_deg: [180, 0, 60]}
      - {xyz_m: [-0.004, 0.002, 0.36], rpy_deg: [180, 0, 60]}
  - name: reorient_minus_45
    kind: reorient
    robots: [floating]   # the WAM's own: wam_reorient_minus_45
    description: >-
      Re-orientation: the same top grasp over the centre of mass, turning the pitcher by -45 deg.
    spread_deg: 90
    preshape_deg: 0
    reorientation_angle_deg: -45
    waypoints:
      - {xyz_m: [-0.004, 0.002, 0.44], rpy_deg: [180, 0, 60]}
      - {xyz_m: [-0.004, 0.002, 0.36], rpy_deg: [180, 0, 60]}
  - name: wam_top_touch_fingers_u
    kind: info
    robots: [wam]
    description: >-
      WAM only: palm down onto the top at the bounding box's centre, the open fingers spread along u_O,
      then they close on the sides they meet; informs the displacement along u (from the fingers) and
      across it and the turn (from where the palm lands). A top touch turns with the object about the
      vertical, which the WAM's wrist follows over the whole high-uncertainty prior, where side touches of
      one face reach only the turns that keep the face toward the arm.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, 0, 0.44], rpy_deg: [180, 0, 59.999]}
      - {xyz_m: [0, 0, 0.28], rpy_deg: [180, 0, 59.999]}
  - name: wam_reorient_plus_45
    kind: reorient
    robots: [wam]
    description: >-
      WAM only: the top grasp of reorient_plus_45 (palm 2 cm above the lid over the centre of mass, F1 and
      F2 spread by 90 deg along u onto the lid's ends, F3 on its long side), turning the pitcher by +45 deg
      about the vertical through its centre of mass, but reached from 0.62 m: the WAM's transit from the
      start (a straight line in joint space, 0.40 m high) tilts the open hand by up to 24 deg and dips it,
      and from a first waypoint at 0.44 m the open fingers struck the lid on the way and knocked the
      pitcher over; from 0.62 m they pass 10 cm or more above it and the hand descends straight down.
    spread_deg: 90
    preshape_deg: 0
    reorientation_angle_deg: 45
    waypoints:
      - {xyz_m: [-0.004, 0.002, 0.62], rpy_deg: [180, 0, 60]}
      - {xyz_m: [-0.004, 0.002, 0.36], rpy_deg: [180, 0, 60]}
  - name: wam_reorient_minus_45
    kind: reorient
    robots: [wam]
    description: >-
      WAM only: the top grasp of wam_reorient_plus_45, reached from 0.62 m, turning the pitcher by -45 deg.
    spread_deg: 90
    preshape_deg: 0
    reorientation_angle_deg: -45
    waypoints:
      - {xyz_m: [-0.004, 0.002, 0.62], rpy_deg: [180, 0, 60]}
      - {xyz_m: [-0.004, 0.002, 0.36], rpy_deg: [180, 0, 60]}
  # WAM-only fingertip probes (the handle's back and side). The hand is palm down (which the WAM's wrist reaches
  # at any turn of the pitcher, like the top touches) with the fingers open (preshape 0) and spread 0, so the
  # fingertips of F1 and F2, 5 cm apart, lead the palm axis by 16.6 cm along the motion: the sensed fingertip
  # (6-axis F/T: location and normal) is the hand's leading surface, 3.5 cm ahead of the unsensed inner link, and
  # the palm trails 12 cm behind the face it probes, clear of the body. F3 trails on the far side of the palm.
  # The hand descends vertically behind the face and then moves horizontally along the probe direction (the
  # guarded move stops at the first contact). Why open fingers: at preshape 30-70 deg the inner link's unsensed
  # distal end leads, and a probe pushed the pitcher 39 mm unfelt; at 20 deg the fingertip leads, but the next
  # action opens the fingers before the arm moves, the fingertip resting on the handle swung into it, and in
  # episodes the pitcher was pushed up to 34 mm and 22 deg (at 0 deg there is nothing left to open).
  - name: wam_handle_back_fingertips
    kind: info
    robots: [wam]
    description: >-
      WAM only: the fingertips of F1 and F2 (open, spread 0, 5 cm apart across the handle) move along +u
      (u = (0.866, -0.5), the handle's axis) onto the back of the handle's grip (its -u face, 0.145 m behind
      the body's centre) about 0.13 m above the table, from 3 cm behind it, ending 4 cm past it. Informs the
      displacement along the handle's axis, which the goal grasp's 9 mm tolerance is tightest on and which no
      other WAM WRT measures: the floating hand's spout_end_touch measures it from the far side, out of the
      WAM's reach. Which fingertip touches also tells the grip's side-to-side offset.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.2953, 0.1705, 0.53], rpy_deg: [180, 0, -120]}
      - {xyz_m: [-0.2953, 0.1705, 0.24], rpy_deg: [180, 0, -120]}
      - {xyz_m: [-0.2347, 0.1355, 0.24], rpy_deg: [180, 0, -120]}
  - name: wam_handle_side_fingertips
    kind: info
    robots: [wam]
    description: >-
      WAM only: the fingertips of F1 and F2 (open, spread 0, 5 cm apart along u: one on the grip's centre,
      0.1325 m behind the body's centre along -u, the other 5 cm farther back, in the air behind the handle)
      move along +v (v = (0.5, 0.866)) onto the -v side of the handle's grip about 0.13 m above the table,
      from 8 cm before it, ending 5 cm past it. (Centred on the grip, the two fingertips passed either side of
      its 25 mm and touched it only by their edges.) With the body's -v side (body_touch_minus_v, the top
      touches) it informs the pitcher's turn: one degree moves the handle 2.3 mm across.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.2669, -0.1473, 0.53], rpy_deg: [180, 0, -30]}
      - {xyz_m: [-0.2669, -0.1473, 0.24], rpy_deg: [180, 0, -30]}
      - {xyz_m: [-0.2019, -0.0347, 0.24], rpy_deg: [180, 0, -30]}
