"""The cores of an object's thin parts, and how many swept-path samples fall inside them at each pose.

Why. The swept-path likelihood of :mod:`wrt_drake.belief.observation_model` penalises the deepest
penetration ``d*`` of the swept hand into the object. Inside a part of half-thickness ``r`` no point is deeper
than ``r``, so a path straight through the giant tea cup's 5 mm (radius) handle costs at most
``(5 mm)^2 / (2 sigma_p^2) = 0.5`` nats however much of it crossed the handle. This module measures the other
quantity: the volume of the swept path inside thin parts.

Thin parts. A point p of the solid S = {phi_O < 0} lies in a *thick* part when some ball of radius
``r_thin`` inside S contains it, i.e. p is in the morphological opening of S by that ball; otherwise in a
*thin* part (one thinner than ``2 r_thin`` about p). The *core* of the thin parts is

    C = {p in S : p not in open(S, B(r_thin)),  phi_O(p) < -d_core},

the thin parts without their outer ``d_core``. On the signed-distance lattice (step h, node values v):
the eroded set E = {v <= -r_thin} (with 1 um of slack for the float32 values); a node is thick when its Euclidean distance to E (``scipy.ndimage``'s
exact transform) is at most ``r_thin`` (the union of the balls B(c, r_thin), c in E); a node is in C when
v < -d_core and it is not thick. A point is in C when the lattice node nearest it is (an h/2 resolution).

Thick objects. At a convex edge of dihedral angle alpha the opening leaves uncovered only points of depth
below ``r_thin (1 - sin(alpha / 2))`` (1.76 mm for 90 deg at r_thin = 6 mm), at a cube's corner below
``r_thin (1 - 1/sqrt 3)`` (2.54 mm): with ``d_core = 2 mm`` a box's core is empty but for a node or so at
its corners. Acute edges (the toblerone's 60 deg) do have a core: they are thin there.

Counting. For a swept path sampled one point per voxel of side s (:mod:`~wrt_drake.geometry.swept_volume`),
the swept volume inside the core at the pose w = (x, y, theta) is ``V_C(w) = s^3 n_C(w)``, with

    n_C(w) = #{p : R(-theta) (p - t) in C},   t = (x, y, 0).

:func:`thin_core_samples` evaluates n_C on a pose grid with the bounding-sphere octree of the points
(:mod:`~wrt_drake.geometry.point_tree`): per cell, nodes whose sphere misses the box of C (padded by h/2)
are skipped, which never changes the count; with ``cap`` a cell stops counting once it reaches ``cap``.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from wrt_drake.cache import atomic_write_bytes, cache_key, cache_path, computing
from wrt_drake.geometry.penetration import active_mask, active_span, check_axes, points_near_grid
from wrt_drake.geometry.point_tree import build_point_tree
from wrt_drake.geometry.sdf import SignedDistanceGrid

#: Parts thinner than twice this (m) are thin (``r_thin``), and their outer this much (m) is not core (``d_core``).
THIN_RADIUS_M = 0.006
CORE_DEPTH_M = 0.002
#: The node values are float32 distances: a node at exactly r_thin reads up to this much (m) less deep.
FLOAT32_SLACK_M = 1e-6
_CACHE_VERSION = "thin-parts-v1"
_STACK = 512
DEFAULT_LEAF_M = 0.008


@dataclass(frozen=True, eq=False)
class ThinCores:
    """The core C of an object's thin parts (module docstring) on the nodes ``origin + spacing (i, j, k)`` of
    a box of the signed-distance lattice (the smallest holding all of C): ``mask[i, j, k]`` is True for a node
    in C. An object without thin parts has an empty mask."""

    origin: np.ndarray
    spacing: float
    mask: np.ndarray
    thin_radius_m: float
    core_depth_m: float

    @property
    def empty(self) -> bool:
        return not bool(self.mask.any())

    @property
    def nodes(self) -> int:
        return int(self.mask.sum())

    def box(self) -> np.ndarray:
        """[x0, y0, z0, x1, y1, z1] in O: every point whose nearest node is in C lies inside it."""
        half = 0.5 * self.spacing
        upper = self.origin + self.spacing * (np.array(self.mask.shape) - 1)
        return np.concatenate([self.origin - half, upper + half])

    def contains(self, points_O: np.ndarray) -> np.ndarray:
        """(N,) bool: the lattice node nearest each point (N, 3) in O is in C."""
        pts = np.atleast_2d(np.asarray(points_O, dtype=float))
        if self.empty:
            return np.zeros(len(pts), dtype=bool)
        idx = np.floor((pts - self.origin) / self.spacing + 0.5).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < np.array(self.mask.shape)), axis=1)
        out = np.zeros(len(pts), dtype=bool)
        out[inside] = self.mask[tuple(idx[inside].T)]
        return out


def thin_cores(sdf: SignedDistanceGrid, thin_radius_m: float = THIN_RADIUS_M,
               core_depth_m: float = CORE_DEPTH_M) -> ThinCores:
    """Uncached: C of the module docstring on ``sdf``'s lattice."""
    from scipy import ndimage

    if not thin_radius_m > 0 or not 0 <= core_depth_m < thin_radius_m:
        raise ValueError(f"need thin_radius_m > core_depth_m >= 0, got {thin_radius_m} and {core_depth_m}")
    h = float(sdf.spacing)
    values = np.asarray(sdf.values)
    eroded = values <= -thin_radius_m + FLOAT32_SLACK_M
    if eroded.any():
        thick = ndimage.distance_transform_edt(~eroded) * h <= thin_radius_m * (1.0 + 1e-9)
    else:
        thick = np.zeros(values.shape, dtype=bool)
    core = (values < -core_depth_m) & ~thick
    if not core.any():
        return ThinCores(origin=np.asarray(sdf.origin, dtype=float).copy(), spacing=h,
                         mask=np.zeros((1, 1, 1), dtype=bool), thin_radius_m=thin_radius_m,
                         core_depth_m=core_depth_m)
    idx = np.argwhere(core)
    lo, hi = idx.min(axis=0), idx.max(axis=0) + 1
    mask = np.ascontiguousarray(core[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]])
    return ThinCores(origin=np.asarray(sdf.origin, dtype=float) + h * lo, spacing=h, mask=mask,
                     thin_radius_m=thin_radius_m, core_depth_m=core_depth_m)


