"""Barrett WAM 7-DOF arm and BarrettHand BH8-280: the single source of truth for dimensions.

Pure numpy (no pydrake). SI units throughout: metres, radians, kilograms, seconds.
The SDF files in ``models/`` are generated from these numbers by
:mod:`wrt_drake.robot.generate_models`; tests check that Drake's kinematics of those files
agree with :func:`wam_forward_kinematics` and the hand constants below.

Sources are the published numbers in ``/work/shared/barrett_spec.md`` (Barrett WAM manual
D1001, libbarrett, public URDFs). Where they disagree the choice is noted next to the number.

Notation (Drake monogram): ``X_AB`` is the pose of frame B in frame A, ``p_AB`` the position
of B's origin in A, ``R_AB`` a rotation matrix. Frames used here:

* W / base: the WAM base frame (origin on the base mounting face, +z up).
* ``0..7``: standard (Spong) DH frames of the WAM; body ``wam_link_i`` has DH frame i as its
  body frame, frame 0 is fixed on ``wam_base`` at ``WAM_SHOULDER_HEIGHT`` above the base.
* H: the hand frame == body frame of ``bhand_palm`` (origin at the centre of the mounting
  face, +z along the palm normal, F3 on the +y side).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wrt_drake import poses, resources

# --------------------------------------------------------------------------------------------
# WAM 7-DOF arm.
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DHRow:
    """One row of a standard (Spong) DH table: A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha).

    ``theta`` is the joint angle q_i (all theta offsets are zero for the WAM).
    """

    a: float
    alpha: float
    d: float

    def transform(self, theta: float) -> np.ndarray:
        """X_{i-1,i}(theta): pose of DH frame i in DH frame i-1."""
        return (
            poses.transform(poses.rotation_z(theta))
            @ poses.transform(p=(0.0, 0.0, self.d))
            @ poses.transform(p=(self.a, 0.0, 0.0))
            @ poses.transform(poses.rotation_x(self.alpha))
        )


#: Height of the J1/J2 intersection (DH frame 0) above the base mounting face.
WAM_SHOULDER_HEIGHT = 0.346

#: d7 = wrist centre to the flange (tool plate) face. Choice: 0.060 (manual); libbarrett 0.0609.
WAM_D7 = 0.060

#: Standard DH table of the WAM (a, alpha, d); joint i rotates about z of DH frame i-1.
WAM_DH: tuple[DHRow, ...] = (
    DHRow(0.0, -math.pi / 2, 0.0),
    DHRow(0.0, +math.pi / 2, 0.0),
    DHRow(0.045, -math.pi / 2, 0.55),
    DHRow(-0.045, +math.pi / 2, 0.0),
    DHRow(0.0, -math.pi / 2, 0.30),
    DHRow(0.0, +math.pi / 2, 0.0),
    DHRow(0.0, 0.0, WAM_D7),
)

WAM_NUM_JOINTS = 7
WAM_JOINT_NAMES = tuple(f"wam_joint_{i}" for i in range(1, 8))
WAM_LINK_NAMES = ("wam_base",) + tuple(f"wam_link_{i}" for i in range(1, 8))

#: Joint position limits (rad), manual values, except J4's upper limit: the manual says 3.1
#: but the common home pose uses q4 = 3.13, so we use 3.14 (as the public URDFs do).
WAM_LOWER_LIMITS = np.array([-2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0])
WAM_UPPER_LIMITS = np.array([2.6, 2.0, 2.8, 3.14, 1.24, 1.6, 3.0])

#: Joint speed limits (rad/s); conservative values in the range of the real WAM.
WAM_VELOCITY_LIMITS = np.array([2.0, 2.0, 2.5, 2.5, 3.0, 3.0, 3.0])

#: Actuator effort limits (N m); approximate peak joint torques.
WAM_EFFORT_LIMITS = np.array([60.0, 60.0, 30.0, 30.0, 10.0, 10.0, 5.0])

#: Link masses (kg), Barrett 2008 spec; index 0 is the base.
WAM_LINK_MASSES = np.array([10.0, 10.77, 3.87, 1.80, 2.17, 0.357, 0.409, 0.0755])

#: Home (stowed) pose. q2 = -2.0 sits on its joint limit, as on the real arm.
WAM_HOME_Q = np.array([0.0, -2.0, 0.0, 3.13, 0.0, 0.0, 0.0])

#: Yaw of the hand about the flange z axis. Choice: 0 (some models use pi).
HAND_MOUNT_YAW = 0.0

#: Offset of H along the flange z axis beyond DH frame 7. The spec's "hand mounts 0.06 m along
#: J7's z from the wrist centre" *is* d7 (frame 7 sits on the flange face), so this is 0.
HAND_MOUNT_OFFSET = 0.0

#: X_7H: pose of the hand frame H in the flange (DH frame 7 == wam_link_7 body) frame.
X_7H = poses.transform(poses.rotation_z(HAND_MOUNT_YAW), (0.0, 0.0, HAND_MOUNT_OFFSET))

#: X_B0: pose of DH frame 0 (shoulder) in the base body frame.
X_B0 = poses.transform(p=(0.0, 0.0, WAM_SHOULDER_HEIGHT))


def wam_link_poses(q) -> list[np.ndarray]:
    """Poses X_B,i of DH frames 0..7 in the base frame B for joint angles ``q`` (len 7)."""
    q = np.asarray(q, dtype=float).reshape(WAM_NUM_JOINTS)
    X = X_B0.copy()
    out = [X.copy()]
    for row, qi in zip(WAM_DH, q):
        X = X @ row.transform(qi)
        out.append(X.copy())
    return out


def wam_forward_kinematics(q) -> np.ndarray:
    """X_BH: pose (4x4) of the hand frame H in the WAM base frame for joint angles ``q``."""
    return wam_link_poses(q)[-1] @ X_7H


# --------------------------------------------------------------------------------------------
# BarrettHand BH8-280.
# --------------------------------------------------------------------------------------------

HAND_PALM_BODY = "bhand_palm"
PALM_RADIUS = 0.0445
#: Height of the palm surface above the mounting face (spec 79-80 mm).
PALM_SURFACE_Z = 0.080
#: Thickness of the binary palm pad (the top slice of the palm cylinder).
PAD_THICKNESS = 0.002
PALM_PAD_THICKNESS = 0.004

#: Spread axes of F1/F2 (parallel to z_H) pass through (SPREAD_AXIS_X[i], 0, SPREAD_AXIS_Z).
SPREAD_AXIS_X = {1: -0.025, 2: +0.025}
SPREAD_AXIS_Z = 0.0415
#: Knuckle length: spread axis to inner-link (J2) axis, radially.
KNUCKLE_LENGTH = 0.050
#: Height of every inner-link (J2) axis above the mounting face (spec 75.4; manual says 76).
INNER_AXIS_Z = 0.0754
#: F3's J2 axis is at y = +F3_AXIS_Y (parallel to x_H).
F3_AXIS_Y = 0.050

#: Inner link: J2 to J3 axis distance and envelope (overall length, width along the joint
#: axis, thickness across the palm-side/back faces).
INNER_LINK_LENGTH = 0.070
INNER_LINK_ENVELOPE = (0.092, 0.021, 0.025)  # (length, width, thickness)
INNER_LINK_OVERHANG = (0.092 - 0.070) / 2  # envelope beyond each joint axis

#: Fingertip: J3 axis to tip frame (Barrett DH), to the end of the body, thickness, width.
FINGERTIP_LENGTH = 0.050
FINGERTIP_REACH = 0.0585
FINGERTIP_THICKNESS = 0.019
FINGERTIP_WIDTH = 0.023
#: Fixed bend of the fingertip toward the palm side (spec: about 42 deg; sources 40-50).
FINGERTIP_BEND = math.radians(42.0)

#: Joint limits (rad).
SPREAD_LIMITS = (0.0, math.pi)
INNER_LIMITS = (0.0, 2.44)
TIP_LIMITS = (0.0, 0.84)
#: Coupling of the real hand (until the clutch breaks away): q_tip = q_inner / 3.
TIP_COUPLING_RATIO = 1.0 / 3.0

#: Effort (N m) and speed (rad/s) limits of the hand joints (approximate; BH closes in ~1 s). The
#: BarrettHand's worm drives are not back-drivable: a stopped finger holds its angle against the object.
#: The model gets that from stiff position servos with an effort limit well above the squeeze torque
#: (the executor sets the squeeze torque as kp * squeeze offset, about 2 N m).
SPREAD_EFFORT, INNER_EFFORT, TIP_EFFORT = 2.0, 6.0, 2.0
HAND_VELOCITY_LIMIT = 3.0

#: Masses (kg). Spec: one finger 179 g, base 664 g, total ~1.2 kg. A finger is split
#: knuckle / inner link / fingertip; F3's knuckle is fixed, so its mass is lumped on the palm.
KNUCKLE_MASS, INNER_LINK_MASS, FINGERTIP_MASS = 0.050, 0.080, 0.049
FINGER_MASS = KNUCKLE_MASS + INNER_LINK_MASS + FINGERTIP_MASS  # 0.179
PALM_MASS = 0.664 + KNUCKLE_MASS
HAND_MASS = PALM_MASS + 2 * FINGER_MASS + INNER_LINK_MASS + FINGERTIP_MASS  # 1.201

FINGERS = (1, 2, 3)
#: Direction of positive spread: +1 means F2 turns about +z_H, F1 about -z_H. Positive spread
#: swings F1 toward -x and F2 toward +x (away from each other); at pi/2 they oppose each
#: other along x, at pi both point to +y beside F3.
SPREAD_SIGN = {1: -1.0, 2: +1.0}


def knuckle_body(i: int) -> str:
    """Body name of finger i's knuckle (spread) link; F1/F2 only."""
    return f"f{i}_knuckle_link"


