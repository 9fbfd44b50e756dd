"""Object descriptions: typed dataclasses read from YAML by the strict loader :mod:`wrt_drake.typed_yaml`.

An object file (``models/objects/NAME.yaml``) lists the primitive pieces the object is made of, all
posed in the object frame O (origin on the table top below the object's natural centre, +z up), its
mass and friction, and its goal grasp: the hand pose X_OH at which closing the BarrettHand holds it.

The schema (units SI unless a key says ``_deg``; every number must be finite)::

    name: can                      # required; letters, digits, '_' or '-', starting with a letter
    description: ...               # required, non-empty text
    why: ...                       # optional: why this object is in the set
    mass_kg: 0.37                  # required, > 0
    friction: 0.8                  # optional (default 0.8), > 0
    hydroelastic_modulus_pa: 1e7   # optional (default 1e7), > 0
    wam_finger_speed_rad_s: 1.0    # optional (default: the execution's finger_speed_rad_s), > 0: how fast the
                                   #   WAM's fingers close on this object and open again (every WRT of it)
    rotational_symmetry: false     # optional: true if theta does not matter (a can)
    symmetry_order: 1              # optional: n if turning it by 360/n deg about the vertical axis
                                   #   through its centroid gives the same solid (a Toblerone: 3)
    resting:                       # optional: how to put it down (see Resting)
      rpy_deg: [0, 0, 0]           #   optional, default [0, 0, 0]
      origin: bbox                 #   optional: bbox (default) or centroid
    pieces:                        # required, non-empty; each piece's pose: xyz_m, rpy_deg (optional)
      - {kind: box, size_m: [x, y, z], name: ..., xyz_m: [...], rpy_deg: [...]}
      - {kind: cylinder, radius_m: r, length_m: l}    # capsule: the same keys
      - {kind: sphere, radius_m: r}
      - {kind: mesh, file: meshes/thing.obj, scale: 0.001}  # OBJ or STL, relative to the YAML file;
                                                             # scale: one factor or [sx, sy, sz], > 0
    goal_grasp:                    # required: the hand pose X_OH, as xyz_m and rpy_deg
      xyz_m: [...]
      rpy_deg: [...]
      spread_deg: 0                # optional, within [0, 180]
      approach: {direction: [0, 0, 1], distance_m: 0.10}   # optional; direction (in H) non-zero
      tolerance: {x_m: ..., y_m: ..., theta_deg: ...}      # required, each > 0
      wam_backoff_m: 0.003         # optional (default 0), >= 0: the WAM's grasp stops this far back along
                                   #   the palm normal (see GoalGrasp.wam_backoff_m)
      wam_approach: {direction: [1, 0, 1], distance_m: 0.042, rise_m: 0.12}  # optional: the WAM's approach
                                   #   instead of ``approach``, from rise_m (>= 0, default 0) straight above its
                                   #   start (see GoalGrasp.wam_approach); the floating hand keeps ``approach``

An object may also have fitted motion parameters (the stay/bump transition model of its estimator), in a
file of their own beside the object file's folder: ``models/motion/NAME.yaml`` for a bundled object (see
:mod:`wrt_drake.objects.motion`); :func:`parse_object` reads it into ``ObjectSpec.motion`` (None without one). Likewise a measured success map of its goal grasp,
``models/goal_maps/NAME.npz`` measured on the floating hand, is read into ``ObjectSpec.success_map``, and one measured on
another robot, ``models/goal_maps/NAME.ROBOT.npz`` (the WAM's: ``NAME.wam.npz``), into
``ObjectSpec.robot_success_maps`` (see :mod:`wrt_drake.objects.goal_map`).

Each kind of piece allows only its own size keys. The loader is strict on purpose: an unknown key, a
missing required key or a bad value raises :class:`ObjectSpecError` naming the file and the key path,
e.g. ``can.yaml: pieces[1].radius_m: must be > 0, got -0.01``, so a typo never silently becomes a
default. This module does not import pydrake.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml

from wrt_drake import poses, resources
from wrt_drake.objects.goal_map import DEFAULT_ROBOT, GoalMapError, load_goal_maps
from wrt_drake.objects.motion import ObjectMotion, motion_path
from wrt_drake.objects.success_map import SuccessMap
from wrt_drake.typed_yaml import (
    ConfigError,
    FiniteFloat,
    NonNegativeFloat,
    PositiveFloat,
    PositiveVec3,
    Text,
    Transform,
    Vec3,
    load_dataclass,
    non_empty,
    within,
)

PRIMITIVE_KINDS = ("box", "cylinder", "sphere", "capsule")
PIECE_KINDS = PRIMITIVE_KINDS + ("mesh",)
MESH_SUFFIXES = (".obj", ".stl")
ORIGIN_MODES = ("bbox", "centroid")


class ObjectSpecError(ConfigError):
    """An object file is malformed; the message names the file and the key path."""


class UnknownObjectError(KeyError):
    """No object of that name in models/objects; the message lists the available names."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


