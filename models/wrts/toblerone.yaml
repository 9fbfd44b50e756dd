# Information WRTs of the toblerone (the goal WRT comes from models/objects/toblerone.yaml).
# Waypoints are hand poses X_OH in the object frame O (H z = palm normal, palm surface at z_H = 0.080).
# Generated with wrt_drake.task.wrt_library.touch_waypoints: [high above the stand-off,] stand-off
# behind the face, then the palm through to past the face (the guarded move stops at the first contact).
object: toblerone
wrts:
  - name: slant_touch_minus_x
    kind: info
    description: >-
      The -x slanted face (outward normal (-0.866, -0.5)) at z = 0.07, palm first along its inward normal;
      the goal's top pinch touches the flat +y face and the apex, so this face gives the displacement
      across it and the prism's turn.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.1721, -0.09, 0.4], rpy_deg: [0, -90, -149.999]}
      - {xyz_m: [-0.1721, -0.09, 0.07], rpy_deg: [0, -90, -149.999]}
      - {xyz_m: [-0.0336, -0.01, 0.07], rpy_deg: [0, -90, -149.999]}
  - name: slant_touch_plus_x
    kind: info
    robots: [floating]   # the far side: out of the WAM's reach (wrt-drake reach)
    description: >-
      The +x slanted face (outward normal (0.866, -0.5)) at z = 0.07, palm first along its inward normal
      from the far side; the mirror of slant_touch_minus_x (floating hand only).
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0.1721, -0.09, 0.4], rpy_deg: [0, -90, -30.001]}
      - {xyz_m: [0.1721, -0.09, 0.07], rpy_deg: [0, -90, -30.001]}
      - {xyz_m: [0.0336, -0.01, 0.07], rpy_deg: [0, -90, -30.001]}
  - name: flat_touch_plus_y
    kind: info
    description: >-
      The flat +y face at z = 0.07, palm first sweeping toward -y, fingers spread along x; informs y and
      theta (the palm lies on the face) and x through the fingertips on the edges.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [0, 0.2081, 0.4], rpy_deg: [0, -90, 90]}
      - {xyz_m: [0, 0.2081, 0.07], rpy_deg: [0, -90, 90]}
      - {xyz_m: [0, 0.0481, 0.07], rpy_deg: [0, -90, 90]}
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
      - {xyz_m: [0, 0, 0.39], rpy_deg: [180, 0, 180]}
      - {xyz_m: [0, 0, 0.23], rpy_deg: [180, 0, 180]}
  # A WAM-only fingertip probe of the -x slanted face, the pitcher's handle probes' kind: the hand palm down
  # (which the wrist reaches at any turn, like the top touch) with the fingers open (preshape 0) and spread 0,
  # so the fingertips of F1 and F2, 5 cm apart, lead the palm axis by 16.6 cm along the motion and the palm
  # trails 12 cm behind the face, clear of the prism. The palm touch of this face (slant_touch_minus_x) reaches
  # 81 % of the high prior (94 % with the hand turned about its approach: no palm-first touch of it reaches the
  # cell 10 cm nearer the base, turned 0), and the fingers closing round the prism after its palm contact turned
  # it by 12-43 deg in five of its nine uses in a six-episode WAM sample (seed 9301, high uncertainty). Why 9 cm
  # up: at 7 cm the fingers curling down after the touch reach the table (a contact the estimator would read as
  # the prism's), and the lower on the 21 cm prism the push, the less it tips it.
  - name: wam_slant_fingertips
    kind: info
    robots: [wam]
    description: >-
      WAM only: the fingertips of F1 and F2 (open, spread 0, 5 cm apart along the face) move along the -x
      slanted face's inward normal (0.866, 0.5) onto the face about 0.09 m above the table, from 3 cm before
      it, ending 4 cm past it; then the fingers curl down, clear of the table. Informs the displacement
      along that normal (mostly x, the goal's tightest tolerance, with y) and, from which fingertip meets
      the face first and where, its turn; a fingertip landing on the top on the way down
      (the prism nearer the arm) tells where the top is. The hand descends behind the face from 0.45 m, the
      fingertips passing 10 cm or more above the prism's top.
    spread_deg: 0
    preshape_deg: 0
    waypoints:
      - {xyz_m: [-0.186, -0.098, 0.45], rpy_deg: [180, 0, -60]}
      - {xyz_m: [-0.186, -0.098, 0.20], rpy_deg: [180, 0, -60]}
      - {xyz_m: [-0.1254, -0.063, 0.20], rpy_deg: [180, 0, -60]}
