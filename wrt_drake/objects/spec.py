"""Object descriptions: typed dataclasses read from YAML by a strict loader.

An object file (``models/objects/NAME.yaml``) lists the primitive pieces the object is made of, all
posed in the object frame O (origin on the table top below the object's natural centre, +z up), its
mass and friction, and its goal grasp: the hand pose X_OH at which closing the BarrettHand holds it.

The loader is strict on purpose: an unknown key, a missing required key or a bad value raises
:class:`ObjectSpecError` naming the file and the key path, e.g. ``can.yaml: pieces[1].radius_m: must
be > 0``, so a typo never silently becomes a default. This module does not import pydrake.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wrt_drake import poses
import yaml

PRIMITIVE_KINDS = ("box", "cylinder", "sphere", "capsule")
PIECE_KINDS = PRIMITIVE_KINDS + ("mesh",)
MESH_SUFFIXES = (".obj", ".stl")
ORIGIN_MODES = ("bbox", "centroid")


class ObjectSpecError(ValueError):
    """An object file is malformed; the message names the file and the key path."""


class UnknownObjectError(KeyError):
    """No object of that name in models/objects; the message lists the available names."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


def object_dir() -> Path:
    """The folder holding the bundled object files (``<repo>/models/objects``)."""
    return Path(__file__).resolve().parents[2] / "models" / "objects"


# ----------------------------------------------------------------------------------------------
# Rigid transforms (Drake / SDFormat roll-pitch-yaw convention: R = Rz(yaw) Ry(pitch) Rx(roll)).


@dataclass(frozen=True)
class Pose:
    """A pose given in YAML as ``xyz_m`` (metres) and ``rpy_deg`` (degrees, Drake's RPY convention)."""

    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)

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
    """

    kind: str
    pose: Pose = Pose()
    name: str | None = None
    size_m: tuple[float, float, float] | None = None
    radius_m: float | None = None
    length_m: float | None = None
    file: Path | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Resting:
    """How to put the object down: rotate everything by ``rpy_deg``, then shift so its lowest point is at
    z = 0 and its x, y centre (bounding-box centre or centroid, per ``origin``) is on O's z axis."""

    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    origin: str = "bbox"


@dataclass(frozen=True)
class Approach:
    """The goal WRT's final straight move: along ``direction`` (a unit vector in H) over ``distance_m``."""

    direction: tuple[float, float, float] = (0.0, 0.0, 1.0)
    distance_m: float = 0.10


@dataclass(frozen=True)
class Tolerance:
    """Half-widths of the goal region of the planar hand-object offset (theta ignored if symmetric)."""

    x_m: float
    y_m: float
    theta_deg: float


@dataclass(frozen=True)
class GoalGrasp:
    """The hand pose X_OH that holds the object once the fingers close, and how it is reached."""

    pose: Pose
    tolerance: Tolerance
    spread_deg: float = 0.0
    approach: Approach = Approach()

    def X_OH(self) -> np.ndarray:
        """The grasp pose as a 4x4 transform (hand frame H in object frame O)."""
        return self.pose.matrix()

    def X_OH_start(self) -> np.ndarray:
        """Where the goal WRT starts: X_OH moved back by ``distance_m`` against the approach direction."""
        x = self.X_OH()
        d = np.asarray(self.approach.direction, dtype=float)
        x[:3, 3] -= x[:3, :3] @ d * self.approach.distance_m
        return x


@dataclass(frozen=True)
class ObjectSpec:
    """Everything a YAML object file says, with units in SI and paths resolved."""

    name: str
    description: str
    pieces: tuple[Piece, ...]
    mass_kg: float
    goal_grasp: GoalGrasp
    why: str | None = None
    resting: Resting | None = None
    rotational_symmetry: bool = False
    friction: float = 0.8
    hydroelastic_modulus_pa: float = 1.0e7
    source: Path | None = field(default=None, compare=False)

    @property
    def has_mesh(self) -> bool:
        """True if any piece comes from a mesh file."""
        return any(p.kind == "mesh" for p in self.pieces)


# ----------------------------------------------------------------------------------------------
# The strict reader.


