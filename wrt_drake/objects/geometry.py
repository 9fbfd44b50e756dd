"""Solid geometry of an object: its watertight mesh in O, mass properties and convex collision pieces.

:func:`object_geometry` turns an :class:`~wrt_drake.objects.spec.ObjectSpec` into an
:class:`ObjectGeometry`:

* ``mesh`` -- the boolean union (manifold3d, through trimesh) of all pieces, posed in O;
* ``volume``, ``center_of_mass``, ``bounds`` and ``inertia`` (about the COM, in O's axes, for a uniform
  density giving ``mass_kg``);
* ``collision`` -- convex shapes for contact: primitives as they are, and each mesh piece either as its
  own convex hull (when it is convex to within 1 % of volume) or split by CoACD into convex parts,
  stored as OBJ files in the wrt_drake cache keyed by the mesh file's bytes and the parameters;
* ``visual`` -- the same primitives, and each mesh piece as one OBJ file.

User meshes are checked, never repaired: a mesh that cannot be read, is empty, has degenerate faces,
open edges, inconsistent winding or no positive volume raises :class:`BrokenMeshError`.
This module does not import pydrake.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import trimesh

from wrt_drake.cache import atomic_write_text, cache_key, cache_path
from wrt_drake import poses
from wrt_drake.objects.spec import ObjectSpec, ObjectSpecError, Piece

CIRCLE_SECTIONS = 64          # facets used to mesh cylinders and capsules
SPHERE_SUBDIVISIONS = 4       # icosphere level used to mesh spheres
CONVEX_VOLUME_SLACK = 0.01    # a mesh whose hull is within 1 % of its volume counts as convex
COACD_PARAMS = {"threshold": 0.05, "max_convex_hull": 32, "preprocess_mode": "off", "seed": 0}
LOWEST_POINT_TOLERANCE_M = 1e-3


class BrokenMeshError(ValueError):
    """A user mesh file cannot be used; the message names the file and the problem."""


@dataclass(frozen=True, eq=False)
class Shape:
    """A collision or visual shape: ``kind`` box|cylinder|sphere|capsule|mesh posed at ``X_OS`` in O.

    Sizes follow :class:`~wrt_drake.objects.spec.Piece`; a mesh shape names an OBJ ``file`` whose
    vertices are already scaled (metres, in the shape's own frame S). ``convex`` marks a mesh that is
    convex, so that Drake may treat it as such.
    """

    kind: str
    X_OS: np.ndarray
    name: str
    size_m: tuple[float, float, float] | None = None
    radius_m: float | None = None
    length_m: float | None = None
    file: Path | None = None
    convex: bool = True

    def trimesh(self) -> trimesh.Trimesh:
        """This shape as a triangle mesh posed in O."""
        if self.kind == "box":
            mesh = trimesh.creation.box(extents=self.size_m)
        elif self.kind == "cylinder":
            mesh = trimesh.creation.cylinder(radius=self.radius_m, height=self.length_m,
                                             sections=CIRCLE_SECTIONS)
        elif self.kind == "capsule":
            # hull of two end spheres: always a closed convex solid (trimesh's capsule can leave
            # seams open at small radii)
            ball = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=self.radius_m)
            ends = [ball.vertices + [0.0, 0.0, s * self.length_m / 2] for s in (-1.0, 1.0)]
            mesh = trimesh.convex.convex_hull(np.vstack(ends))
        elif self.kind == "sphere":
            mesh = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=self.radius_m)
        else:
            mesh = trimesh.load(self.file, force="mesh")
        mesh.apply_transform(self.X_OS)
        return mesh


@dataclass(frozen=True, eq=False)
class ObjectGeometry:
    """The solid an :class:`ObjectSpec` describes, in O (see the module docstring)."""

    spec: ObjectSpec
    mesh: trimesh.Trimesh
    X_O_authored: np.ndarray
    collision: tuple[Shape, ...]
    visual: tuple[Shape, ...]
    mass_kg: float
    volume: float
    center_of_mass: np.ndarray
    inertia: np.ndarray

    @property
    def bounds(self) -> np.ndarray:
        """Axis-aligned bounding box in O as [[xmin, ymin, zmin], [xmax, ymax, zmax]]."""
        return self.mesh.bounds

    @property
    def symmetry_axis_xy(self) -> np.ndarray:
        """Where the vertical axis of the spec's ``symmetry_order``-fold symmetry meets O's x-y plane: the
        centroid (a solid that turns into itself about an axis has its centroid on that axis)."""
        return np.asarray(self.center_of_mass[:2], dtype=float)

    def signed_distance(self, points_O: np.ndarray) -> np.ndarray:
        """Trimesh's signed distance of points in O to the surface: positive inside, negative outside."""
        return trimesh.proximity.signed_distance(self.mesh, np.atleast_2d(points_O))


# ----------------------------------------------------------------------------------------------
# User meshes.


def _file_bytes(path: Path) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as err:
        raise BrokenMeshError(f"{path}: cannot be read ({err.strerror or err})") from err


def load_user_mesh(path: Path, scale=(1.0, 1.0, 1.0)) -> trimesh.Trimesh:
    """Read an OBJ/STL file, scale it and check that it bounds a solid; raise BrokenMeshError if not."""
    path = Path(path)
    data = _file_bytes(path)
    kind = path.suffix.lower().lstrip(".")
    binary_stl = kind == "stl" and len(data) >= 84 and \
        len(data) == 84 + 50 * int.from_bytes(data[80:84], "little")
    if not binary_stl:
        try:
            data.decode("utf-8")
        except UnicodeDecodeError:
            raise BrokenMeshError(f"{path}: cannot be read: not a text {kind.upper()} file "
                                  "(binary garbage, or a binary STL of the wrong size)") from None
    try:
        mesh = trimesh.load(io.BytesIO(data), file_type=kind, force="mesh", process=False)
    except Exception as err:  # trimesh raises many kinds of errors for garbage input
        raise BrokenMeshError(f"{path}: cannot be read as a mesh ({type(err).__name__}: {err})") from err
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        raise BrokenMeshError(f"{path}: cannot be read as a mesh, or it is empty (no triangles)")
    if not np.all(np.isfinite(mesh.vertices)):
        raise BrokenMeshError(f"{path}: has non-finite vertex coordinates")
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    mesh.apply_scale(np.asarray(scale, dtype=float))
    check_solid(mesh, str(path))
    return mesh


def check_solid(mesh: trimesh.Trimesh, label: str) -> None:
    """Raise BrokenMeshError unless ``mesh`` is a closed, consistently wound, positive-volume solid."""
    scale = float(np.max(mesh.extents)) if len(mesh.vertices) else 0.0
    degenerate = int(np.count_nonzero(mesh.area_faces <= (1e-10 * scale) ** 2 + 1e-300))
    if degenerate:
        raise BrokenMeshError(f"{label}: has {degenerate} degenerate (zero-area) faces")
    edges = np.sort(mesh.edges, axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    open_edges = int(np.count_nonzero(counts == 1))
    if open_edges:
        raise BrokenMeshError(f"{label}: not watertight: {open_edges} open edges (boundary holes)")
    non_manifold = int(np.count_nonzero(counts > 2))
    if non_manifold:
        raise BrokenMeshError(f"{label}: not watertight: {non_manifold} edges shared by more than 2 faces")
    if not mesh.is_winding_consistent:
        raise BrokenMeshError(f"{label}: inconsistent winding (neighbouring faces point opposite ways)")
    if not mesh.volume > 0:
        raise BrokenMeshError(
            f"{label}: zero or negative volume ({mesh.volume:.3g} m^3; faces wound inward?)")


# ----------------------------------------------------------------------------------------------
# Convex parts of a mesh piece (cached).


def _write_parts(kind: str, key: str, parts: list[trimesh.Trimesh]) -> list[Path]:
    paths = []
    for i, part in enumerate(parts):
        path = cache_path(kind, f"{key}-{i:03d}", ".obj")
        atomic_write_text(path, trimesh.exchange.obj.export_obj(part, include_normals=False,
                                                                include_texture=False))
        paths.append(path)
    index = {"parts": [p.name for p in paths]}
    atomic_write_text(cache_path(kind, key, ".json"), json.dumps(index))  # written last: marks complete
    return paths


def _read_parts(kind: str, key: str) -> list[Path] | None:
    index = cache_path(kind, key, ".json")
    if not index.is_file():
        return None
    paths = [index.parent / name for name in json.loads(index.read_text())["parts"]]
    return paths if all(p.is_file() for p in paths) else None


def convex_parts(path: Path, scale=(1.0, 1.0, 1.0), params: dict | None = None) -> list[Path]:
    """OBJ files of convex parts whose union approximates the (scaled) mesh at ``path``, in its frame.

    A mesh that is already convex (its hull has at most 1 % more volume) is its own hull; otherwise CoACD
    splits it. Results are cached under ``convex/`` keyed by the file's bytes, the scale and ``params``.
    """
    params = dict(COACD_PARAMS if params is None else params)
    key = cache_key("convex-parts-v1", _file_bytes(path), list(map(float, scale)), params,
                    CONVEX_VOLUME_SLACK)
    cached = _read_parts("convex", key)
    if cached is not None:
        return cached
    mesh = load_user_mesh(path, scale)
    hull = mesh.convex_hull
    if hull.volume <= (1.0 + CONVEX_VOLUME_SLACK) * mesh.volume:
        parts = [hull]
    else:
        import coacd  # imported lazily: it is slow to load and only needed here

        coacd.set_log_level("error")
        result = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)), **params)
        parts = [trimesh.Trimesh(v, f).convex_hull for v, f in result]
    return _write_parts("convex", key, parts)


