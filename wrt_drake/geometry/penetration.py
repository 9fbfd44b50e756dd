"""Deepest penetration d*(psi, w) of a swept path into the object, over a grid of planar poses w.

The object at the planar pose w = (x, y, theta) has X_WO = [Rz(theta), t], t = (x, y, 0). A world
point p_W is at p_O = R(-theta) (p_W - t) in the object frame, where the object's signed distance is
phi_O(p_O) (:class:`~wrt_drake.geometry.sdf.SignedDistanceGrid`, negative inside). For a swept path
psi sampled by the points p (:func:`~wrt_drake.geometry.hand_points.swept_points`),

    d*(psi, w) = max_p max(0, -phi_O(R(-theta) (p - t))).

:func:`max_penetration` evaluates it on the grid w_ijk = (xs[i], ys[j], thetas[k]) with a numba kernel:
a branch and bound per cell over a bounding-sphere octree of the points
(:mod:`~wrt_drake.geometry.point_tree`), started from the previous cell's deepest point. Its culling
never changes the result (the maximum is exact):

* a node's sphere (c, r) is skipped if it misses the box of the lattice nodes where phi_O < 0, padded
  by one lattice step h (beyond which the trilinear phi_O is positive);
* otherwise, with c' the centre clamped into the lattice box and x_n the lattice node nearest c' (value
  v_n), every point p of the sphere has

      phi_O(p) >= v_n - sqrt((|c' - x_n| + r)^2 + 3 h^2 / 4),

  so the node is skipped when that is >= -best. Proof: inside the lattice phi_O(p) = sum_i w_i v_i over
  the corners x_i of p's cell (w_i >= 0, sum w_i = 1, sum w_i x_i = p); the nodes sample the exact signed
  distance, which is 1-Lipschitz, so v_i >= v_n - |x_i - x_n|; by Jensen sum w_i |x_i - x_n| <=
  sqrt(sum w_i |x_i - x_n|^2) = sqrt(|p - x_n|^2 + h^2 sum_a f_a (1 - f_a)) (f: p's fractions in its
  cell) <= sqrt((|c' - x_n| + r)^2 + 3 h^2 / 4). Beyond the lattice phi_O(p) >= phi_O(clamp(p)), and
  clamping is non-expansive. (A factor 1 + 1e-4 covers the float32 node values.) For a large node this
  is about v_n - r, where the bound phi_O(c') - sqrt(3) r of the trilinear field's slope is about
  v_n - 1.73 r; and it reads one node, not eight;
* with ``cap``, a cell already deeper than ``cap`` is not evaluated further (its value is then only a
  lower bound >= cap; values below cap are exact).

:func:`nearest_face` gives, per pose and contact location p_W, the unsigned distance |phi_O(p_O)| to the
surface and the outward normal of the nearest face in W: n_W = Rz(theta) n_O(p_O); :func:`nearest_surface`
the same for a contact patch (a binary pad's sensing surface): the distance |min_p phi_O(p_O)| by which the
object's surface misses (or crosses) the patch, and the normal at that point.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from wrt_drake.geometry.point_tree import build_point_tree
from wrt_drake.geometry.sdf import (SignedDistanceGrid, sample_distance, sample_distance_clamped,
                                    sample_distance_normal)

# |v_i - v_j| <= |x_i - x_j| for the float32 node values of an exact distance, up to this factor.
NODE_SLACK = 1.0 + 1e-4
DEFAULT_LEAF_M = 0.008  # fastest on recorded episodes (box, drill, tea cup)


_STACK = 512


@nb.njit(cache=True, inline="always")
def _lattice_lower_bound(values, ox, oy, oz, h, inv_h, qx, qy, qz, r):
    """A lower bound of phi_O over the ball (q, r), q inside the lattice box (module docstring):
    v_n - (1 + 1e-4) sqrt((|q - x_n| + r)^2 + 3 h^2 / 4), x_n the node nearest q."""
    a = int((qx - ox) * inv_h + 0.5)
    b = int((qy - oy) * inv_h + 0.5)
    c = int((qz - oz) * inv_h + 0.5)
    ex = qx - (ox + a * h)
    ey = qy - (oy + b * h)
    ez = qz - (oz + c * h)
    reach = math.sqrt(ex * ex + ey * ey + ez * ez) + r
    return values[a, b, c] - NODE_SLACK * math.sqrt(reach * reach + 0.75 * h * h)


@nb.njit(cache=True, inline="always")
def _node_bound(node, rcx, rcy, centre, radius, tx, ty, box, values, ox, oy, oz, h, inv_h, gx1, gy1, gz1):
    """Lower bound of phi_O over the node's sphere at the pose (R(-theta) t = (tx, ty)); inf if the
    sphere misses the padded negative region (phi_O >= 0 there)."""
    qx = rcx[node] - tx
    qy = rcy[node] - ty
    qz = centre[node, 2]
    r = radius[node]
    dx = max(box[0] - qx, 0.0, qx - box[3])
    dy = max(box[1] - qy, 0.0, qy - box[4])
    dz = max(box[2] - qz, 0.0, qz - box[5])
    if dx * dx + dy * dy + dz * dz > r * r:
        return np.inf
    return _lattice_lower_bound(values, ox, oy, oz, h, inv_h, min(max(qx, ox), gx1), min(max(qy, oy), gy1),
                                min(max(qz, oz), gz1), r)


@nb.njit(cache=True)
def _any_active(active, k):
    for i in range(active.shape[0]):
        for j in range(active.shape[1]):
            if active[i, j, k]:
                return True
    return False


@nb.njit(cache=True)
def _max_penetration_kernel(pts, start, end, cstart, cend, centre, radius, roots, xs, ys, thetas,
                            values, ox, oy, oz, h, box, active, use_active, cap, out):
    """One thread (episodes run in parallel as processes). Per theta with an active cell: node centres
    and points rotated by R(-theta) once; per cell the branch and bound of the module docstring."""
    nnodes = radius.shape[0]
    npts = pts.shape[0]
    inv_h = 1.0 / h
    gx1 = ox + (values.shape[0] - 1) * h
    gy1 = oy + (values.shape[1] - 1) * h
    gz1 = oz + (values.shape[2] - 1) * h
    rcx = np.empty(nnodes)
    rcy = np.empty(nnodes)
    rpx = np.empty(npts)
    rpy = np.empty(npts)
    stack = np.empty(_STACK, dtype=np.int64)
    stack_lb = np.empty(_STACK)
    kids = np.empty(8, dtype=np.int64)
    kids_lb = np.empty(8)
    for k in range(thetas.shape[0]):
        if use_active and not _any_active(active, k):
            continue
        c = math.cos(thetas[k])
        s = math.sin(thetas[k])
        # p_O = R(-theta) p - R(-theta) t: the first term once per theta.
        for m in range(nnodes):
            rcx[m] = c * centre[m, 0] + s * centre[m, 1]
            rcy[m] = -s * centre[m, 0] + c * centre[m, 1]
        for p in range(npts):
            rpx[p] = c * pts[p, 0] + s * pts[p, 1]
            rpy[p] = -s * pts[p, 0] + c * pts[p, 1]
        last = -1  # the deepest point of the previous cell: a warm start (a valid lower bound of best)
        for i in range(xs.shape[0]):
            for j in range(ys.shape[0]):
                if use_active and not active[i, j, k]:
                    continue
                tx = c * xs[i] + s * ys[j]
                ty = -s * xs[i] + c * ys[j]
                best = 0.0
                if last >= 0:
                    d = sample_distance(values, ox, oy, oz, h, rpx[last] - tx, rpy[last] - ty, pts[last, 2])
                    if -d > best:
                        best = -d
                sp = 0
                for r in roots:
                    lb = _node_bound(r, rcx, rcy, centre, radius, tx, ty, box, values, ox, oy, oz, h, inv_h,
                                     gx1, gy1, gz1)
                    if lb < 0.0:
                        stack[sp] = r
                        stack_lb[sp] = lb
                        sp += 1
                while sp > 0 and best < cap:
                    sp -= 1
                    node = stack[sp]
                    if stack_lb[sp] >= -best:
                        continue
                    if cstart[node] < 0:  # leaf: its points
                        for p in range(start[node], end[node]):
                            d = sample_distance(values, ox, oy, oz, h, rpx[p] - tx, rpy[p] - ty, pts[p, 2])
                            if -d > best:
                                best = -d
                                last = p
                        continue
                    nk = 0
                    for child in range(cstart[node], cend[node]):
                        lb = _node_bound(child, rcx, rcy, centre, radius, tx, ty, box, values,
                                         ox, oy, oz, h, inv_h, gx1, gy1, gz1)
                        if lb < -best:  # insertion, keeping kids_lb in decreasing order
                            a = nk
                            while a > 0 and kids_lb[a - 1] < lb:
                                kids[a] = kids[a - 1]
                                kids_lb[a] = kids_lb[a - 1]
                                a -= 1
                            kids[a] = child
                            kids_lb[a] = lb
                            nk += 1
                    for a in range(nk):  # the lowest bound ends on top of the stack
                        stack[sp] = kids[a]
                        stack_lb[sp] = kids_lb[a]
                        sp += 1
                out[i, j, k] = best
    return out


def check_axes(xs, ys, thetas):
    """The pose grid's axes as contiguous float64 vectors; xs and ys must be strictly increasing (the point
    culling of :func:`points_near_grid` reads their ends as the rectangle's)."""
    xs, ys, thetas = (np.ascontiguousarray(a, dtype=np.float64).ravel() for a in (xs, ys, thetas))
    for name, a in (("xs", xs), ("ys", ys)):
        if len(a) > 1 and np.any(np.diff(a) <= 0):
            raise ValueError(f"{name} must be strictly increasing")
    return xs, ys, thetas