def object_dir() -> Path:
    """The folder holding the bundled object files (``models/objects``, bundled package data)."""
    return resources.models_dir() / "objects"


# ----------------------------------------------------------------------------------------------
# Checks and value types of the schema.


def _object_name(value: str) -> str | None:
    if re.fullmatch(r"[A-Za-z][A-Za-z0-9_\-]*", value):
        return None
    return "must be letters, digits, '_' or '-' starting with a letter"


def _non_zero(vector: tuple[float, ...]) -> str | None:
    return None if float(np.linalg.norm(vector)) >= 1e-9 else "must be a non-zero vector"


def _unit(vector: tuple[float, ...]) -> tuple[float, ...]:
    norm = float(np.linalg.norm(vector))
    return tuple(float(v) / norm for v in vector)


def _mesh_file(path: Path) -> str | None:
    return None if path.suffix.lower() in MESH_SUFFIXES else "must be an OBJ or STL file"


def _per_axis(scale: float | tuple[float, float, float]) -> tuple[float, float, float]:
    return scale if isinstance(scale, tuple) else (scale,) * 3


def _symmetry_order(order: int) -> str | None:
    return None if 1 <= order <= 12 else "must be a whole number of turns from 1 (no symmetry) to 12"


#: The object's name (also its Drake model instance name).
_Name = Annotated[str, Transform(str.strip), non_empty, _object_name]
#: A mesh scale: one factor for all axes or one per axis, each > 0; stored per axis.
_Scale = Annotated[PositiveVec3 | PositiveFloat, Transform(_per_axis)]
#: Read from YAML keys that sit next to the owner's own keys (``xyz_m``, ``rpy_deg``).
_INLINE = {"inline": True}


# ----------------------------------------------------------------------------------------------
# Rigid transforms (Drake / SDFormat roll-pitch-yaw convention: R = Rz(yaw) Ry(pitch) Rx(roll)).