def visual_mesh_file(path: Path, scale=(1.0, 1.0, 1.0)) -> Path:
    """The scaled mesh at ``path`` as a cached OBJ file (Drake renders OBJ; the source may be STL)."""
    key = cache_key("visual-mesh-v1", _file_bytes(path), list(map(float, scale)))
    cached = _read_parts("visual", key)
    if cached is not None:
        return cached[0]
    return _write_parts("visual", key, [load_user_mesh(path, scale)])[0]


# ----------------------------------------------------------------------------------------------
# Building the geometry.


def _authored_shapes(piece: Piece, index: int) -> tuple[list[Shape], list[Shape]]:
    """Collision and visual shapes for one piece, posed in the authored frame (before resting)."""
    name = piece.name or f"{piece.kind}_{index}"
    X = piece.pose.matrix()
    if piece.kind != "mesh":
        shape = Shape(piece.kind, X, name, piece.size_m, piece.radius_m, piece.length_m)
        return [shape], [shape]
    collision = [Shape("mesh", X, f"{name}_part{i}", file=f)
                 for i, f in enumerate(convex_parts(piece.file, piece.scale))]
    visual = [Shape("mesh", X, name, file=visual_mesh_file(piece.file, piece.scale), convex=False)]
    return collision, visual


def _piece_mesh(piece: Piece, index: int) -> trimesh.Trimesh:
    """One piece as an exact (not convexified) triangle mesh in the authored frame."""
    if piece.kind == "mesh":
        return load_user_mesh(piece.file, piece.scale).apply_transform(piece.pose.matrix())
    return _authored_shapes(piece, index)[0][0].trimesh()