def _culling_region(sdf: SignedDistanceGrid):
    """(box [x0, y0, z0, x1, y1, z1], r_xy): phi_O >= 0 outside the box and beyond r_xy of O's z axis."""
    lo, hi, rxy = sdf.negative_region
    return np.concatenate([lo, hi]), rxy


def candidate_points(points_W: np.ndarray, xs: np.ndarray, ys: np.ndarray, sdf: SignedDistanceGrid):
    """The points_W that can penetrate the object at some pose with x in [xs[0], xs[-1]] and y in
    [ys[0], ys[-1]]: within the z range of the negative region and its xy radius of that rectangle."""
    box, rxy = _culling_region(sdf)
    return points_near_grid(np.asarray(points_W, dtype=np.float64).reshape(-1, 3), xs, ys, box[2], box[5], rxy)


def points_near_grid(pts: np.ndarray, xs: np.ndarray, ys: np.ndarray, z_low: float, z_high: float,
                     reach: float) -> np.ndarray:
    """The points ``pts`` (N, 3) with z in ``[z_low, z_high]`` and within ``reach`` (xy) of the rectangle
    ``[xs[0], xs[-1]] x [ys[0], ys[-1]]``: those that can reach a region of the object frame lying in that z
    range and within ``reach`` of its z axis, at some pose of the grid."""
    keep = (pts[:, 2] >= z_low) & (pts[:, 2] <= z_high)
    if len(xs) and len(ys):
        dx = np.maximum(0.0, np.maximum(xs[0] - pts[:, 0], pts[:, 0] - xs[-1]))
        dy = np.maximum(0.0, np.maximum(ys[0] - pts[:, 1], pts[:, 1] - ys[-1]))
        keep &= dx * dx + dy * dy <= reach * reach
    return np.ascontiguousarray(pts[keep])