def cached_thin_cores(sdf: SignedDistanceGrid, thin_radius_m: float = THIN_RADIUS_M,
                      core_depth_m: float = CORE_DEPTH_M) -> ThinCores:
    """:func:`thin_cores`, from the disk cache (``$WRT_DRAKE_CACHE/thin/<key>.npz``, keyed by the lattice's
    bytes and the two radii) when it is there (a large object's distance transform takes seconds)."""
    key = cache_key(_CACHE_VERSION, np.ascontiguousarray(sdf.values).tobytes(),
                    np.asarray(sdf.origin, dtype=np.float64).tobytes(), repr(float(sdf.spacing)),
                    repr(float(thin_radius_m)), repr(float(core_depth_m)))
    path = cache_path("thin", key, ".npz")
    found = _read(path, thin_radius_m, core_depth_m)
    if found is not None:
        return found
    with computing(path):
        found = _read(path, thin_radius_m, core_depth_m)
        if found is not None:
            return found
        cores = thin_cores(sdf, thin_radius_m, core_depth_m)
        buffer = io.BytesIO()
        np.savez(buffer, origin=cores.origin, spacing=np.float64(cores.spacing), mask=cores.mask)
        atomic_write_bytes(path, buffer.getvalue())
    return cores


def _read(path, thin_radius_m, core_depth_m) -> ThinCores | None:
    if not path.is_file():
        return None
    try:
        with np.load(path) as data:
            return ThinCores(origin=data["origin"], spacing=float(data["spacing"]), mask=data["mask"].astype(bool),
                             thin_radius_m=thin_radius_m, core_depth_m=core_depth_m)
    except (OSError, KeyError, ValueError):
        return None