@dataclass(frozen=True)
class Pose:
    """A pose given in YAML as ``xyz_m`` (metres) and ``rpy_deg`` (degrees, Drake's RPY convention)."""

    xyz_m: Vec3 = (0.0, 0.0, 0.0)
    rpy_deg: Vec3 = (0.0, 0.0, 0.0)

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous transform."""
        t = np.eye(4)
        t[:3, :3] = poses.rotation_rpy(*np.radians(self.rpy_deg))
        t[:3, 3] = self.xyz_m
        return t


# ----------------------------------------------------------------------------------------------
# The spec dataclasses.


@dataclass(frozen=True)
class Piece:
    """One primitive in O. Sizes used per kind:

    * box: ``size_m`` (full extents x, y, z)
    * cylinder, capsule: ``radius_m``, ``length_m`` (along the piece's z; a capsule's length excludes
      its hemispherical caps, as in SDFormat)
    * sphere: ``radius_m``
    * mesh: ``file`` (absolute path to an OBJ/STL) and ``scale`` (per-axis factors applied to the file)

    In YAML a piece is one of the ``_*Entry`` schemas below (picked by ``kind``), which allow only the
    keys of that kind.
    """

    kind: str
    pose: Pose = Pose()
    name: str | None = None
    size_m: tuple[float, float, float] | None = None
    radius_m: float | None = None
    length_m: float | None = None
    file: Path | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True, kw_only=True)
class _PieceEntry:
    """The keys every piece allows: an optional ``name`` and its pose (``xyz_m``, ``rpy_deg``)."""

    name: Text | None = None
    pose: Pose = field(default=Pose(), metadata=_INLINE)

    def piece(self) -> Piece:
        return Piece(**{f.name: getattr(self, f.name) for f in dataclasses.fields(self)})


@dataclass(frozen=True, kw_only=True)
class _BoxEntry(_PieceEntry):
    kind: Literal["box"]
    size_m: PositiveVec3


@dataclass(frozen=True, kw_only=True)
class _SphereEntry(_PieceEntry):
    kind: Literal["sphere"]
    radius_m: PositiveFloat


@dataclass(frozen=True, kw_only=True)
class _RodEntry(_PieceEntry):
    kind: Literal["cylinder", "capsule"]
    radius_m: PositiveFloat
    length_m: PositiveFloat


@dataclass(frozen=True, kw_only=True)
class _MeshEntry(_PieceEntry):
    kind: Literal["mesh"]
    file: Annotated[Path, _mesh_file]  # resolved against the YAML file's folder
    scale: _Scale = (1.0, 1.0, 1.0)


def _pieces(entries: tuple[_PieceEntry, ...]) -> tuple[Piece, ...]:
    return tuple(entry.piece() for entry in entries)


#: How ``pieces`` is read: a non-empty list of entries, each picked by its ``kind``.
_PIECES = Annotated[tuple[_BoxEntry | _RodEntry | _SphereEntry | _MeshEntry, ...], non_empty, Transform(_pieces)]


@dataclass(frozen=True)
class Resting:
    """How to put the object down: rotate everything by ``rpy_deg``, then shift so its lowest point is at
    z = 0 and its x, y centre (bounding-box centre or centroid, per ``origin``) is on O's z axis."""

    rpy_deg: Vec3 = (0.0, 0.0, 0.0)
    origin: Text = field(default="bbox", metadata={"choices": ORIGIN_MODES})


@dataclass(frozen=True)
class Approach:
    """The goal WRT's final straight move: along ``direction`` (a unit vector in H; YAML may give any
    non-zero vector, which is normalised) over ``distance_m`` (>= 0)."""

    direction: Annotated[Vec3, _non_zero, Transform(_unit)] = (0.0, 0.0, 1.0)
    distance_m: NonNegativeFloat = 0.10


@dataclass(frozen=True)
class WamApproach(Approach):
    """The WAM's own goal approach: :class:`Approach`, entered from ``rise_m`` (>= 0) straight above its start
    (along +z_O): the hand comes down vertically to the approach's start, then moves along ``direction``."""

    rise_m: NonNegativeFloat = 0.0


@dataclass(frozen=True)
class Tolerance:
    """Half-widths of the goal region of the planar hand-object offset (theta ignored if symmetric), > 0."""

    x_m: PositiveFloat
    y_m: PositiveFloat
    theta_deg: PositiveFloat


@dataclass(frozen=True)
class Displacement:
    """A planar grasp displacement (x, y in the object frame; theta about its z axis)."""

    x_m: FiniteFloat = 0.0
    y_m: FiniteFloat = 0.0
    theta_deg: FiniteFloat = 0.0


@dataclass(frozen=True)
class OffsetTolerance(Tolerance):
    """``W_G``: half-widths about ``center`` (default zero), a displacement of the grasp, and a ``shape``:
    ``box``, ``ellipsoid`` or ``diamond`` (the unit ball of the inf-, 2- or 1-norm of the offsets from the
    centre divided by the half-widths; see :class:`wrt_drake.task.goal.GoalRegion`)."""

    center: Displacement = Displacement()
    shape: Text = field(default="box", metadata={"choices": ("box", "ellipsoid", "diamond")})