def active_mask(active: np.ndarray | None, shape: tuple) -> tuple[np.ndarray, bool]:
    """``(mask, use_active)`` for the kernels: the cells to search, or a dummy mask and False for all."""
    if active is None:
        return np.ones((1, 1, 1), dtype=np.bool_), False
    mask = np.ascontiguousarray(active, dtype=np.bool_)
    if mask.shape != shape:
        raise ValueError(f"active has shape {mask.shape}, expected {shape}")
    return mask, True


def active_span(xs: np.ndarray, ys: np.ndarray, mask: np.ndarray, use_active: bool) -> tuple[np.ndarray, np.ndarray]:
    """The parts of the axes ``xs`` and ``ys`` that hold active cells (all of them without a mask; empty axes
    when no cell is active): a point that can reach the object at no pose of that rectangle cannot change
    any active cell's result, so the point culling may use it instead of the whole grid's."""
    if not use_active:
        return xs, ys
    i = np.flatnonzero(mask.any(axis=(1, 2)))
    if len(i) == 0:
        return xs[:0], ys[:0]
    j = np.flatnonzero(mask.any(axis=(0, 2)))
    return xs[i[0]:i[-1] + 1], ys[j[0]:j[-1] + 1]


def _search(kernel, points_W, xs, ys, thetas, sdf, active, cap, leaf) -> np.ndarray:
    """Checks, point culling (to the active cells' rectangle) and the octree, then ``kernel`` (see
    :func:`max_penetration`)."""
    xs, ys, thetas = check_axes(xs, ys, thetas)
    shape = (len(xs), len(ys), len(thetas))
    mask, use_active = active_mask(active, shape)
    out = np.zeros(shape)
    span_x, span_y = active_span(xs, ys, mask, use_active)
    if len(span_x) == 0:
        return out
    pts = candidate_points(points_W, span_x, span_y, sdf)
    if len(pts) == 0 or 0 in shape:
        return out
    tree = build_point_tree(pts, leaf)
    box, _ = _culling_region(sdf)
    o = sdf.origin
    return kernel(*tree, xs, ys, thetas, sdf.values, float(o[0]), float(o[1]), float(o[2]), float(sdf.spacing),
                  box, mask, use_active, np.inf if cap is None else float(cap), out)


