"""The WRT set ``T`` of an object: its goal WRT, then information and re-orientation WRTs.

The paper (section IV) uses three kinds of world relative trajectories per object:

1. the goal WRT ``tau*`` (from the object's goal grasp, :func:`wrt_drake.task.object_goal.goal_wrt`);
2. *information* WRTs that touch surfaces the goal grasp does not touch, and sweep through space so that a
   first contact happens even when the pose uncertainty is high (5 cm / 30 deg);
3. *re-orientation* WRTs that grasp the object from above and turn it about its centre of mass, so that a
   goal WRT that is kinematically infeasible at the current orientation becomes feasible.

:func:`wrt_set` returns ``[tau*, *hand-written]`` when ``models/wrts/NAME.yaml`` exists, else
``[tau*, *default_info_wrts(...)]`` generated from the object's bounding box (for a user's own object).

WRT file schema (strict: an unknown key, a missing key or a bad value raises :class:`WrtFileError` naming
the file and the key path, e.g. ``box.yaml: wrts[1].waypoints[0].xyz: unknown key``)::

    object: box                      # optional; must equal the object's name when given
    wrts:
      - name: end_touch_minus_x      # unique within the file, not "goal"
        kind: info                   # info | reorient
        description: palm on the -x end face; informs x
        spread_deg: 0                # finger spread held during the motion, in [0, 180]
        preshape_deg: 0              # inner-joint angle of every finger during the motion, in [0, 140]
        reorientation_angle_deg: 30  # reorient only (required there, forbidden for info): turn about +z_O
        robots: [floating, wam]      # optional (default both): the robots this WRT is used on
        waypoints:                   # hand poses X_OH in the object frame O, at least two
          - {xyz_m: [-0.40, 0, 0.35], rpy_deg: [0, 90, 0]}
          - {xyz_m: [-0.40, 0, 0.05], rpy_deg: [0, 90, 0]}
          - {xyz_m: [-0.15, 0, 0.05], rpy_deg: [0, 90, 0]}

Rotations use Drake's RPY convention ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

Hand-frame facts the WRTs rely on (H: origin at the mounting face, +z the palm normal / approach):

* the palm surface is at ``z_H = PALM_Z_M`` (0.080 m) and is a disc of radius ``PALM_RADIUS_M`` (45 mm);
* open fingers (preshape 0) spread ``+-FINGER_REACH_M`` (~0.157 m) along ``y_H`` (F3 on +y, F1/F2 on -y at
  spread 0) and their tips lead the palm by ``FINGER_LEAD_M`` (~3 cm) along ``z_H``;
* a *touch* with palm normal ``a`` (the approach, a unit vector in O) onto a face point ``p`` ends with the
  palm ``overshoot`` beyond the nominal face, i.e. ``p_H = p - (PALM_Z_M - overshoot) a``, and starts
  ``standoff`` before it, ``p_H = p - (PALM_Z_M + standoff) a``. The guarded move stops at the first sensed
  contact, so an object found anywhere between ``-standoff + FINGER_LEAD_M`` and ``+overshoot`` of its
  nominal face position along ``a`` is touched; sideways the palm disc and the open fingers sweep a band
  ``2 FINGER_REACH_M`` wide along ``y_H``, which is what makes a touch find a displaced object.
* horizontal touches first go to a *high* waypoint above the stand-off (``high_z``) in their final
  orientation, then descend vertically behind the face: the transit from the common start pose (palm down,
  0.4 m high, 0.3 m toward -x) turns the hand far above the object, so the open fingers never sweep through
  it or the table; the palm centre height is kept >= ``PALM_RADIUS_M + TABLE_CLEARANCE_M``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from wrt_drake import poses, resources
from wrt_drake.scenario import ROBOTS
from wrt_drake.objects.spec import ObjectSpec
from wrt_drake.task.object_goal import goal_wrt
from wrt_drake.task.wrt import GOAL, INFO, REORIENT, WorldRelativeTrajectory
from wrt_drake.typed_yaml import ConfigError, load_dataclass

PALM_Z_M = 0.080
PALM_RADIUS_M = 0.045
FINGER_REACH_M = 0.157
FINGER_LEAD_M = 0.03
TABLE_CLEARANCE_M = 0.012
#: Default sweep: start this far before the nominal face (beyond the 3 cm fingertip lead, so a 5 cm
#: nearer object is not struck during the descent) and end this far past it (a 5 cm farther one is found).
DEFAULT_STANDOFF_M = 0.10
DEFAULT_OVERSHOOT_M = 0.06
DEFAULT_HIGH_Z_M = 0.40


class WrtFileError(ConfigError):
    """A WRT file (models/wrts/NAME.yaml) is malformed; the message names the file and the key path."""


def wrt_dir() -> Path:
    """The folder of the hand-written WRT files (``models/wrts``, bundled package data)."""
    return resources.models_dir() / "wrts"


# ----------------------------------------------------------------------------------------------
# The file schema (strict, via wrt_drake.typed_yaml).

def _finite(value) -> str | None:
    return None if math.isfinite(value) else "must be finite"


def _finite_vec(values) -> str | None:
    return None if all(math.isfinite(v) for v in values) else "must be finite"


def _in_range(lo: float, hi: float):
    def check(value: float) -> str | None:
        if not math.isfinite(value) or not lo <= value <= hi:
            return f"must be within [{lo:g}, {hi:g}]"
        return None
    return check


def _nonempty(value: str) -> str | None:
    return None if value.strip() else "must be a non-empty string"


def _robots(values: list[str]) -> str | None:
    unknown = [v for v in values if v not in ROBOTS]
    if unknown or not values:
        return f"must list robots from {', '.join(ROBOTS)}" + (f"; unknown: {', '.join(unknown)}" if unknown else "")
    return None


def _name(value: str) -> str | None:
    if not value.strip() or any(c.isspace() for c in value):
        return "must be a non-empty name without spaces"
    if value == "goal":
        return "'goal' is reserved for the goal WRT"
    return None


@dataclass(frozen=True)
class WaypointSpec:
    """One hand pose X_OH: position (m) and Drake roll-pitch-yaw (deg) of H in O."""

    xyz_m: tuple[float, float, float] = field(metadata={"check": _finite_vec})
    rpy_deg: tuple[float, float, float] = field(metadata={"check": _finite_vec})

    def matrix(self) -> np.ndarray:
        return poses.transform(poses.rotation_rpy(*np.radians(self.rpy_deg)), np.asarray(self.xyz_m))


@dataclass(frozen=True)
class WrtSpec:
    """One hand-written WRT."""

    name: str = field(metadata={"check": _name})
    kind: str = field(metadata={"choices": (INFO, REORIENT)})
    waypoints: list[WaypointSpec] = field(metadata={"check": lambda w: None if len(w) >= 2
                                                    else "needs at least two waypoints"})
    description: str = field(metadata={"check": _nonempty})
    spread_deg: float = field(default=0.0, metadata={"check": _in_range(0.0, 180.0)})
    preshape_deg: float = field(default=0.0, metadata={"check": _in_range(0.0, 140.0)})
    reorientation_angle_deg: float | None = field(default=None, metadata={"check": _in_range(-180.0, 180.0)})
    robots: list[str] = field(default_factory=lambda: list(ROBOTS), metadata={"check": _robots})


@dataclass(frozen=True)
class WrtFile:
    """A models/wrts/NAME.yaml document."""

    wrts: list[WrtSpec] = field(metadata={"check": lambda w: None if w else "must list at least one WRT"})
    object: str | None = None


def _to_wrt(spec: WrtSpec) -> WorldRelativeTrajectory:
    return WorldRelativeTrajectory(
        name=spec.name, kind=spec.kind, X_OH=np.stack([w.matrix() for w in spec.waypoints]),
        spread=math.radians(spec.spread_deg), preshape_inner=math.radians(spec.preshape_deg),
        description=spec.description.strip(),
        reorientation_angle=math.radians(spec.reorientation_angle_deg or 0.0))


def load_wrt_file(path: Path | str, object_name: str | None = None,
                  robot: str | None = None) -> list[WorldRelativeTrajectory]:
    """The WRTs of a WRT file, checked strictly (see the module docstring for the schema); with ``robot``,
    only those whose ``robots`` list it."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise WrtFileError(f"{path.name}: not valid YAML: {error}") from None
    try:
        document = load_dataclass(WrtFile, data, where=path.name)
    except ConfigError as error:
        raise WrtFileError(str(error)) from None
    if object_name is not None and document.object is not None and document.object != object_name:
        raise WrtFileError(f"{path.name}: object: is {document.object!r}, but the file is used for "
                           f"{object_name!r}")
    seen = set()
    for i, spec in enumerate(document.wrts):
        where = f"{path.name}: wrts[{i}]"
        if spec.name in seen:
            raise WrtFileError(f"{where}.name: duplicate WRT name {spec.name!r}")
        seen.add(spec.name)
        if spec.kind == REORIENT and spec.reorientation_angle_deg is None:
            raise WrtFileError(f"{where}.reorientation_angle_deg: required for a reorient WRT")
        if spec.kind == INFO and spec.reorientation_angle_deg is not None:
            raise WrtFileError(f"{where}.reorientation_angle_deg: only allowed for a reorient WRT")
    return [_to_wrt(spec) for spec in document.wrts if robot is None or robot in spec.robots]


