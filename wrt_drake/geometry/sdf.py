"""Signed-distance grid phi_O of an object's solid, sampled on a regular lattice in its frame O.

phi_O(p_O) is the signed distance (m) from the point p_O to the object's surface: negative inside,
positive outside, |grad phi_O| = 1 almost everywhere. :func:`signed_distance_grid` samples it exactly
(libigl's point-mesh distance, sign by the generalised winding number, see
:func:`build_signed_distance_grid`) at the nodes p_O(i, j, k) = origin + h (i, j, k) of a box that covers the object's bounds
plus ``margin`` on every side, and caches the samples on disk (``$WRT_DRAKE_CACHE/sdf/<key>.npz``,
keyed by the mesh's vertex and face bytes, the spacing and the margin).

Between nodes, :class:`SignedDistanceGrid` interpolates trilinearly. Its error against the exact
phi_O is O(h^2 kappa) near smooth surfaces (kappa = curvature) and at most about h/2 at creases of
phi_O (medial axes, e.g. the centre line of a thin capsule). Beyond the box the value is extended as
phi(p) = phi(c) + |p - c| with c the point of the box nearest to p, which stays positive and grows
with the distance (an upper bound of the true distance, fine for a likelihood that is ~0 there).

The unit outward normal n_O(p) of the nearest face is grad phi / |grad phi| of the trilinear field
(where that gradient vanishes -- only at isolated points on medial axes -- the central-difference
gradient at the nearest node is used instead, and +z as a last resort). Beyond the box,
n_O(p) = (p - s) / |p - s| with s = c - phi(c) n_O(c) the estimated nearest surface point.

The kernels here are numba functions, reused by :mod:`wrt_drake.geometry.penetration`.
"""

from __future__ import annotations

import io
import math
import time
from dataclasses import dataclass
from functools import cached_property

import numba as nb
import numpy as np

from wrt_drake.cache import atomic_write_bytes, cache_key, cache_path, computing

DEFAULT_SPACING_M = 0.002          # 2 mm lattice
DEFAULT_MARGIN_M = 0.05            # the lattice covers the bounds + 5 cm on every side
MAX_ADAPTIVE_NODES = 6_000_000     # spacing=None: coarsen beyond this many nodes (24 MB of float32)
THIN_FEATURE_FRACTION = 1.0 / 3.0  # spacing=None: never coarser than a third of the thinnest piece
_CHUNK = 400_000                   # query points per libigl call (bounds peak memory)
_SDF_CACHE_VERSION = "sdf-grid-v2"


# ----------------------------------------------------------------------------------------------
# Numba kernels: trilinear value and gradient at one point.


@nb.njit(cache=True, inline="always")
def _locate(u, n):
    """Clamp the lattice coordinate u to [0, n-1]; return (cell index in [0, n-2], fraction, excess)."""
    excess = 0.0
    if u < 0.0:
        excess = -u
        u = 0.0
    elif u > n - 1:
        excess = u - (n - 1)
        u = float(n - 1)
    i = int(u)
    if i > n - 2:
        i = n - 2
    return i, u - i, excess


@nb.njit(cache=True)
def sample_distance(values, ox, oy, oz, h, qx, qy, qz):
    """phi(q) of the trilinear field (extended beyond the box by the distance to it)."""
    nx, ny, nz = values.shape
    inv = 1.0 / h
    i, fx, ex = _locate((qx - ox) * inv, nx)
    j, fy, ey = _locate((qy - oy) * inv, ny)
    k, fz, ez = _locate((qz - oz) * inv, nz)
    c00 = values[i, j, k] * (1.0 - fx) + values[i + 1, j, k] * fx
    c10 = values[i, j + 1, k] * (1.0 - fx) + values[i + 1, j + 1, k] * fx
    c01 = values[i, j, k + 1] * (1.0 - fx) + values[i + 1, j, k + 1] * fx
    c11 = values[i, j + 1, k + 1] * (1.0 - fx) + values[i + 1, j + 1, k + 1] * fx
    c0 = c00 * (1.0 - fy) + c10 * fy
    c1 = c01 * (1.0 - fy) + c11 * fy
    d = c0 * (1.0 - fz) + c1 * fz
    if ex > 0.0 or ey > 0.0 or ez > 0.0:
        d += h * math.sqrt(ex * ex + ey * ey + ez * ez)
    return d