def max_penetration(points_W: np.ndarray, xs: np.ndarray, ys: np.ndarray, thetas: np.ndarray,
                    sdf: SignedDistanceGrid, active: np.ndarray | None = None,
                    cap: float | None = None, leaf: float = DEFAULT_LEAF_M) -> np.ndarray:
    """depth (nx, ny, nt): depth[i, j, k] = max(0, max_p -phi_O(R(-thetas[k]) (p - (xs[i], ys[j], 0)))).

    points_W: (N, 3) swept-path samples in W (m). xs, ys: strictly increasing pose grid axes (m);
    thetas: (nt,) rad. active: optional (nx, ny, nt) bool; False cells are skipped (depth 0).
    cap: optional depth (m) beyond which a cell is not refined (its value is then some value >= cap).
    leaf: side (m) of the leaf cells of the point octree (a tuning knob; the result does not depend on it).
    """
    return _search(_max_penetration_kernel, points_W, xs, ys, thetas, sdf, active, cap, leaf)


def max_penetration_reference(points_W: np.ndarray, xs: np.ndarray, ys: np.ndarray, thetas: np.ndarray,
                              sdf: SignedDistanceGrid, active: np.ndarray | None = None) -> np.ndarray:
    """Plain numpy :func:`max_penetration` (no culling, no cap): for tests."""
    pts = np.asarray(points_W, dtype=np.float64).reshape(-1, 3)
    out = np.zeros((len(xs), len(ys), len(thetas)))
    for k, theta in enumerate(thetas):
        c, s = np.cos(theta), np.sin(theta)
        R_OW = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        for i, x in enumerate(xs):
            for j, y in enumerate(ys):
                if active is not None and not active[i, j, k]:
                    continue
                p_O = (pts - [x, y, 0.0]) @ R_OW.T
                out[i, j, k] = max(0.0, float(np.max(-sdf.distance(p_O), initial=0.0)))
    return out