def inner_body(i: int) -> str:
    """Body name of finger i's inner (proximal) link."""
    return f"f{i}_inner_link"


def tip_body(i: int) -> str:
    """Body name of finger i's fingertip (distal) link."""
    return f"f{i}_tip_link"


def spread_joint(i: int) -> str:
    return f"f{i}_spread"


def inner_joint(i: int) -> str:
    return f"f{i}_inner"


def tip_joint(i: int) -> str:
    return f"f{i}_tip"


HAND_JOINT_NAMES = ("f1_spread", "f2_spread", "f1_inner", "f2_inner", "f3_inner",
                    "f1_tip", "f2_tip", "f3_tip")

#: Open pose of the hand (spread 0, all fingers straight out).
HAND_OPEN_Q = {name: 0.0 for name in HAND_JOINT_NAMES}

# Body frames of the finger links (all at zero joint angles):
#  * knuckle frame N (F1/F2): origin on the spread axis at z = SPREAD_AXIS_Z, x_N radially out
#    along the finger, z_N = z_H. At spread 0, x_N = -y_H, so R_HN = Rz(-pi/2).
#  * inner-link frame I: origin on the J2 axis, x_I along the link toward J3, z_I = J2 axis
#    (positive rotation closes), y_I = palm-side ("inside") normal; at zero y_I = z_H.
#  * fingertip frame T: origin on the J3 axis, same axes as I at q_tip = 0. The fingertip
#    centreline leaves J3 along (cos b, sin b, 0)_T with b = FINGERTIP_BEND.