class _Node:
    """A YAML mapping plus its key path, handing out typed values and remembering which keys were read."""

    def __init__(self, data: Any, path: str, file: str):
        self.file, self.path = file, path
        if not isinstance(data, dict):
            self.fail(path, f"must be a mapping, got {type(data).__name__}")
        self.data = data
        self.used: set[str] = set()

    def fail(self, key_path: str, message: str) -> None:
        raise ObjectSpecError(f"{self.file}: {key_path or '<top>'}: {message}")

    def sub(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def raw(self, key: str, required: bool) -> Any:
        self.used.add(key)
        if key not in self.data:
            if required:
                self.fail(self.sub(key), "missing required key")
            return None
        return self.data[key]

    def number(self, key: str, default: float | None = None, *, required: bool = False,
               positive: bool = False, nonneg: bool = False) -> float | None:
        value = self.raw(key, required)
        if value is None:
            return default
        return _check_number(value, self.sub(key), self, positive=positive, nonneg=nonneg)

    def vec3(self, key: str, default=None, *, required: bool = False, positive: bool = False):
        value = self.raw(key, required)
        if value is None:
            return default
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            self.fail(self.sub(key), f"must be a list of 3 numbers, got {value!r}")
        return tuple(_check_number(v, f"{self.sub(key)}[{i}]", self, positive=positive)
                     for i, v in enumerate(value))

    def text(self, key: str, default: str | None = None, *, required: bool = False) -> str | None:
        value = self.raw(key, required)
        if value is None:
            return default
        if not isinstance(value, str) or not value.strip():
            self.fail(self.sub(key), f"must be a non-empty string, got {value!r}")
        return value.strip()

    def choice(self, key: str, options: tuple[str, ...], default: str | None = None, *,
               required: bool = False) -> str | None:
        value = self.text(key, default, required=required)
        if value is not None and value not in options:
            self.fail(self.sub(key), f"must be one of {', '.join(options)}; got {value!r}")
        return value

    def flag(self, key: str, default: bool) -> bool:
        value = self.raw(key, False)
        if value is None:
            return default
        if not isinstance(value, bool):
            self.fail(self.sub(key), f"must be true or false, got {value!r}")
        return value

    def child(self, key: str, *, required: bool = False) -> "_Node | None":
        value = self.raw(key, required)
        return None if value is None else _Node(value, self.sub(key), self.file)

    def done(self) -> None:
        """Reject any key that no reader asked for."""
        extra = sorted(str(k) for k in self.data if k not in self.used)
        if extra:
            allowed = ", ".join(sorted(self.used))
            self.fail(self.sub(extra[0]), f"unknown key (allowed here: {allowed})")


def _check_number(value: Any, key_path: str, node: _Node, *, positive=False, nonneg=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        node.fail(key_path, f"must be a finite number, got {value!r}")
    if positive and value <= 0:
        node.fail(key_path, f"must be > 0, got {value!r}")
    if nonneg and value < 0:
        node.fail(key_path, f"must be >= 0, got {value!r}")
    return float(value)


def _read_pose(node: _Node) -> Pose:
    return Pose(node.vec3("xyz_m", (0.0, 0.0, 0.0)), node.vec3("rpy_deg", (0.0, 0.0, 0.0)))


def _read_piece(node: _Node, folder: Path) -> Piece:
    kind = node.choice("kind", PIECE_KINDS, required=True)
    common = dict(kind=kind, pose=_read_pose(node), name=node.text("name"))
    if kind == "box":
        piece = Piece(size_m=node.vec3("size_m", required=True, positive=True), **common)
    elif kind == "sphere":
        piece = Piece(radius_m=node.number("radius_m", required=True, positive=True), **common)
    elif kind in ("cylinder", "capsule"):
        piece = Piece(radius_m=node.number("radius_m", required=True, positive=True),
                      length_m=node.number("length_m", required=True, positive=True), **common)
    else:
        rel = node.text("file", required=True)
        path = Path(rel).expanduser()
        path = (path if path.is_absolute() else folder / path).resolve()
        if path.suffix.lower() not in MESH_SUFFIXES:
            node.fail(node.sub("file"), f"must be an OBJ or STL file, got {rel!r}")
        raw_scale = node.raw("scale", False)
        if raw_scale is None:
            scale = (1.0, 1.0, 1.0)
        elif isinstance(raw_scale, (list, tuple)):
            scale = node.vec3("scale", positive=True)
        else:
            scale = (_check_number(raw_scale, node.sub("scale"), node, positive=True),) * 3
        piece = Piece(file=path, scale=scale, **common)
    node.done()
    return piece


def _read_goal(node: _Node) -> GoalGrasp:
    pose = _read_pose(node)
    spread = node.number("spread_deg", 0.0)
    if not 0.0 <= spread <= 180.0:
        node.fail(node.sub("spread_deg"), f"must be within [0, 180], got {spread!r}")
    approach = Approach()
    a = node.child("approach")
    if a is not None:
        direction = a.vec3("direction", approach.direction)
        norm = float(np.linalg.norm(direction))
        if norm < 1e-9:
            a.fail(a.sub("direction"), "must be a non-zero vector")
        approach = Approach(tuple(float(v) / norm for v in direction),
                            a.number("distance_m", approach.distance_m, nonneg=True))
        a.done()
    t = node.child("tolerance", required=True)
    tolerance = Tolerance(t.number("x_m", required=True, positive=True),
                          t.number("y_m", required=True, positive=True),
                          t.number("theta_deg", required=True, positive=True))
    t.done()
    node.done()
    return GoalGrasp(pose=pose, tolerance=tolerance, spread_deg=spread, approach=approach)


def parse_object(data: Any, source: Path) -> ObjectSpec:
    """Build an :class:`ObjectSpec` from already-parsed YAML ``data`` read from ``source``."""
    top = _Node(data, "", source.name)
    name = top.text("name", required=True)
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_\-]*", name):
        top.fail("name", f"must be letters, digits, '_' or '-' starting with a letter, got {name!r}")
    raw_pieces = top.raw("pieces", True)
    if not isinstance(raw_pieces, list) or not raw_pieces:
        top.fail("pieces", "must be a non-empty list")
    pieces = tuple(_read_piece(_Node(p, f"pieces[{i}]", top.file), source.parent)
                   for i, p in enumerate(raw_pieces))
    resting = None
    r = top.child("resting")
    if r is not None:
        resting = Resting(r.vec3("rpy_deg", (0.0, 0.0, 0.0)), r.choice("origin", ORIGIN_MODES, "bbox"))
        r.done()
    spec = ObjectSpec(
        name=name,
        description=top.text("description", required=True),
        why=top.text("why"),
        pieces=pieces,
        mass_kg=top.number("mass_kg", required=True, positive=True),
        resting=resting,
        rotational_symmetry=top.flag("rotational_symmetry", False),
        friction=top.number("friction", 0.8, positive=True),
        hydroelastic_modulus_pa=top.number("hydroelastic_modulus_pa", 1.0e7, positive=True),
        goal_grasp=_read_goal(top.child("goal_grasp", required=True)),
        source=source,
    )
    top.done()
    return spec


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