@dataclass(frozen=True)
class GoalGrasp:
    """The hand pose X_OH that holds the object once the fingers close, and how it is reached.

    In YAML the pose is given by ``xyz_m`` and ``rpy_deg`` directly in ``goal_grasp``."""

    pose: Pose = field(metadata=_INLINE)
    tolerance: Tolerance
    spread_deg: Annotated[FiniteFloat, within(0.0, 180.0)] = 0.0
    approach: Approach = Approach()
    #: ``W_G`` as a box: how far the object may sit from where the goal WRT is instantiated (the displacement
    #: of the grasp, in O) and still be grasped inside ``tolerance`` and held; what the risk counts as a
    #: success. ``tolerance`` judges the grasp that results. Calibrate it with ``wrt-drake calibrate-goal``;
    #: absent, ``tolerance`` itself. Its ``center`` lets the box be lopsided (a guarded approach forgives an
    #: object further away more than one nearer).
    offset_tolerance: OffsetTolerance | None = None
    #: How far the WAM's grasp stops short of ``pose`` along the palm normal (m, >= 0; default 0, the same
    #: grasp on both robots): ``X_OH_wam = X_OH T(0, 0, -wam_backoff_m)``, the palm moved back along -z_H.
    #: The gantry puts the hand within 0.1 mm of a commanded pose; the WAM's position-controlled joints
    #: within about 2 mm (the arm overshoots the end of the approach by ~2 mm along it and settles over
    #: ~0.3 s, the wrist gives under the fingers' forces), so a grasp whose fingertips sweep close past a
    #: surface needs that clearance on the arm. ``tolerance`` still judges the grasp about ``pose``.
    wam_backoff_m: NonNegativeFloat = 0.0
    #: The goal WRT's approach on the WAM, when it differs from ``approach`` (absent: ``approach`` on both
    #: robots). The arm cannot put the hand everywhere the gantry can: with an object 10 cm nearer the base
    #: straight ahead, a side grasp's stand-off 10.6 cm back and 10.6 cm up folds the arm past its wrist's
    #: reach, though the grasp itself is reached; a short approach (3 cm back and up) entered from straight
    #: above (``rise_m``) is. The floating hand's goal WRT, and so its recorded episodes, never see this key.
    wam_approach: WamApproach | None = None

    def approach_on(self, robot: str = "floating") -> Approach:
        """The approach the goal WRT ends with on ``robot``: ``wam_approach`` on the WAM when given, else
        ``approach``."""
        return self.wam_approach if robot == "wam" and self.wam_approach is not None else self.approach

    def X_OH(self, robot: str = "floating") -> np.ndarray:
        """The grasp pose as a 4x4 transform (hand frame H in object frame O) on ``robot``: ``pose``, backed
        off along the palm normal by ``wam_backoff_m`` on the WAM."""
        x = self.pose.matrix()
        if robot == "wam" and self.wam_backoff_m > 0.0:
            x[:3, 3] -= x[:3, 2] * self.wam_backoff_m
        return x

    def X_OH_start(self, robot: str = "floating") -> np.ndarray:
        """Where the goal WRT starts on ``robot``: :meth:`X_OH` moved back by ``distance_m`` against the
        direction of :meth:`approach_on` (``p_start = p - R_OH d distance_m``, ``d`` the unit direction in H)."""
        x = self.X_OH(robot)
        approach = self.approach_on(robot)
        d = np.asarray(approach.direction, dtype=float)
        x[:3, 3] -= x[:3, :3] @ d * approach.distance_m
        return x