#: X_HN for F1/F2 at spread 0.
X_HN = {i: poses.transform(poses.rotation_z(-math.pi / 2), (SPREAD_AXIS_X[i], 0.0, SPREAD_AXIS_Z)) for i in (1, 2)}
#: X_NI (F1/F2): J2 axis 50 mm out and INNER_AXIS_Z - SPREAD_AXIS_Z up; R_NI = Rx(pi/2).
X_NI = poses.transform(poses.rotation_x(math.pi / 2), (KNUCKLE_LENGTH, 0.0, INNER_AXIS_Z - SPREAD_AXIS_Z))
#: X_HI for F3 (fixed knuckle): x_I = +y_H, y_I = +z_H, z_I = +x_H.
X_HI3 = poses.transform(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
                  (0.0, F3_AXIS_Y, INNER_AXIS_Z))
#: X_IT: fingertip joint frame in the inner-link frame.
X_IT = poses.transform(p=(INNER_LINK_LENGTH, 0.0, 0.0))
#: Unit direction of the fingertip centreline and its palm-side normal, in T.
TIP_DIR_T = np.array([math.cos(FINGERTIP_BEND), math.sin(FINGERTIP_BEND), 0.0])
TIP_NORMAL_T = np.array([-math.sin(FINGERTIP_BEND), math.cos(FINGERTIP_BEND), 0.0])
#: X_T,tip: frame ``f{i}_tip_frame`` at the fingertip end (x along the centreline, y palm-side).
X_T_TIP = poses.transform(poses.rotation_z(FINGERTIP_BEND), FINGERTIP_LENGTH * TIP_DIR_T)
#: X_T,ft: the 6-axis F/T sensor site ``f{i}_ft_sensor`` on the J3 axis (axes as the tip frame).
X_T_FT = poses.transform(poses.rotation_z(FINGERTIP_BEND))


