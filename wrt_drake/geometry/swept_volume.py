"""The space swept by the hand near the object: the estimator's fast path for swept-path sampling.

``region_swept_points`` samples the volume swept by the hand's surface points along a path like
:func:`~wrt_drake.geometry.hand_points.swept_points` (consecutive configurations at most ``max_step`` apart
for every point, one point per ``max_step`` voxel), but only inside a region where the object can be at
some pose of the belief grid: a vertical cylinder of radius ``radius`` about ``center_xy`` below ``z_max``.
Points outside it cannot touch the object at any pose, so leaving them out changes no penetration depth.
It works in one compiled pass (transform, cull, mark voxels) instead of building every point first.
"""

from __future__ import annotations

import numba
import numpy as np

from wrt_drake import poses
from wrt_drake.geometry.hand_points import HAND_LINKS, hand_link_poses, hand_surface_points

#: Bound on how far any hand point moves per radian of hand rotation, and per radian of a finger joint.
HAND_RADIUS_M = 0.22
FINGER_RADIUS_M = 0.13


def _step_bounds(X: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Upper bound on the displacement of any hand point between consecutive configurations:
    ``|dt| + r_hand * angle(dR) + r_finger * max|dq|``."""
    dt = np.linalg.norm(np.diff(X[:, :3, 3], axis=0), axis=1)
    R = np.einsum("kji,kjl->kil", X[:-1, :3, :3], X[1:, :3, :3])
    angle = poses.rotation_angle(R)
    dq = np.max(np.abs(np.diff(q, axis=0)), axis=1) if q.shape[1] else np.zeros(len(dt))
    return dt + HAND_RADIUS_M * angle + FINGER_RADIUS_M * dq


def resample_path(X_WH_path: np.ndarray, hand_q_path: np.ndarray, max_step: float):
    """Configurations along the path such that no hand point moves more than ``max_step`` between
    consecutive ones: redundant samples are dropped (the motion since the last kept sample, bounded by the
    sum of the step bounds, stays within ``max_step``) and intermediate ones are interpolated (positions and
    joint angles linearly, orientations by slerp) where two recorded samples are too far apart."""
    X_WH_path, hand_q_path = np.asarray(X_WH_path, dtype=float), np.asarray(hand_q_path, dtype=float)
    if len(X_WH_path) < 2:
        return X_WH_path, hand_q_path
    steps = _step_bounds(X_WH_path, hand_q_path)
    X_out, q_out = [X_WH_path[0]], [hand_q_path[0]]
    travelled = 0.0
    K = len(X_WH_path)
    for k in range(1, K):
        travelled += steps[k - 1]
        if k < K - 1 and travelled + steps[k] <= max_step:
            continue  # the next sample is still within max_step of the last kept one
        pieces = max(1, int(np.ceil(steps[k - 1] / max_step))) if steps[k - 1] > max_step else 1
        X0, X1, q0, q1 = X_WH_path[k - 1], X_WH_path[k], hand_q_path[k - 1], hand_q_path[k]
        for m in range(1, pieces):
            t = m / pieces
            X = np.eye(4)
            X[:3, :3] = poses.slerp_rotation(X0[:3, :3], X1[:3, :3], t)
            X[:3, 3] = (1.0 - t) * X0[:3, 3] + t * X1[:3, 3]
            X_out.append(X)
            q_out.append((1.0 - t) * q0 + t * q1)
        X_out.append(X1)
        q_out.append(q1)
        travelled = 0.0
    return np.stack(X_out), np.stack(q_out)


@numba.njit(cache=True)
def _mark(points_B, link_of_point, X_WB, cx, cy, radius, z_max, lo, voxel, shape, occupied, found):
    """Mark the voxels the points visit; append each newly marked voxel's index to ``found``."""
    K = X_WB.shape[0]
    r2 = radius * radius
    count = 0
    for k in range(K):
        for n in range(points_B.shape[0]):
            X = X_WB[k, link_of_point[n]]
            px, py, pz = points_B[n, 0], points_B[n, 1], points_B[n, 2]
            x = X[0, 0] * px + X[0, 1] * py + X[0, 2] * pz + X[0, 3]
            y = X[1, 0] * px + X[1, 1] * py + X[1, 2] * pz + X[1, 3]
            z = X[2, 0] * px + X[2, 1] * py + X[2, 2] * pz + X[2, 3]
            if z > z_max or (x - cx) ** 2 + (y - cy) ** 2 > r2:
                continue
            i = int((x - lo[0]) / voxel)
            j = int((y - lo[1]) / voxel)
            m = int((z - lo[2]) / voxel)
            if 0 <= i < shape[0] and 0 <= j < shape[1] and 0 <= m < shape[2] and not occupied[i, j, m]:
                occupied[i, j, m] = True
                if count < found.shape[0]:
                    found[count, 0] = i
                    found[count, 1] = j
                    found[count, 2] = m
                count += 1
    return count


def region_swept_points(X_WH_path: np.ndarray, hand_q_path: np.ndarray, links=None, max_step: float = 0.003,
                        center_xy=(0.0, 0.0), radius: float = 0.3, z_max: float = 0.3,
                        z_min: float = -0.05) -> np.ndarray:
    """Voxel centres (M, 3) of the space the chosen links sweep inside the region (module docstring)."""
    links = HAND_LINKS if links is None else tuple(links)
    X_path, q_path = resample_path(np.asarray(X_WH_path, dtype=float), np.asarray(hand_q_path, dtype=float),
                                   max_step)
    surface = hand_surface_points()
    points_B = np.concatenate([surface[name] for name in links])
    link_of_point = np.concatenate([np.full(len(surface[name]), i, dtype=np.int64) for i, name in enumerate(links)])
    X_HB = hand_link_poses(q_path)
    X_WB = np.stack([X_path @ X_HB[name] for name in links], axis=1)          # (K, L, 4, 4)
    lo = np.array([center_xy[0] - radius, center_xy[1] - radius, z_min])
    shape = np.ceil((np.array([2 * radius, 2 * radius, z_max - z_min])) / max_step).astype(np.int64) + 1
    occupied = np.zeros(tuple(shape), dtype=np.bool_)
    found = np.empty((min(int(np.prod(shape)), 200_000), 3), dtype=np.int64)
    args = (points_B, link_of_point, np.ascontiguousarray(X_WB), float(center_xy[0]), float(center_xy[1]),
            float(radius), float(z_max), lo, float(max_step), shape)
    count = _mark(*args, occupied, found)
    if count > len(found):  # rare: more voxels than the buffer; take them from the occupancy grid
        return lo + (np.argwhere(occupied) + 0.5) * max_step
    return lo + (found[:count] + 0.5) * max_step