# ----------------------------------------------------------------------------------------------
# Building blocks for touches.

def hand_rotation(approach_O, finger_axis_O) -> np.ndarray:
    """R_OH with ``z_H`` along ``approach_O`` (palm normal) and ``y_H`` along the part of ``finger_axis_O``
    orthogonal to it (the line the open fingers spread along: F3 toward +y_H)."""
    z = np.asarray(approach_O, dtype=float)
    z = z / np.linalg.norm(z)
    y = np.asarray(finger_axis_O, dtype=float)
    y = y - z * (y @ z)
    y = y / np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


def touch_waypoints(face_point_O, approach_O, finger_axis_O, *, standoff: float = DEFAULT_STANDOFF_M,
                    overshoot: float = DEFAULT_OVERSHOOT_M, high_z: float | None = DEFAULT_HIGH_Z_M,
                    via_O=()) -> np.ndarray:
    """Hand waypoints (K, 4, 4) of a palm-first touch of the face point ``face_point_O`` along ``approach_O``.

    Final pose: palm ``overshoot`` past the face, ``p_H = p - (PALM_Z_M - overshoot) a``; stand-off:
    ``p_H = p - (PALM_Z_M + standoff) a``. If ``high_z`` is given and above the stand-off, a first waypoint
    right above the stand-off at height ``high_z`` makes the hand turn high and descend behind the face.
    ``via_O``: positions passed through before that, in the final orientation (e.g. straight up from the start
    pose, so the transit to a far-side face passes high over a tall object).
    """
    R = hand_rotation(approach_O, finger_axis_O)
    a = R[:, 2]
    p = np.asarray(face_point_O, dtype=float)
    final = p - (PALM_Z_M - overshoot) * a
    start = p - (PALM_Z_M + standoff) * a
    points = [start, final]
    if high_z is not None and high_z > start[2] + 1e-6:
        points.insert(0, np.array([start[0], start[1], high_z]))
    points = [np.asarray(v, dtype=float) for v in via_O] + points
    return np.stack([poses.transform(R, q) for q in points])