@nb.njit(cache=True)
def _count_kernel(pts, start, end, cstart, cend, centre, radius, roots, xs, ys, thetas, mask, ox, oy, oz, h,
                  box, active, use_active, cap, out):
    """Per theta: node centres and points rotated by R(-theta) once; per cell a walk of the octree that
    skips the nodes whose sphere misses ``box`` and counts the points whose nearest node is in ``mask``."""
    nnodes = radius.shape[0]
    npts = pts.shape[0]
    nx, ny, nz = mask.shape
    inv_h = 1.0 / h
    rcx = np.empty(nnodes)
    rcy = np.empty(nnodes)
    rpx = np.empty(npts)
    rpy = np.empty(npts)
    stack = np.empty(_STACK, dtype=np.int64)
    for k in range(thetas.shape[0]):
        c = math.cos(thetas[k])
        s = math.sin(thetas[k])
        rotated = False
        for i in range(xs.shape[0]):
            for j in range(ys.shape[0]):
                if use_active and not active[i, j, k]:
                    continue
                if not rotated:
                    for m in range(nnodes):
                        rcx[m] = c * centre[m, 0] + s * centre[m, 1]
                        rcy[m] = -s * centre[m, 0] + c * centre[m, 1]
                    for p in range(npts):
                        rpx[p] = c * pts[p, 0] + s * pts[p, 1]
                        rpy[p] = -s * pts[p, 0] + c * pts[p, 1]
                    rotated = True
                tx = c * xs[i] + s * ys[j]
                ty = -s * xs[i] + c * ys[j]
                count = 0
                sp = 0
                for r in roots:
                    stack[sp] = r
                    sp += 1
                while sp > 0 and count < cap:
                    sp -= 1
                    node = stack[sp]
                    qx = rcx[node] - tx
                    qy = rcy[node] - ty
                    qz = centre[node, 2]
                    dx = max(box[0] - qx, 0.0, qx - box[3])
                    dy = max(box[1] - qy, 0.0, qy - box[4])
                    dz = max(box[2] - qz, 0.0, qz - box[5])
                    if dx * dx + dy * dy + dz * dz > radius[node] * radius[node]:
                        continue
                    if cstart[node] < 0:
                        for p in range(start[node], end[node]):
                            a = int(math.floor((rpx[p] - tx - ox) * inv_h + 0.5))
                            b = int(math.floor((rpy[p] - ty - oy) * inv_h + 0.5))
                            e = int(math.floor((pts[p, 2] - oz) * inv_h + 0.5))
                            if 0 <= a < nx and 0 <= b < ny and 0 <= e < nz and mask[a, b, e]:
                                count += 1
                        continue
                    for child in range(cstart[node], cend[node]):
                        stack[sp] = child
                        sp += 1
                out[i, j, k] = min(count, cap)
    return out


def thin_core_samples(points_W: np.ndarray, xs: np.ndarray, ys: np.ndarray, thetas: np.ndarray, cores: ThinCores,
                      active: np.ndarray | None = None, cap: int | None = None,
                      leaf: float = DEFAULT_LEAF_M) -> np.ndarray:
    """n_C (nx, ny, nt) int: per pose (xs[i], ys[j], thetas[k]) the number of points_W (N, 3) whose object-frame
    point R(-theta) (p - (x, y, 0)) lies in the core C (module docstring). ``active`` (nx, ny, nt) bool: cells
    where it is False are skipped (0); ``cap``: a cell stops counting at ``cap`` (its value is then ``cap``)."""
    xs, ys, thetas = check_axes(xs, ys, thetas)
    shape = (len(xs), len(ys), len(thetas))
    out = np.zeros(shape, dtype=np.int64)
    pts = np.asarray(points_W, dtype=np.float64).reshape(-1, 3)
    if cores.empty or len(pts) == 0 or 0 in shape:
        return out
    mask, use_active = active_mask(active, shape)
    if use_active and not mask.any():
        return out
    box = cores.box()
    # Only points that can reach the box at some pose of an active cell: its z range, and within its xy reach
    # of the active cells' (x, y) rectangle.
    reach = float(np.max(np.hypot(box[[0, 3, 0, 3]], box[[1, 1, 4, 4]])))
    pts = points_near_grid(pts, *active_span(xs, ys, mask, use_active), box[2], box[5], reach)
    if len(pts) == 0:
        return out
    tree = build_point_tree(pts, leaf)
    o = cores.origin
    limit = np.iinfo(np.int64).max if cap is None else int(cap)
    return _count_kernel(*tree, xs, ys, thetas, np.ascontiguousarray(cores.mask), float(o[0]), float(o[1]),
                         float(o[2]), float(cores.spacing), box, mask, use_active, limit, out)


def thin_core_samples_reference(points_W, xs, ys, thetas, cores: ThinCores) -> np.ndarray:
    """Plain numpy :func:`thin_core_samples` (no culling, no cap): for tests."""
    pts = np.asarray(points_W, dtype=np.float64).reshape(-1, 3)
    out = np.zeros((len(xs), len(ys), len(thetas)), dtype=np.int64)
    for k, theta in enumerate(thetas):
        c, s = np.cos(theta), np.sin(theta)
        R_OW = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        for i, x in enumerate(xs):
            for j, y in enumerate(ys):
                out[i, j, k] = int(cores.contains((pts - [x, y, 0.0]) @ R_OW.T).sum())
    return out