def _resting_transform(spec: ObjectSpec, mesh: trimesh.Trimesh) -> np.ndarray:
    """X_O_authored: rotate by ``resting.rpy_deg``, then put the lowest point at z=0 and centre x, y."""
    X = np.eye(4)
    if spec.resting is None:
        low = float(mesh.bounds[0, 2])
        if abs(low) > LOWEST_POINT_TOLERANCE_M:
            raise ObjectSpecError(
                f"{spec.source.name if spec.source else spec.name}: pieces: the lowest point is at "
                f"z = {low:.4f} m, not 0; move the pieces or add a `resting:` block to place them")
        return X
    X[:3, :3] = poses.rotation_rpy(*np.radians(spec.resting.rpy_deg))
    turned = mesh.copy().apply_transform(X)
    centre = turned.center_mass if spec.resting.origin == "centroid" else turned.bounds.mean(axis=0)
    X[:3, 3] = [-centre[0], -centre[1], -turned.bounds[0, 2]]
    return X


def build_geometry(spec: ObjectSpec) -> ObjectGeometry:
    """Compute the :class:`ObjectGeometry` of ``spec`` (uncached; see :func:`object_geometry`)."""
    label = spec.source.name if spec.source else spec.name
    meshes = [_piece_mesh(p, i) for i, p in enumerate(spec.pieces)]
    union = meshes[0] if len(meshes) == 1 else trimesh.boolean.union(meshes, engine="manifold")
    if not union.is_watertight or union.volume <= 0:
        raise ObjectSpecError(f"{label}: pieces: their union is not a closed solid")
    if union.body_count != 1:
        raise ObjectSpecError(f"{label}: pieces: they form {union.body_count} separate solids; "
                              "every piece must overlap another")
    X = _resting_transform(spec, union)
    union.apply_transform(X)
    collision, visual = [], []
    for i, piece in enumerate(spec.pieces):
        c, v = _authored_shapes(piece, i)
        collision += [Shape(s.kind, X @ s.X_OS, s.name, s.size_m, s.radius_m, s.length_m, s.file, s.convex)
                      for s in c]
        visual += [Shape(s.kind, X @ s.X_OS, s.name, s.size_m, s.radius_m, s.length_m, s.file, s.convex)
                   for s in v]
    if spec.symmetry_order > 1:
        _check_symmetry(union, spec.symmetry_order, label)
    volume = float(union.volume)
    inertia = np.asarray(union.moment_inertia) * (spec.mass_kg / float(union.mass))
    inertia[np.abs(inertia) < 1e-9 * np.abs(inertia).max()] = 0.0  # round-off in symmetric objects
    return ObjectGeometry(spec=spec, mesh=union, X_O_authored=X, collision=tuple(collision),
                          visual=tuple(visual), mass_kg=spec.mass_kg, volume=volume,
                          center_of_mass=np.asarray(union.center_mass, dtype=float),
                          inertia=0.5 * (inertia + inertia.T))


