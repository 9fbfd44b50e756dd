"""A bounding-sphere octree over a point set, for branch-and-bound queries (numba).

Points are sorted along a Morton (Z-order) curve of the cubic lattice of side ``leaf`` (m). A node of
level l holds the points whose lattice cells share the same cell of side leaf 2^l, which is a
contiguous run of the sorted points and of the level l-1 nodes. Every node stores a bounding sphere
(c, r): |p - c| <= r for each of its points p (c is the centre of their bounding box). Levels are added
until at most ``MAX_ROOTS`` nodes remain; they are the roots.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

MAX_ROOTS = 8
MAX_LEVELS = 22  # 21 bits per axis in the Morton code


class PointTree(NamedTuple):
    """points (n, 3) in Morton order; per node: start, end (point index range), child_start, child_end
    (node index range; -1 for leaves), centre (m, 3), radius (m,); roots: the top-level node indices."""

    points: np.ndarray
    start: np.ndarray
    end: np.ndarray
    child_start: np.ndarray
    child_end: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    roots: np.ndarray


@nb.njit(cache=True, inline="always")
def _spread_bits(x):
    """Insert two zero bits between the low 21 bits of x."""
    x &= 0x1FFFFF
    x = (x | (x << 32)) & 0x1F00000000FFFF
    x = (x | (x << 16)) & 0x1F0000FF0000FF
    x = (x | (x << 8)) & 0x100F00F00F00F00F
    x = (x | (x << 4)) & 0x10C30C30C30C30C3
    x = (x | (x << 2)) & 0x1249249249249249
    return x


@nb.njit(cache=True)
def _build(points, leaf):
    n = points.shape[0]
    lo = np.empty(3)
    for a in range(3):
        lo[a] = points[:, a].min()
    codes = np.empty(n, dtype=np.int64)
    for p in range(n):
        kx = np.int64((points[p, 0] - lo[0]) / leaf)
        ky = np.int64((points[p, 1] - lo[1]) / leaf)
        kz = np.int64((points[p, 2] - lo[2]) / leaf)
        codes[p] = _spread_bits(kx) | (_spread_bits(ky) << 1) | (_spread_bits(kz) << 2)
    order = np.argsort(codes, kind="mergesort")
    pts = points[order].copy()
    codes = codes[order]
    # Nodes per level (until at most MAX_ROOTS remain), then the flat node arrays.
    counts = np.zeros(MAX_LEVELS, dtype=np.int64)
    levels = 0
    for level in range(MAX_LEVELS):
        shift = 3 * level
        c = 1
        for p in range(1, n):
            if (codes[p] >> shift) != (codes[p - 1] >> shift):
                c += 1
        counts[level] = c
        levels = level + 1
        if c <= MAX_ROOTS:
            break
    total = counts[:levels].sum()
    start = np.empty(total, dtype=np.int64)
    end = np.empty(total, dtype=np.int64)
    cstart = np.full(total, -1, dtype=np.int64)
    cend = np.full(total, -1, dtype=np.int64)
    m = 0
    first = 0
    prev_first = 0
    for level in range(levels):
        first = m
        shift = 3 * level
        p = 0
        child = prev_first
        while p < n:
            q = p + 1
            key = codes[p] >> shift
            while q < n and (codes[q] >> shift) == key:
                q += 1
            start[m] = p
            end[m] = q
            if level > 0:
                cstart[m] = child
                while child < first and end[child] <= q:
                    child += 1
                cend[m] = child
            m += 1
            p = q
        prev_first = first
    centre = np.empty((m, 3))
    radius = np.empty(m)
    for node in range(m):
        a, b = start[node], end[node]
        for ax in range(3):
            centre[node, ax] = 0.5 * (pts[a:b, ax].min() + pts[a:b, ax].max())
        r2 = 0.0
        for p in range(a, b):
            dx = pts[p, 0] - centre[node, 0]
            dy = pts[p, 1] - centre[node, 1]
            dz = pts[p, 2] - centre[node, 2]
            r2 = max(r2, dx * dx + dy * dy + dz * dz)
        radius[node] = np.sqrt(r2) * (1.0 + 1e-12) + 1e-15
    roots = np.arange(first, m)
    return pts, start, end, cstart, cend, centre, radius, roots


def build_point_tree(points: np.ndarray, leaf: float = 0.006) -> PointTree:
    """The :class:`PointTree` of points (n >= 1, 3) with leaf cells of side ``leaf`` (m)."""
    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    if len(pts) == 0:
        raise ValueError("build_point_tree needs at least one point")
    return PointTree(*_build(pts, float(leaf)))