def hand_finger_poses(q: dict | None = None, finger: int = 3) -> dict[str, np.ndarray]:
    """Numpy kinematics of one finger: {'I': X_HI, 'T': X_HT, 'tip': X_H,tip} for joint dict q.

    ``q`` maps joint names to angles (missing -> 0). Used for documentation checks; Drake's FK
    of ``models/bhand.sdf`` must agree.
    """
    q = q or {}
    if finger in (1, 2):
        s = q.get(spread_joint(finger), 0.0)
        X_HI = X_HN[finger] @ poses.transform(poses.rotation_z(SPREAD_SIGN[finger] * s)) @ X_NI
    else:
        X_HI = X_HI3
    X_HI = X_HI @ poses.transform(poses.rotation_z(q.get(inner_joint(finger), 0.0)))
    X_HT = X_HI @ X_IT @ poses.transform(poses.rotation_z(q.get(tip_joint(finger), 0.0)))
    return {"I": X_HI, "T": X_HT, "tip": X_HT @ X_T_TIP}


# --------------------------------------------------------------------------------------------
# Geometry primitives (collision + visual) and inertia.
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Primitive:
    """A convex collision/visual primitive attached to a body.

    ``shape`` is "box" (size = (lx, ly, lz)), "cylinder" or "capsule" (size = (radius,
    length), axis along the primitive's z). ``X_BG`` is its pose in the body frame B.
    ``name`` is the collision geometry name: a sensor geometry name, or ``unsensed_*``.
    """

    name: str
    body: str
    shape: str
    size: tuple
    X_BG: np.ndarray = field(compare=False)
    color: tuple = (0.6, 0.6, 0.6, 1.0)

    def volume(self) -> float:
        if self.shape == "box":
            return float(np.prod(self.size))
        r, L = self.size
        v = math.pi * r * r * L
        return v + (4.0 / 3.0) * math.pi * r**3 if self.shape == "capsule" else v

    def unit_inertia_G(self) -> np.ndarray:
        """Rotational inertia per unit mass about the primitive's centre, in its frame G."""
        if self.shape == "box":
            x, y, z = self.size
            return np.diag([y * y + z * z, x * x + z * z, x * x + y * y]) / 12.0
        r, L = self.size
        if self.shape == "capsule":  # approximate as a cylinder of length L + 2r (conservative)
            L = L + 2 * r
        ixx = (3 * r * r + L * L) / 12.0
        return np.diag([ixx, ixx, r * r / 2.0])


def mass_properties(prims, mass: float) -> tuple[np.ndarray, np.ndarray]:
    """(p_BScm, I_BScm_B): COM and inertia about the COM of ``mass`` spread over ``prims``
    in proportion to volume (solid, uniform density)."""
    vols = np.array([p.volume() for p in prims])
    ms = mass * vols / vols.sum()
    com = sum(m * p.X_BG[:3, 3] for m, p in zip(ms, prims)) / mass
    I = np.zeros((3, 3))
    for m, p in zip(ms, prims):
        R = p.X_BG[:3, :3]
        d = p.X_BG[:3, 3] - com
        I += m * (R @ p.unit_inertia_G() @ R.T) + m * (d @ d * np.eye(3) - np.outer(d, d))
    return com, I


#: Coulomb friction (static = dynamic) of the hand (rubber-covered links) and of the arm.
HAND_FRICTION = 0.8
ARM_FRICTION = 0.5
#: Edge-length hint (m) for Drake's rigid hydroelastic meshes of cylinders and capsules.
HYDRO_RESOLUTION_HINT = 0.005

HAND_COLOR = (0.25, 0.25, 0.28, 1.0)
PAD_COLOR = (0.9, 0.55, 0.1, 1.0)
FT_COLOR = (0.2, 0.5, 0.9, 1.0)
ARM_COLOR = (0.85, 0.85, 0.87, 1.0)