def touch_wrt(name: str, face_point_O, approach_O, finger_axis_O, description: str, *,
              spread: float = 0.0, preshape_inner: float = 0.0, **kwargs) -> WorldRelativeTrajectory:
    """An information WRT built by :func:`touch_waypoints`."""
    return WorldRelativeTrajectory(name=name, kind=INFO,
                                   X_OH=touch_waypoints(face_point_O, approach_O, finger_axis_O, **kwargs),
                                   spread=spread, preshape_inner=preshape_inner, description=description)


# ----------------------------------------------------------------------------------------------
# The default information set of an object without a WRT file.

def _goal_touched_normals(spec: ObjectSpec) -> list[np.ndarray]:
    """Horizontal outward normals (in O) of the bounding-box faces the goal grasp touches: the face the palm
    meets (outward normal ``-z_H``) and the two the fingers close on (``+-y_H``), projected on the table."""
    R = spec.goal_grasp.X_OH()[:3, :3]
    normals = []
    for v in (-R[:, 2], R[:, 1], -R[:, 1]):
        h = np.array([v[0], v[1], 0.0])
        if np.linalg.norm(h) > 0.5:
            normals.append(h / np.linalg.norm(h))
    return normals


def default_info_wrts(spec: ObjectSpec, geometry, minimum: int = 2) -> list[WorldRelativeTrajectory]:
    """Information WRTs generated from the object's axis-aligned bounding box ``[lo, hi]`` in O.

    * For each vertical side face (outward normal ``n`` in {-x, +x, -y, +y}) whose normal is not within 45
      deg of a face the goal grasp touches (:func:`_goal_touched_normals`): a palm-first horizontal touch of
      the face centre at mid height (clamped so the palm disc clears the table by ``TABLE_CLEARANCE_M``),
      approach ``-n``, the fingers spread horizontally along the face (``y_H`` horizontal, ``x_H = -z_O``).
      It informs the displacement along ``n``; the fingers closing round the object afterwards add the
      perpendicular direction and, on flat faces, the orientation.
    * Side faces are used robot side first (-x, then +-y, then +x: the WAM's base is toward -x). The hand
      turns at ``max(0.40, top + 0.30)`` m; a +x (far-side) touch first rises straight up 0.3 m behind the
      object's -x side, so the turning hand is never carried over the object (the open fingers reach
      ~0.16 m from the palm axis and would strike a tall object's top).
    * If fewer than ``minimum`` faces are left, the touched faces nearest the robot are added as well, and a
      top-down touch (palm down onto the top face's centre, fingers along ``y_O``) completes the set: it
      stops on the top and then closes the fingers on the sides.

    Each sweep starts ``DEFAULT_STANDOFF_M`` before the nominal face and ends ``DEFAULT_OVERSHOOT_M`` past
    it, so a first contact happens for displacements of ~5 cm along the approach; the palm disc (45 mm) and
    the open fingers (+-0.157 m along the face) cover sideways displacements and 30 deg turns of faces
    narrower than ~0.2 m.
    """
    lo, hi = np.asarray(geometry.bounds, dtype=float)
    centre = (lo + hi) / 2
    z_mid = max(centre[2], PALM_RADIUS_M + TABLE_CLEARANCE_M)
    touched = _goal_touched_normals(spec)
    faces = [("minus_x", np.array([-1.0, 0, 0])), ("minus_y", np.array([0, -1.0, 0])),
             ("plus_y", np.array([0, 1.0, 0])), ("plus_x", np.array([1.0, 0, 0]))]

    def face_point(n):
        p = centre.copy()
        p[2] = z_mid
        axis = int(np.argmax(np.abs(n)))
        p[axis] = hi[axis] if n[axis] > 0 else lo[axis]
        return p

    # Turn the hand well above the object's top; a far-side (+x) face is reached by first rising straight up
    # over the robot's side of the object (the common start pose is ~0.3 m toward -x), so the transit does
    # not carry the turning hand over the object.
    high_z = max(DEFAULT_HIGH_Z_M, hi[2] + 0.30)

    def side(label, n):
        finger_axis = np.array([-n[1], n[0], 0.0])
        via = [[lo[0] - 0.30, centre[1], high_z]] if n[0] > 0.5 else []
        return touch_wrt(f"side_touch_{label}", face_point(n), -n, finger_axis, high_z=high_z, via_O=via,
                         description=
                         f"palm-first touch of the {label.replace('_', ' ')} face at mid height "
                         f"(z = {z_mid:.3f} m), sweeping toward the object; informs the displacement along "
                         f"{label.split('_')[1]}, and the fingers closing round it the rest")

    free = [(label, n) for label, n in faces if all(n @ t < math.cos(math.radians(45)) for t in touched)]
    wrts = [side(label, n) for label, n in free]
    if len(wrts) < minimum:
        for label, n in faces:
            if len(wrts) >= minimum - 1:
                break
            if (label, n) not in [(lb, nn) for lb, nn in free] and label != "plus_x":
                wrts.append(side(label, n))
        top = np.array([centre[0], centre[1], hi[2]])
        wrts.append(touch_wrt("top_touch", top, [0, 0, -1.0], [0, 1.0, 0],
                              "palm-first touch of the top face from above, then the fingers close on the "
                              "sides; informs x, y and the orientation of the sides",
                              overshoot=min(DEFAULT_OVERSHOOT_M, hi[2] - FINGER_LEAD_M - 0.02),
                              high_z=None))
    return wrts