@dataclass(frozen=True)
class ObjectSpec:
    """Everything a YAML object file says, with units in SI and paths resolved (schema: module docstring)."""

    name: _Name
    description: Text
    pieces: tuple[Piece, ...] = field(metadata={"load_as": _PIECES})
    mass_kg: PositiveFloat
    goal_grasp: GoalGrasp
    why: Text | None = None
    resting: Resting | None = None
    rotational_symmetry: bool = False
    symmetry_order: int = field(default=1, metadata={"check": _symmetry_order})
    friction: PositiveFloat = 0.8
    hydroelastic_modulus_pa: PositiveFloat = 1.0e7
    #: How fast the WAM closes and opens its fingers in every WRT of this object (rad/s), or None for the
    #: execution's ``finger_speed_rad_s`` (:meth:`finger_speed_on`). An execution setting, not part of the solid.
    wam_finger_speed_rad_s: PositiveFloat | None = field(default=None, compare=False)
    source: Path | None = field(default=None, compare=False, metadata={"yaml": False})
    #: The fitted motion parameters (``motion/NAME.yaml``, see :mod:`wrt_drake.objects.motion`), or None.
    #: Not part of the solid: two specs differing only here compare equal (and share their geometry).
    motion: ObjectMotion | None = field(default=None, compare=False, metadata={"yaml": False})
    #: The measured success map of the goal grasp on the floating hand (``goal_maps/NAME.npz``, see
    #: :mod:`wrt_drake.objects.goal_map`), or None. Not part of the solid either.
    success_map: SuccessMap | None = field(default=None, compare=False, metadata={"yaml": False})
    #: The success maps measured on the other robots, by robot (``goal_maps/NAME.ROBOT.npz``: ``"wam"`` for the
    #: WAM's ``NAME.wam.npz``); only the robots that have one. Which map a robot's goal set uses:
    #: :func:`wrt_drake.task.object_goal.goal_success_map`.
    robot_success_maps: dict[str, SuccessMap] = field(default_factory=dict, compare=False,
                                                      metadata={"yaml": False})

    def finger_speed_on(self, robot: str) -> float | None:
        """The finger speed (rad/s) of this object's WRTs on ``robot``: ``wam_finger_speed_rad_s`` on the WAM,
        else None (the execution's ``finger_speed_rad_s``)."""
        return self.wam_finger_speed_rad_s if robot == "wam" else None

    @property
    def has_mesh(self) -> bool:
        """True if any piece comes from a mesh file."""
        return any(p.kind == "mesh" for p in self.pieces)


# ----------------------------------------------------------------------------------------------
# Loading.


def parse_object(data: Any, source: Path) -> ObjectSpec:
    """Build an :class:`ObjectSpec` from already-parsed YAML ``data`` read from ``source``; relative mesh
    paths are resolved against ``source``'s folder."""
    try:
        spec = load_dataclass(ObjectSpec, data, where=source.name, base_dir=source.parent)
    except ConfigError as error:
        raise ObjectSpecError(str(error)) from None
    if spec.rotational_symmetry and spec.symmetry_order > 1:
        raise ObjectSpecError(f"{source.name}: symmetry_order: {spec.symmetry_order} with rotational_symmetry: "
                              "true; every turn is already a symmetry, drop symmetry_order")
    try:
        maps = load_goal_maps(source, spec.name)
    except GoalMapError as error:
        raise ObjectSpecError(str(error)) from None
    return dataclasses.replace(spec, source=source, motion=load_motion(motion_path(source, spec.name), spec.name),
                               success_map=maps.pop(DEFAULT_ROBOT, None), robot_success_maps=maps)


def load_motion(path: Path, name: str) -> ObjectMotion | None:
    """The motion file at ``path`` for the object ``name`` (None if there is none); a malformed one, or one of
    another object, raises :class:`ObjectSpecError` naming the file."""
    if not path.is_file():
        return None
    where = f"{path.parent.name}/{path.name}"
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ObjectSpecError(f"{where}: not valid YAML: {err}") from err
    try:
        motion = load_dataclass(ObjectMotion, data, where=where)
    except ConfigError as error:
        raise ObjectSpecError(str(error)) from None
    if motion.object != name:
        raise ObjectSpecError(f"{where}: object: {motion.object!r} is not the object {name!r} it sits beside")
    return dataclasses.replace(motion, source=path)


def load_object(name_or_path: str | Path) -> ObjectSpec:
    """Load an object by bundled name (``models/objects/NAME.yaml``) or by the path of a YAML file."""
    text = str(name_or_path)
    looks_like_path = isinstance(name_or_path, Path) or text.endswith((".yaml", ".yml")) or "/" in text
    if looks_like_path:
        path = Path(name_or_path).expanduser().resolve()
        if not path.is_file():
            raise ObjectSpecError(f"{path}: no such object file")
    else:
        path = object_dir() / f"{text}.yaml"
        if not path.is_file():
            raise UnknownObjectError(
                f"unknown object {text!r}; available: {', '.join(list_objects()) or '(none)'}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ObjectSpecError(f"{path.name}: not valid YAML: {err}") from err
    return parse_object(data, path)


def list_objects() -> list[str]:
    """Names of the bundled objects (the YAML files directly in models/objects), sorted."""
    return sorted(p.stem for p in object_dir().glob("*.yaml"))