def _hand_primitives() -> list[Primitive]:
    """All collision primitives of the hand, in their body frames."""
    L, W, T = INNER_LINK_ENVELOPE
    core_t = T - 2 * PAD_THICKNESS
    zc = PALM_SURFACE_Z - PALM_PAD_THICKNESS
    prims = [
        Primitive("unsensed_palm", HAND_PALM_BODY, "cylinder", (PALM_RADIUS, zc),
                  poses.transform(p=(0, 0, zc / 2)), HAND_COLOR),
        Primitive("palm_pad", HAND_PALM_BODY, "cylinder", (PALM_RADIUS, PALM_PAD_THICKNESS),
                  poses.transform(p=(0, 0, zc + PALM_PAD_THICKNESS / 2)), PAD_COLOR),
        # F3's fixed knuckle block, below its J2 axis at the +y rim of the palm.
        Primitive("unsensed_f3_knuckle", HAND_PALM_BODY, "box", (0.024, 0.022, 0.030),
                  poses.transform(p=(0, F3_AXIS_Y - 0.004, INNER_AXIS_Z - 0.020)), HAND_COLOR),
    ]
    for i in FINGERS:
        if i in (1, 2):
            # Knuckle: from the spread axis out to just past the J2 axis, below it.
            prims.append(Primitive(f"unsensed_f{i}_knuckle", knuckle_body(i), "box",
                                   (0.056, 0.024, 0.030), poses.transform(p=(0.030, 0, 0.014)),
                                   HAND_COLOR))
        b = inner_body(i)
        xc = INNER_LINK_LENGTH / 2
        prims += [
            Primitive(f"unsensed_f{i}_inner_link", b, "box", (L, core_t, W),
                      poses.transform(p=(xc, 0, 0)), HAND_COLOR),
            Primitive(f"f{i}_inner_pad", b, "box", (INNER_LINK_LENGTH, PAD_THICKNESS, W),
                      poses.transform(p=(xc, (core_t + PAD_THICKNESS) / 2, 0)), PAD_COLOR),
            Primitive(f"f{i}_back_pad", b, "box", (INNER_LINK_LENGTH, PAD_THICKNESS, W),
                      poses.transform(p=(xc, -(core_t + PAD_THICKNESS) / 2, 0)), PAD_COLOR),
        ]
        r = FINGERTIP_THICKNESS / 2
        box_len = FINGERTIP_REACH - r
        prims += [
            Primitive(f"f{i}_tip_ft", tip_body(i), "box",
                      (box_len, FINGERTIP_THICKNESS, FINGERTIP_WIDTH),
                      poses.transform(poses.rotation_z(FINGERTIP_BEND), box_len / 2 * TIP_DIR_T), FT_COLOR),
            # Rounded end: cylinder along the joint axis so the tip reaches FINGERTIP_REACH.
            Primitive(f"f{i}_tip_ft_end", tip_body(i), "cylinder", (r, FINGERTIP_WIDTH),
                      poses.transform(p=box_len * TIP_DIR_T), FT_COLOR),
        ]
    return prims


HAND_PRIMITIVES: tuple[Primitive, ...] = tuple(_hand_primitives())


