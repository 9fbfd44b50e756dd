"""Where the hand may move at full speed: clear of everything the belief says the object may occupy (no pydrake).

The object's region under a belief is the union, over the most probable cells that hold ``mass`` of the
belief (:func:`believed_region`), of a vertical cylinder about each cell's position ``(x_i, y_i)``: radius
``r = r_O + h_xy`` (``r_O``: the object's largest horizontal distance from its origin, any orientation;
``h_xy = |(dx, dy)| / 2``: half a cell's diagonal, since the pose may be anywhere in its cell), from the table
top ``z = 0`` up to the object's top ``z_top``. The distance of a point ``p`` to that region
(:meth:`ObjectRegion.distance`) is ``sqrt(max(0, d_xy(p) - r)^2 + max(0, p_z - z_top)^2)`` with
``d_xy(p) = min_i |p_xy - c_i|``: the distance to the nearest cylinder (the nearest centre in the plane gives the
nearest cylinder, since the distance to a cylinder grows with the horizontal distance to its axis). ``d_xy`` is
read from a raster of pixel ``h`` (:data:`RASTER_PIXEL_M`; ``scipy.ndimage.distance_transform_edt`` of the
pixels holding a centre, out to ``r +`` :data:`RASTER_PAD_M` beyond them) less ``h sqrt(2)`` (the point and the
centre are each within ``h / sqrt(2)`` of their pixels' centres), and beyond the raster as the distance to the
centres' bounding box: never more than the true distance; at most ``2 h sqrt(2)`` (7 mm) less on the raster,
and beyond it (where the region is at least :data:`RASTER_PAD_M` away) possibly more. A point's
*clearance* (:meth:`ObjectRegion.clearance`) is the smaller of its distance and its height above the table
``p_z``.

A hand path (samples ``X_WH_k``, the hand's joints held) is cleared segment by segment
(:func:`free_segments`): segment ``k -> k+1`` is *free* when every hand surface sample has clearance above
``margin + s_k / 2`` at both ends, ``s_k`` a bound on the displacement of any hand sample over the segment (a
point moving from ``a`` to ``b`` along the segment stays within about ``|b - a| / 2`` of one of them). A free segment is timed
at the robot's full speed, any other at the speed the baseline gives it (:func:`time_profiled_path`), so the
hand is commanded no faster than that wherever it is within the margin of the region; the margin is also what
the hand, lagging its command, has to settle to the slower speed before it can reach the region.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from wrt_drake import poses

RASTER_PIXEL_M = 0.0025
"""Pixel of the raster of the horizontal distance to the believed positions (m)."""

RASTER_PAD_M = 0.25
"""How far beyond the cylinders the raster reaches (m); farther points use the centres' bounding box."""

MIN_SEGMENT_TIME_S = 1e-4
"""Shortest time between two samples of a timed path (s), so that the times strictly increase (the same as
:data:`wrt_drake.task.execution_machine.MIN_SEGMENT_TIME_S`)."""


@dataclass(frozen=True)
class SpeedLimits:
    """How fast a path may be followed: the hand's Cartesian speed ``linear_m_s``, its rotation speed
    ``angular_rad_s`` and the joint speeds ``joint_rad_s`` (per joint; m/s for prismatic joints)."""

    linear_m_s: float
    angular_rad_s: float
    joint_rad_s: np.ndarray