@nb.njit(cache=True)
def _inside_gradient(values, ox, oy, oz, h, qx, qy, qz):
    """(phi, dphi/dx, dphi/dy, dphi/dz) of the trilinear field at q clamped into the box."""
    nx, ny, nz = values.shape
    inv = 1.0 / h
    i, fx, _ = _locate((qx - ox) * inv, nx)
    j, fy, _ = _locate((qy - oy) * inv, ny)
    k, fz, _ = _locate((qz - oz) * inv, nz)
    v000 = values[i, j, k]
    v100 = values[i + 1, j, k]
    v010 = values[i, j + 1, k]
    v110 = values[i + 1, j + 1, k]
    v001 = values[i, j, k + 1]
    v101 = values[i + 1, j, k + 1]
    v011 = values[i, j + 1, k + 1]
    v111 = values[i + 1, j + 1, k + 1]
    gx = ((v100 - v000) * (1 - fy) * (1 - fz) + (v110 - v010) * fy * (1 - fz)
          + (v101 - v001) * (1 - fy) * fz + (v111 - v011) * fy * fz) * inv
    gy = ((v010 - v000) * (1 - fx) * (1 - fz) + (v110 - v100) * fx * (1 - fz)
          + (v011 - v001) * (1 - fx) * fz + (v111 - v101) * fx * fz) * inv
    gz = ((v001 - v000) * (1 - fx) * (1 - fy) + (v101 - v100) * fx * (1 - fy)
          + (v011 - v010) * (1 - fx) * fy + (v111 - v110) * fx * fy) * inv
    c0 = (v000 * (1 - fx) + v100 * fx) * (1 - fy) + (v010 * (1 - fx) + v110 * fx) * fy
    c1 = (v001 * (1 - fx) + v101 * fx) * (1 - fy) + (v011 * (1 - fx) + v111 * fx) * fy
    d = c0 * (1 - fz) + c1 * fz
    norm = math.sqrt(gx * gx + gy * gy + gz * gz)
    if norm < 1e-9:  # a critical point of the trilinear field: central differences at the nearest node
        a = min(max(int(round((qx - ox) * inv)), 1), nx - 2)
        b = min(max(int(round((qy - oy) * inv)), 1), ny - 2)
        c = min(max(int(round((qz - oz) * inv)), 1), nz - 2)
        gx = (values[a + 1, b, c] - values[a - 1, b, c]) * 0.5 * inv
        gy = (values[a, b + 1, c] - values[a, b - 1, c]) * 0.5 * inv
        gz = (values[a, b, c + 1] - values[a, b, c - 1]) * 0.5 * inv
        norm = math.sqrt(gx * gx + gy * gy + gz * gz)
        if norm < 1e-9:
            return d, 0.0, 0.0, 1.0
    return d, gx / norm, gy / norm, gz / norm


@nb.njit(cache=True)
def sample_distance_clamped(values, ox, oy, oz, h, qx, qy, qz):
    """phi(q) exactly as :func:`sample_distance_normal` computes it (the trilinear value at the point c of
    the box nearest q, plus |q - c|), without the normal: for searches that want the normal only at the
    point of least distance."""
    nx, ny, nz = values.shape
    cx = min(max(qx, ox), ox + (nx - 1) * h)
    cy = min(max(qy, oy), oy + (ny - 1) * h)
    cz = min(max(qz, oz), oz + (nz - 1) * h)
    inv = 1.0 / h
    i, fx, _ = _locate((cx - ox) * inv, nx)
    j, fy, _ = _locate((cy - oy) * inv, ny)
    k, fz, _ = _locate((cz - oz) * inv, nz)
    c0 = ((values[i, j, k] * (1 - fx) + values[i + 1, j, k] * fx) * (1 - fy)
          + (values[i, j + 1, k] * (1 - fx) + values[i + 1, j + 1, k] * fx) * fy)
    c1 = ((values[i, j, k + 1] * (1 - fx) + values[i + 1, j, k + 1] * fx) * (1 - fy)
          + (values[i, j + 1, k + 1] * (1 - fx) + values[i + 1, j + 1, k + 1] * fx) * fy)
    d = c0 * (1 - fz) + c1 * fz
    ex, ey, ez = qx - cx, qy - cy, qz - cz
    out = math.sqrt(ex * ex + ey * ey + ez * ez)
    if out == 0.0:
        return d
    return d + out