def _wam_primitives() -> list[Primitive]:
    """Collision primitives of the WAM: written in the base frame at q = 0 (arm straight up,
    DH frames 2,4,6,7 aligned with the base), then re-expressed in each link's DH frame."""
    h = WAM_SHOULDER_HEIGHT
    ry = poses.transform(poses.rotation_x(math.pi / 2))  # cylinder axis along base y
    zc = lambda z, R=None: poses.transform(R, (0, 0, z))  # noqa: E731
    elbow_z = h + 0.55
    wrist_z = elbow_z + 0.30
    flange_t = 0.017
    spec = [  # (link index, name, shape, size, X_BG at q = 0)
        (0, "unsensed_wam_base", "box", (0.36, 0.28, 0.16), zc(0.08)),
        # Shoulder housing below the J2 axis; kept under z = 0.29 so the hand clears it at home.
        (1, "unsensed_wam_shoulder", "box", (0.28, 0.35, 0.13), zc(0.225)),
        (2, "unsensed_wam_shoulder_pitch", "cylinder", (0.07, 0.20), zc(h) @ ry),
        (3, "unsensed_wam_upper_arm", "cylinder", (0.0445, 0.59), zc(h + 0.295)),
        (3, "unsensed_wam_elbow", "box", (0.14, 0.13, 0.09), poses.transform(p=(0.045, 0, elbow_z))),
        (4, "unsensed_wam_forearm", "cylinder", (0.0445, 0.21), zc(elbow_z + 0.03 + 0.105)),
        (5, "unsensed_wam_wrist_yaw", "cylinder", (0.0425, 0.04), zc(wrist_z - 0.06 + 0.02)),
        (6, "unsensed_wam_wrist_pitch", "cylinder", (0.0425, 0.085), zc(wrist_z) @ ry),
        (7, "unsensed_wam_flange", "cylinder", (0.0445, flange_t),
         zc(wrist_z + WAM_D7 - flange_t / 2)),
    ]
    X0 = wam_link_poses(np.zeros(WAM_NUM_JOINTS))
    X0 = [np.eye(4)] + X0[1:]  # the base body frame is B itself
    return [Primitive(name, WAM_LINK_NAMES[k], shape, size, np.linalg.inv(X0[k]) @ X, ARM_COLOR)
            for k, name, shape, size, X in spec]


WAM_PRIMITIVES: tuple[Primitive, ...] = tuple(_wam_primitives())


# --------------------------------------------------------------------------------------------
# Sensor table.
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TactileSensor:
    """A tactile sensor of the hand.

    name:     sensor name (unique).
    kind:     "fingertip_ft" (6-axis F/T sensor, e.g. ATI Nano17, that senses contact on every
              collision geometry of its fingertip body and reports location + normal) or
              "pad" (binary contact pad covering exactly one collision geometry).
    body:     body name in model ``bhand``.
    geometry: names of the collision geometries the sensor covers (one for a pad).
    finger:   1, 2, 3, or None for the palm.
    p_BC:     pad centre in the body frame (for an F/T sensor: centre of the fingertip's
              palm-side face; the sensor site itself is frame ``f{i}_ft_sensor``).
    n_B:      outward unit normal of the pad in the body frame (F/T: palm-side face normal).
    """

    name: str
    kind: str
    body: str
    geometry: tuple[str, ...]
    finger: int | None
    p_BC: np.ndarray = field(compare=False)
    n_B: np.ndarray = field(compare=False)


def _sensor_table() -> list[TactileSensor]:
    L, W, T = INNER_LINK_ENVELOPE
    xc = INNER_LINK_LENGTH / 2
    table = [TactileSensor("palm_pad", "pad", HAND_PALM_BODY, ("palm_pad",), None,
                           np.array([0.0, 0.0, PALM_SURFACE_Z]), np.array([0.0, 0.0, 1.0]))]
    for i in FINGERS:
        table += [
            TactileSensor(f"f{i}_inner_pad", "pad", inner_body(i), (f"f{i}_inner_pad",), i,
                          np.array([xc, T / 2, 0.0]), np.array([0.0, 1.0, 0.0])),
            TactileSensor(f"f{i}_back_pad", "pad", inner_body(i), (f"f{i}_back_pad",), i,
                          np.array([xc, -T / 2, 0.0]), np.array([0.0, -1.0, 0.0])),
        ]
    for i in FINGERS:
        r = FINGERTIP_THICKNESS / 2
        mid = (FINGERTIP_REACH - r) / 2
        table.append(TactileSensor(
            f"f{i}_tip_ft", "fingertip_ft", tip_body(i), (f"f{i}_tip_ft", f"f{i}_tip_ft_end"), i,
            mid * TIP_DIR_T + r * TIP_NORMAL_T, TIP_NORMAL_T.copy()))
    return table


#: All tactile sensors of the hand: palm pad, inner/back pads of each inner link, and the
#: three fingertip F/T sensors.
SENSORS: tuple[TactileSensor, ...] = tuple(_sensor_table())


def sensor_by_name(name: str) -> TactileSensor:
    """Look up a sensor of :data:`SENSORS` by name."""
    for s in SENSORS:
        if s.name == name:
            return s
    raise KeyError(name)


def sensed_geometries() -> dict[tuple[str, str], TactileSensor]:
    """{(body, geometry name): sensor} for every sensed hand collision geometry."""
    return {(s.body, g): s for s in SENSORS for g in s.geometry}