@dataclass(frozen=True)
class ObjectRegion:
    """The space the object may occupy under a belief (see the module docstring): vertical cylinders of radius
    ``radius_m`` about ``centres_xy`` (N, 2), from the table top ``z = 0`` up to ``top_m``."""

    centres_xy: np.ndarray
    radius_m: float
    top_m: float

    def __post_init__(self):
        centres = np.asarray(self.centres_xy, dtype=float).reshape(-1, 2)
        if len(centres) == 0:
            raise ValueError("an object region needs at least one believed position")
        object.__setattr__(self, "centres_xy", centres)
        low, high = centres.min(axis=0), centres.max(axis=0)
        pad = self.radius_m + RASTER_PAD_M
        origin = low - pad
        shape = np.ceil((high + pad - origin) / RASTER_PIXEL_M).astype(int) + 1
        empty = np.ones(shape, dtype=bool)
        pixels = np.floor((centres - origin) / RASTER_PIXEL_M).astype(int)
        empty[pixels[:, 0], pixels[:, 1]] = False
        raster = ndimage.distance_transform_edt(empty, sampling=RASTER_PIXEL_M) - RASTER_PIXEL_M * np.sqrt(2.0)
        object.__setattr__(self, "_raster", (origin, raster, low, high))

    def horizontal_distance(self, points_xy: np.ndarray) -> np.ndarray:
        """``d_xy``: a lower bound of each point's (M, 2) horizontal distance to the nearest believed position (m;
        within ``2 h sqrt(2)`` of it on the raster, see the module docstring)."""
        origin, raster, low, high = self._raster
        p = np.asarray(points_xy, dtype=float)
        pixels = np.floor((p - origin) / RASTER_PIXEL_M).astype(int)
        inside = np.all((pixels >= 0) & (pixels < np.array(raster.shape)), axis=1)
        out = np.linalg.norm(np.maximum(np.maximum(low - p, p - high), 0.0), axis=1)   # to the bounding box
        out[inside] = np.maximum(raster[pixels[inside, 0], pixels[inside, 1]], 0.0)
        return out

    def distance(self, points_W: np.ndarray) -> np.ndarray:
        """Distance (m) of each point (M, 3) to the region, 0 inside it (a lower bound within ``2 h sqrt(2)``,
        see the module docstring)."""
        p = np.atleast_2d(np.asarray(points_W, dtype=float))
        horizontal = self.horizontal_distance(p[:, :2]) - self.radius_m
        vertical = p[:, 2] - self.top_m
        return np.hypot(np.maximum(horizontal, 0.0), np.maximum(vertical, 0.0))

    def clearance(self, points_W: np.ndarray) -> np.ndarray:
        """The smaller of each point's distance to the region and its height above the table (m)."""
        p = np.atleast_2d(np.asarray(points_W, dtype=float))
        return np.minimum(self.distance(p), p[:, 2])


def object_extent(vertices_O: np.ndarray) -> tuple[float, float]:
    """``(r_O, z_top)`` of an object's vertices in its frame O (m): the largest horizontal distance from O's
    origin (so the cylinder of that radius holds the object at any orientation about O's z axis) and the
    highest point."""
    v = np.asarray(vertices_O, dtype=float)
    return float(np.hypot(v[:, 0], v[:, 1]).max()), float(v[:, 2].max())


def believed_region(cell_poses: np.ndarray, probabilities: np.ndarray, cell_spacing, object_radius_m: float,
                    object_top_m: float, mass: float) -> ObjectRegion:
    """The region of the most probable cells holding at least ``mass`` of the belief (see the module docstring).

    ``cell_poses`` (..., 3): the cells' poses ``(x, y, theta)``; ``probabilities`` (same leading shape): their
    belief; ``cell_spacing``: the cells' sizes ``(dx, dy, dtheta)``. The cells are taken in decreasing
    probability until their sum reaches ``mass`` (every cell when ``mass >= 1``)."""
    if not 0.0 < mass <= 1.0:
        raise ValueError(f"mass must be within (0, 1], not {mass}")
    w = np.asarray(cell_poses, dtype=float).reshape(-1, 3)
    p = np.asarray(probabilities, dtype=float).reshape(-1)
    order = np.argsort(-p, kind="stable")
    cumulative = np.cumsum(p[order]) / p.sum()
    count = len(order) if mass >= 1.0 else int(np.searchsorted(cumulative, mass) + 1)
    chosen = order[:min(count, len(order))]
    centres = np.unique(np.round(w[chosen, :2], 9), axis=0)
    half_diagonal = 0.5 * float(np.hypot(cell_spacing[0], cell_spacing[1]))
    return ObjectRegion(centres_xy=centres, radius_m=object_radius_m + half_diagonal, top_m=object_top_m)


def hand_clearances(X_WH_path: np.ndarray, points_H: np.ndarray, region: ObjectRegion) -> np.ndarray:
    """Per sample ``k`` of a hand path (K, 4, 4): the smallest clearance of the hand's samples ``points_H``
    (M, 3, in the hand frame H, the hand's joints held) at ``X_WH_k`` (m)."""
    p_W = _points_along(X_WH_path, points_H)
    return region.clearance(p_W.reshape(-1, 3)).reshape(len(X_WH_path), -1).min(axis=1)