@nb.njit(cache=True)
def sample_distance_normal(values, ox, oy, oz, h, qx, qy, qz):
    """(phi(q), n_O(q)) with n_O the unit outward normal of the nearest face (see the module docstring)."""
    nx, ny, nz = values.shape
    cx = min(max(qx, ox), ox + (nx - 1) * h)
    cy = min(max(qy, oy), oy + (ny - 1) * h)
    cz = min(max(qz, oz), oz + (nz - 1) * h)
    d, gx, gy, gz = _inside_gradient(values, ox, oy, oz, h, cx, cy, cz)
    ex, ey, ez = qx - cx, qy - cy, qz - cz
    out = math.sqrt(ex * ex + ey * ey + ez * ez)
    if out == 0.0:
        return d, gx, gy, gz
    sx, sy, sz = qx - (cx - d * gx), qy - (cy - d * gy), qz - (cz - d * gz)
    norm = math.sqrt(sx * sx + sy * sy + sz * sz)
    if norm < 1e-12:
        return d + out, ex / out, ey / out, ez / out
    return d + out, sx / norm, sy / norm, sz / norm


@nb.njit(cache=True, parallel=True)
def _distance_many(values, ox, oy, oz, h, points):
    n = points.shape[0]
    out = np.empty(n)
    for p in nb.prange(n):
        out[p] = sample_distance(values, ox, oy, oz, h, points[p, 0], points[p, 1], points[p, 2])
    return out


@nb.njit(cache=True, parallel=True)
def _distance_normal_many(values, ox, oy, oz, h, points):
    n = points.shape[0]
    dist = np.empty(n)
    normal = np.empty((n, 3))
    for p in nb.prange(n):
        d, a, b, c = sample_distance_normal(values, ox, oy, oz, h, points[p, 0], points[p, 1], points[p, 2])
        dist[p] = d
        normal[p, 0] = a
        normal[p, 1] = b
        normal[p, 2] = c
    return dist, normal


# ----------------------------------------------------------------------------------------------
# The grid.