def unsensed_geometries() -> list[tuple[str, str, str]]:
    """(model, body, geometry name) of every collision geometry with no sensor: palm
    cylinder, knuckles, inner-link cores (sides/ends) and every WAM link."""
    sensed = sensed_geometries()
    out = [("bhand", p.body, p.name) for p in HAND_PRIMITIVES if (p.body, p.name) not in sensed]
    out += [("wam7", p.body, p.name) for p in WAM_PRIMITIVES]
    return out


# --------------------------------------------------------------------------------------------
# Recommended PD gains for Drake's PD-controlled actuators (discrete SAP plant, dt = 2 ms,
# gravity off for the robot instances). Keys are joint names, values (kp, kd) in SI units
# (N m/rad, N m s/rad; N/m, N s/m for the gantry's prismatic joints). Measured step responses
# (see tests/test_robot_models.py): all overdamped (no overshoot > 0.5 %),
#  * hand: open -> fully closed (inner 2.44, tip 0.81) reaches 95 % in ~0.6 s; the response
#    is first order with tau = kd/kp = 0.2 s (finger inertia is tiny), so a step command
#    gives peak speeds ~12 rad/s: ramp the targets to respect HAND_VELOCITY_LIMIT;
#  * WAM (from home, 0.5 rad steps): 95 % in 0.2-0.6 s;
#  * gantry carrying the hand (0.1 m / 0.5 rad steps): 95 % in ~0.3 s.
# --------------------------------------------------------------------------------------------

HAND_PD_GAINS: dict[str, tuple[float, float]] = {
    **{f"f{i}_spread": (40.0, 2.0) for i in (1, 2)},
    **{f"f{i}_inner": (40.0, 2.0) for i in FINGERS},
    **{f"f{i}_tip": (20.0, 1.0) for i in FINGERS},
}
WAM_PD_GAINS: dict[str, tuple[float, float]] = {
    n: g for n, g in zip(WAM_JOINT_NAMES, [(400.0, 80.0), (400.0, 80.0), (200.0, 30.0),
                                          (200.0, 30.0), (30.0, 2.0), (30.0, 2.0), (10.0, 0.5)])
}
GANTRY_PD_GAINS: dict[str, tuple[float, float]] = {
    **{f"gantry_{a}": (20000.0, 600.0) for a in "xyz"},
    **{f"gantry_{a}": (20.0, 2.0) for a in ("yaw", "pitch", "roll")},
}

# --------------------------------------------------------------------------------------------
# Gantry (floating hand) and model files.
# --------------------------------------------------------------------------------------------

GANTRY_JOINT_NAMES = ("gantry_x", "gantry_y", "gantry_z", "gantry_yaw", "gantry_pitch",
                      "gantry_roll")
GANTRY_PRISMATIC_LIMIT = 2.0
GANTRY_REVOLUTE_LIMIT = 4 * math.pi
GANTRY_LINK_MASS = 0.05
GANTRY_EFFORT = {"prismatic": 200.0, "revolute": 20.0}
GANTRY_VELOCITY = {"prismatic": 2.0, "revolute": 6.0}


def gantry_pose(x, y, z, yaw, pitch, roll) -> np.ndarray:
    """X_WE of body ``gantry_end`` = translation(x, y, z) Rz(yaw) Ry(pitch) Rx(roll)."""
    return poses.transform(poses.rotation_z(yaw) @ poses.rotation_y(pitch) @ poses.rotation_x(roll), (x, y, z))


MODEL_FILES = ("bhand.sdf", "wam7.sdf", "hand_gantry.sdf", "package.xml")
MODELS_PACKAGE = "wrt_drake_models"


def models_dir() -> Path:
    """Absolute path of the ``models/`` folder (bundled package data; override: $WRT_DRAKE_MODELS)."""
    return resources.models_dir()


def model_path(name: str) -> Path:
    """Absolute path of a file in ``models/`` (e.g. ``model_path("bhand.sdf")``).

    Raises FileNotFoundError if it does not exist, ValueError for names outside models/.
    """
    d = models_dir()
    p = (d / name).resolve()
    if d != p and d not in p.parents:
        raise ValueError(f"{name!r} is outside {d}")
    if not p.is_file():
        raise FileNotFoundError(f"no model file {p} (run python -m wrt_drake.robot.generate_models)")
    return p