# ----------------------------------------------------------------------------------------------

def wrt_set(spec: ObjectSpec, geometry=None, robot: str = "floating") -> list[WorldRelativeTrajectory]:
    """``T`` for the object and the robot: the goal WRT first, then the hand-written WRTs of
    ``models/wrts/NAME.yaml`` for that robot if that file exists, else :func:`default_info_wrts` from
    ``geometry`` (its ObjectGeometry; built from ``spec`` when not given). On a robot the object names a finger
    speed for (:meth:`~wrt_drake.objects.spec.ObjectSpec.finger_speed_on`), every WRT closes its fingers at it."""
    if robot not in ROBOTS:
        raise ValueError(f"unknown robot {robot!r}; choose from {', '.join(ROBOTS)}")
    path = wrt_dir() / f"{spec.name}.yaml"
    if path.is_file():
        others = load_wrt_file(path, spec.name, robot)
    else:
        if geometry is None:
            from wrt_drake.objects.geometry import object_geometry
            geometry = object_geometry(spec)
        others = default_info_wrts(spec, geometry)
    speed = spec.finger_speed_on(robot)
    if speed is not None:
        others = [dataclasses.replace(wrt, finger_speed_rad_s=speed) for wrt in others]
    wrts = [goal_wrt(spec, robot), *others]
    assert wrts[0].kind == GOAL
    return wrts