@dataclass(frozen=True, eq=False)
class SignedDistanceGrid:
    """Samples of phi_O at p_O(i, j, k) = origin + spacing (i, j, k); see the module docstring.

    origin: (3,) position in O of node (0, 0, 0), m. spacing: lattice step h, m.
    values: float32 (nx, ny, nz), phi_O at the nodes, m, negative inside.
    object_bounds: (2, 3) the object's axis-aligned bounds in O (phi_O > 0 outside them).
    """

    origin: np.ndarray
    spacing: float
    values: np.ndarray
    object_bounds: np.ndarray

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.values.shape

    @property
    def upper(self) -> np.ndarray:
        """Position in O of the last node (the far corner of the covered box)."""
        return self.origin + self.spacing * (np.array(self.values.shape) - 1)

    @cached_property
    def negative_region(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(lo (3,), hi (3,), r_xy): the trilinear phi_O can be negative only for lo <= p_O <= hi and
        hypot(x, y) <= r_xy (the nodes with phi < 0, padded by one cell: h per axis, sqrt(2) h in xy)."""
        h = self.spacing
        idx = np.argwhere(self.values < 0)
        if len(idx) == 0:
            return self.origin.copy(), self.origin.copy() - h, 0.0
        p = self.origin + h * idx
        lo = np.maximum(p.min(axis=0) - h, self.origin)
        hi = np.minimum(p.max(axis=0) + h, self.upper)
        return lo, hi, float(np.hypot(p[:, 0], p[:, 1]).max() + math.sqrt(2.0) * h)

    def _args(self):
        o = self.origin
        return self.values, float(o[0]), float(o[1]), float(o[2]), float(self.spacing)

    def distance(self, points_O: np.ndarray) -> np.ndarray:
        """phi_O(p_O) (N,) for points_O (N, 3): trilinear, extended beyond the box (module docstring)."""
        pts = np.ascontiguousarray(np.atleast_2d(points_O), dtype=np.float64)
        return _distance_many(*self._args(), pts)

    def distance_and_normal(self, points_O: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(phi_O (N,), n_O (N, 3)): signed distance and unit outward normal of the nearest face."""
        pts = np.ascontiguousarray(np.atleast_2d(points_O), dtype=np.float64)
        return _distance_normal_many(*self._args(), pts)


# ----------------------------------------------------------------------------------------------
# Building (exact distances at the nodes) and caching.


def _unsigned_and_winding_inputs(mesh):
    V = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    F = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    return V, F


def unsigned_distance(mesh, points_O: np.ndarray) -> np.ndarray:
    """Exact unsigned distance |phi_O| from points_O (N, 3) to the mesh surface (libigl, AABB tree)."""
    import igl

    V, F = _unsigned_and_winding_inputs(mesh)
    pts = np.ascontiguousarray(np.atleast_2d(points_O), dtype=np.float64)
    out = np.empty(len(pts))
    for s in range(0, len(pts), _CHUNK):
        # the pseudonormal variant is the fastest query; only its magnitude is used (its sign can be
        # wrong near nearly coincident faces of boolean unions)
        out[s:s + _CHUNK] = np.abs(igl.signed_distance(
            pts[s:s + _CHUNK], V, F, igl.SignedDistanceType.SIGNED_DISTANCE_TYPE_PSEUDONORMAL)[0])
    return out


def inside(mesh, points_O: np.ndarray) -> np.ndarray:
    """(N,) bool: the generalised winding number of the mesh at points_O exceeds 1/2 (exact, robust)."""
    import igl

    V, F = _unsigned_and_winding_inputs(mesh)
    pts = np.ascontiguousarray(np.atleast_2d(points_O), dtype=np.float64)
    if len(pts) == 0:
        return np.zeros(0, dtype=bool)
    return np.asarray(igl.winding_number(V, F, pts)) > 0.5


def exact_signed_distance(mesh, points_O: np.ndarray) -> np.ndarray:
    """Exact phi_O (negative inside) of a watertight trimesh at points_O (N, 3): libigl's unsigned
    distance, signed by the winding number."""
    d = unsigned_distance(mesh, points_O)
    return np.where(inside(mesh, points_O), -d, d)


def thinnest_feature_m(geometry) -> float:
    """Smallest dimension over the object's pieces (box: smallest side; cylinder, capsule, sphere:
    diameter, or a cylinder's length if shorter; mesh: smallest extent of its bounding box -- an
    over-estimate for meshes with thin walls)."""
    sizes = []
    for piece in geometry.spec.pieces:
        if piece.kind == "box":
            sizes.append(min(piece.size_m))
        elif piece.kind in ("cylinder", "capsule", "sphere"):
            d = 2.0 * piece.radius_m
            sizes.append(min(d, piece.length_m) if piece.kind == "cylinder" else d)
    for shape in geometry.collision:
        if shape.kind == "mesh":
            sizes.append(float(np.min(shape.trimesh().extents)))
    return float(min(sizes)) if sizes else float(np.min(geometry.mesh.extents))


def default_spacing(geometry, margin: float = DEFAULT_MARGIN_M) -> float:
    """The lattice step chosen by ``spacing=None``:

    h = min(max(2 mm, (V_box / 6e6)^(1/3)), t_min / 3), with V_box the volume of the covered box
    (bounds + margin) and t_min = :func:`thinnest_feature_m`: 2 mm unless that would exceed six million
    nodes, but never coarser than a third of the thinnest piece.
    """
    ext = np.asarray(geometry.bounds[1] - geometry.bounds[0]) + 2.0 * margin
    h = max(DEFAULT_SPACING_M, float(np.prod(ext) / MAX_ADAPTIVE_NODES) ** (1.0 / 3.0))
    return min(h, THIN_FEATURE_FRACTION * thinnest_feature_m(geometry))


def _lattice(bounds: np.ndarray, spacing: float, margin: float) -> tuple[np.ndarray, tuple[int, ...]]:
    lo = np.asarray(bounds[0], dtype=float) - margin
    ext = np.asarray(bounds[1], dtype=float) + margin - lo
    n = tuple(int(v) for v in np.ceil(ext / spacing - 1e-9).astype(int) + 1)
    return lo, n


def build_signed_distance_grid(mesh, spacing: float, margin: float) -> SignedDistanceGrid:
    """Uncached: exact phi_O at every node (see :func:`signed_distance_grid`).

    |phi_O| comes from libigl's AABB distance query. Signs: two lattice neighbours (h apart) whose
    distances both exceed h/2 cannot have the surface between them, so each 6-connected component of
    the nodes with |phi| > h/2 lies on one side of it; one winding-number query per component, and one
    per remaining node (|phi| <= h/2), gives every sign exactly.
    """
    from scipy import ndimage

    bounds = np.asarray(mesh.bounds, dtype=float)
    origin, (nx, ny, nz) = _lattice(bounds, spacing, margin)
    axes = [origin[a] + spacing * np.arange(n) for a, n in enumerate((nx, ny, nz))]
    values = np.empty((nx, ny, nz), dtype=np.float64)
    grid_yz = np.stack(np.meshgrid(axes[1], axes[2], indexing="ij"), axis=-1).reshape(-1, 2)
    slab = max(1, _CHUNK // len(grid_yz))
    for i in range(0, nx, slab):
        xs = axes[0][i:i + slab]
        pts = np.empty((len(xs), len(grid_yz), 3))
        pts[..., 0] = xs[:, None]
        pts[..., 1:] = grid_yz[None]
        values[i:i + slab] = unsigned_distance(mesh, pts.reshape(-1, 3)).reshape(len(xs), ny, nz)
    node = lambda idx: origin + spacing * idx  # noqa: E731
    far = values > 0.5 * spacing * (1.0 + 1e-9)
    labels, count = ndimage.label(far)  # 6-connectivity
    _, first = np.unique(labels.ravel(), return_index=True)  # label 0 = near nodes
    reps = np.column_stack(np.unravel_index(first[1:], labels.shape))
    component_inside = np.concatenate([[False], inside(mesh, node(reps))])
    sign = np.where(component_inside[labels], -1.0, 1.0)
    near = np.argwhere(~far)
    sign[tuple(near.T)] = np.where(inside(mesh, node(near)), -1.0, 1.0)
    return SignedDistanceGrid(origin=origin, spacing=float(spacing), values=(sign * values).astype(np.float32),
                              object_bounds=bounds)


def sdf_cache_file(mesh, spacing: float, margin: float):
    """The cache file of the grid of ``mesh`` at ``spacing`` and ``margin`` (may not exist yet)."""
    key = cache_key(_SDF_CACHE_VERSION,
                    np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes(),
                    np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes(),
                    repr(float(spacing)), repr(float(margin)))
    return cache_path("sdf", key, ".npz")


def signed_distance_grid(geometry, spacing: float | None = DEFAULT_SPACING_M,
                         margin: float = DEFAULT_MARGIN_M) -> SignedDistanceGrid:
    """The :class:`SignedDistanceGrid` of ``geometry.mesh`` (an ObjectGeometry), from the disk cache
    if present, else built (exact distances at every node) and cached.

    spacing: lattice step h (m); ``None`` picks :func:`default_spacing`. margin: padding (m) of the
    covered box beyond the object's bounds on every side.
    """
    if spacing is None:
        spacing = default_spacing(geometry, margin)
    mesh = geometry.mesh
    path = sdf_cache_file(mesh, spacing, margin)
    cached = _read_cached_grid(path)
    if cached is not None:
        return cached
    with computing(path):               # another process may be building this grid: wait, then read it
        cached = _read_cached_grid(path)
        if cached is not None:
            return cached
        start = time.perf_counter()
        grid = build_signed_distance_grid(mesh, spacing, margin)
        buffer = io.BytesIO()
        np.savez(buffer, origin=grid.origin, spacing=np.float64(grid.spacing), values=grid.values,
                 object_bounds=grid.object_bounds, build_seconds=np.float64(time.perf_counter() - start))
        atomic_write_bytes(path, buffer.getvalue())
    return grid


def _read_cached_grid(path) -> SignedDistanceGrid | None:
    """The grid cached at ``path``; None when there is none or it cannot be read (it is then rebuilt)."""
    if not path.is_file():
        return None
    try:
        with np.load(path) as data:
            return SignedDistanceGrid(origin=data["origin"], spacing=float(data["spacing"]),
                                      values=data["values"], object_bounds=data["object_bounds"])
    except (OSError, KeyError, ValueError):
        return None