def _points_along(X_WH_path: np.ndarray, points_H: np.ndarray) -> np.ndarray:
    """(K, M, 3): ``p_W = R_WH_k p_H + p_WH_k`` for every sample and hand point."""
    X = np.asarray(X_WH_path, dtype=float)
    return np.matmul(np.asarray(points_H, dtype=float)[None], X[:, :3, :3].transpose(0, 2, 1)) + X[:, None, :3, 3]


def free_segments(X_WH_path: np.ndarray, points_H, region: ObjectRegion, margin_m: float) -> np.ndarray:
    """Which segments ``k -> k+1`` (K - 1 booleans) of a hand path keep every hand sample more than
    ``margin_m`` clear of the region and the table, the sweep between the samples included (see the module
    docstring). ``points_H``: the hand's samples in H, (M, 3) or a list of such groups (one per link)."""
    X = np.asarray(X_WH_path, dtype=float)
    single = isinstance(points_H, np.ndarray) and points_H.ndim == 2
    groups = [np.asarray(points_H, dtype=float)] if single else [np.asarray(g, dtype=float) for g in points_H]
    if len(X) < 2:
        return np.zeros(0, dtype=bool)
    R, t = X[:, :3, :3], X[:, :3, 3]
    # The whole hand as a ball of radius ``ball`` about its samples' centroid c: a hand sample moves over a
    # segment by at most |dc| + angle(dR) ball (a rotation about c and a translation).
    every = np.vstack(groups)
    centroid_H = every.mean(axis=0)
    ball = float(np.linalg.norm(every - centroid_H, axis=1).max())
    c_W = R @ centroid_H + t
    turn = np.array([poses.rotation_angle(R[k].T @ R[k + 1]) for k in range(len(X) - 1)])
    sweep = np.linalg.norm(np.diff(c_W, axis=0), axis=1) + turn * ball
    needed = margin_m + 0.5 * np.concatenate([[sweep[0]], np.maximum(sweep[:-1], sweep[1:]), [sweep[-1]]])
    # Each group (link) as a ball about its centroid is at least clearance(centre) - radius clear (the
    # clearance is 1-Lipschitz); only the groups whose ball is not clear enough are checked point by point.
    clearance = np.empty((len(X), len(groups)))
    for g, points in enumerate(groups):
        centre = points.mean(axis=0)
        radius = float(np.linalg.norm(points - centre, axis=1).max())
        clearance[:, g] = region.clearance(R @ centre + t) - radius
        close = np.nonzero(clearance[:, g] <= needed)[0]
        if len(close):
            p_W = _points_along(X[close], points)
            clearance[close, g] = region.clearance(p_W.reshape(-1, 3)).reshape(len(close), -1).min(axis=1)
    per_sample = clearance.min(axis=1)
    return np.minimum(per_sample[:-1], per_sample[1:]) - 0.5 * sweep > margin_m


def segment_time(X_a: np.ndarray, X_b: np.ndarray, q_a: np.ndarray, q_b: np.ndarray, limits: SpeedLimits) -> float:
    """Time (s) of one segment: ``max(|dp| / v, angle(R_a^T R_b) / omega, max_j |dq_j| / vmax_j,
    MIN_SEGMENT_TIME_S)``."""
    dp = np.linalg.norm(X_b[:3, 3] - X_a[:3, 3])
    da = poses.rotation_angle(X_a[:3, :3].T @ X_b[:3, :3])
    dq = np.max(np.abs(q_b - q_a) / limits.joint_rad_s)
    return max(dp / limits.linear_m_s, da / limits.angular_rad_s, dq, MIN_SEGMENT_TIME_S)


def time_profiled_path(q_path: np.ndarray, X_WH_path: np.ndarray, free: np.ndarray, slow: list[SpeedLimits],
                       fast: SpeedLimits) -> np.ndarray:
    """Times (s) at which to reach each sample of a path, from ``t_0 = 0``: segment ``k`` takes
    ``segment_time(slow[k])`` (its baseline limits), or where ``free[k]`` the shorter of that and
    ``segment_time(fast)``, so no segment is slower than the baseline's."""
    times = [0.0]
    for k in range(1, len(q_path)):
        ends = (X_WH_path[k - 1], X_WH_path[k], q_path[k - 1], q_path[k])
        duration = segment_time(*ends, slow[k - 1])
        if free[k - 1]:
            duration = min(duration, segment_time(*ends, fast))
        times.append(times[-1] + duration)
    return np.array(times)