#: How far (m) a surface point turned by a declared symmetry may land from the surface.
SYMMETRY_TOLERANCE_M = 1e-4
SYMMETRY_SAMPLES = 2000


def _check_symmetry(mesh: trimesh.Trimesh, order: int, label: str) -> None:
    """Raise ObjectSpecError unless turning the solid by ``360/order`` deg about the vertical axis through its
    centroid maps its surface onto itself: surface samples (fixed seed) turned so must lie on the surface.
    That is enough: the turn is a rigid motion, so a surface carried into itself is carried onto itself.
    Only the solid is checked: collision pieces inside it (the toblerone's three pads, which are placed
    symmetrically) touch the table only and are the author's to place."""
    points = trimesh.sample.sample_surface(mesh, SYMMETRY_SAMPLES, seed=0)[0]
    axis = np.asarray(mesh.center_mass, dtype=float)
    turn = poses.rotation_z(2.0 * np.pi / order)
    turned = (points - axis) @ turn.T + axis
    distance = trimesh.proximity.closest_point(mesh, turned)[1]
    worst = float(np.max(distance))
    if worst > SYMMETRY_TOLERANCE_M:
        raise ObjectSpecError(
            f"{label}: symmetry_order: {order}: turning the solid by {360.0 / order:.4g} deg about the vertical "
            f"axis through its centroid moves surface points up to {worst * 1000:.1f} mm off its surface; "
            "it is not that symmetric (drop symmetry_order or fix the pieces)")


def object_geometry(spec: ObjectSpec) -> ObjectGeometry:
    """Memoised :func:`build_geometry` (specs are frozen and hashable; keyed on the cache folder too,
    since mesh shapes name files inside it)."""
    return _memoised(spec, os.environ.get("WRT_DRAKE_CACHE", ""))


@lru_cache(maxsize=32)
def _memoised(spec: ObjectSpec, cache_env: str) -> ObjectGeometry:
    return build_geometry(spec)