@nb.njit(cache=True, parallel=True)
def _nearest_surface_kernel(points, starts, xs, ys, thetas, values, ox, oy, oz, h, mask, use_mask, dist, normal):
    nt = thetas.shape[0]
    for k in nb.prange(nt):
        c = math.cos(thetas[k])
        s = math.sin(thetas[k])
        for i in range(xs.shape[0]):
            for j in range(ys.shape[0]):
                if use_mask and not mask[i, j, k]:
                    continue
                for q in range(starts.shape[0] - 1):
                    # The patch point of least distance first, then the normal there only.
                    best, at = math.inf, starts[q]
                    for p in range(starts[q], starts[q + 1]):
                        ux = points[p, 0] - xs[i]
                        uy = points[p, 1] - ys[j]
                        d = sample_distance_clamped(values, ox, oy, oz, h, c * ux + s * uy, -s * ux + c * uy,
                                                    points[p, 2])
                        if d < best:
                            best, at = d, p
                    ux = points[at, 0] - xs[i]
                    uy = points[at, 1] - ys[j]
                    best, bx, by, bz = sample_distance_normal(values, ox, oy, oz, h, c * ux + s * uy,
                                                              -s * ux + c * uy, points[at, 2])
                    dist[i, j, k, q] = abs(best)
                    normal[i, j, k, q, 0] = c * bx - s * by
                    normal[i, j, k, q, 1] = s * bx + c * by
                    normal[i, j, k, q, 2] = bz
    return dist, normal


def nearest_surface(patches_W, xs: np.ndarray, ys: np.ndarray, thetas: np.ndarray,
                    sdf: SignedDistanceGrid, active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(dist (nx, ny, nt, C), normal_W (nx, ny, nt, C, 3)) for C contact patches, each (K_c, 3) points p_W
    (a list, or one (C, K, 3) array): at every pose (xs[i], ys[j], thetas[k]), with p_O = R(-theta)
    (p_W - (x, y, 0)) and p* the patch point of least signed distance,

        dist = |min_p phi_O(p_O)| = |phi_O(p*_O)|,   normal_W = Rz(theta) n_O(p*_O),

    n_O the unit outward normal of the face nearest p*. ``dist`` is 0 exactly when the object's surface
    reaches the patch without crossing it; a one-point patch gives the distance from that point. With
    ``active`` (nx, ny, nt) bool, cells where it is False are skipped (dist +inf, normal 0)."""
    patches = [np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in patches_W]
    if any(len(p) == 0 for p in patches):
        raise ValueError("every contact patch needs at least one point")
    pts = np.ascontiguousarray(np.concatenate(patches) if patches else np.zeros((0, 3)))
    starts = np.concatenate([[0], np.cumsum([len(p) for p in patches])]).astype(np.int64)
    xs, ys, thetas = (np.ascontiguousarray(a, dtype=np.float64).ravel() for a in (xs, ys, thetas))
    shape = (len(xs), len(ys), len(thetas), len(patches))
    if active is None:
        mask, use_mask = np.ones((1, 1, 1), dtype=np.bool_), False
    else:
        mask, use_mask = np.ascontiguousarray(active, dtype=np.bool_), True
        if mask.shape != shape[:3]:
            raise ValueError(f"active has shape {mask.shape}, expected {shape[:3]}")
    o = sdf.origin
    return _nearest_surface_kernel(pts, starts, xs, ys, thetas, sdf.values, float(o[0]), float(o[1]),
                                   float(o[2]), float(sdf.spacing), mask, use_mask, np.full(shape, np.inf),
                                   np.zeros(shape + (3,)))


def nearest_face(points_W_per_contact: np.ndarray, xs: np.ndarray, ys: np.ndarray, thetas: np.ndarray,
                 sdf: SignedDistanceGrid) -> tuple[np.ndarray, np.ndarray]:
    """(dist (nx, ny, nt, C), normal_W (nx, ny, nt, C, 3)) for contact locations p_W (C, 3):
    dist = |phi_O(p_O)| and normal_W = Rz(theta) n_O(p_O), p_O = R(-theta) (p_W - (x, y, 0)), at every
    pose (xs[i], ys[j], thetas[k]); n_O is the unit outward normal of the nearest face
    (:func:`nearest_surface` with one-point patches)."""
    pts = np.asarray(points_W_per_contact, dtype=np.float64).reshape(-1, 1, 3)
    return nearest_surface(list(pts), xs, ys, thetas, sdf)
