"""The space swept by the hand near the object: the estimator's fast path for swept-path sampling.

``region_swept_points`` samples the volume swept by the hand's surface points along a path like
:func:`~wrt_drake.geometry.hand_points.swept_points` (consecutive configurations at most ``max_step`` apart
for every point, one point per ``max_step`` voxel), but only inside a region where the object can be at
some pose of the belief grid: a vertical cylinder of radius ``radius`` about ``center_xy`` below ``z_max``.
Points outside it cannot touch the object at any pose, so leaving them out changes no penetration depth.
It works in one compiled pass (transform, cull, mark voxels) instead of building every point first.

The estimator sweeps each aspect's path once per part of a belief (its fine window and its coarse remainder),
with regions of different centres: the link poses along the resampled path depend on the path alone, so
:func:`swept_link_poses` keeps the last few (keyed by the path's bytes, the links and the step) and the
second sweep only marks its voxels. Interpolated orientations share their segment's axis-angle
(:func:`~wrt_drake.poses.slerp_rotations`, which :func:`~wrt_drake.poses.slerp_rotation` also is), so the same bits.
"""

from __future__ import annotations

from collections import OrderedDict

import numba
import numpy as np

from wrt_drake import poses
from wrt_drake.geometry.hand_points import HAND_LINKS, hand_link_poses, hand_surface_points

#: Bound on how far any hand point moves per radian of hand rotation, and per radian of a finger joint.
HAND_RADIUS_M = 0.22
FINGER_RADIUS_M = 0.13
#: How many swept paths' link poses :func:`swept_link_poses` keeps (an update sweeps at most 4 aspects twice).
LINK_POSE_MEMO_SIZE = 8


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
        fractions = [m / pieces for m in range(1, pieces)]
        for t, R in zip(fractions, poses.slerp_rotations(X0[:3, :3], X1[:3, :3], fractions)):
            X = np.eye(4)
            X[:3, :3] = R
            X[:3, 3] = (1.0 - t) * X0[:3, 3] + t * X1[:3, 3]
            X_out.append(X)
            q_out.append((1.0 - t) * q0 + t * q1)
        X_out.append(X1)
        q_out.append(q1)
        travelled = 0.0
    return np.stack(X_out), np.stack(q_out)


_link_pose_memo: OrderedDict = OrderedDict()


def swept_link_poses(X_WH_path: np.ndarray, hand_q_path: np.ndarray, links: tuple[str, ...],
                     max_step: float) -> np.ndarray:
    """``X_WB`` (K, L, 4, 4), C-contiguous and read-only: the pose in W of each of the ``links`` at every
    configuration of the path resampled to ``max_step`` (:func:`resample_path`), ``X_WH X_HB(q)``. The last
    :data:`LINK_POSE_MEMO_SIZE` are kept, keyed by the path's float64 bytes and shapes, the links and the
    step: a changed input is a new entry."""
    X = np.ascontiguousarray(X_WH_path, dtype=float)
    q = np.ascontiguousarray(hand_q_path, dtype=float)
    key = (X.shape, q.shape, X.tobytes(), q.tobytes(), tuple(links), float(max_step))
    found = _link_pose_memo.get(key)
    if found is not None:
        _link_pose_memo.move_to_end(key)
        return found
    X_path, q_path = resample_path(X, q, max_step)
    X_HB = hand_link_poses(q_path)
    X_WB = np.ascontiguousarray(np.stack([X_path @ X_HB[name] for name in links], axis=1))
    X_WB.setflags(write=False)
    _link_pose_memo[key] = X_WB
    while len(_link_pose_memo) > LINK_POSE_MEMO_SIZE:
        _link_pose_memo.popitem(last=False)
    return X_WB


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
    surface = hand_surface_points()
    points_B = np.concatenate([surface[name] for name in links])
    link_of_point = np.concatenate([np.full(len(surface[name]), i, dtype=np.int64) for i, name in enumerate(links)])
    X_WB = swept_link_poses(X_WH_path, hand_q_path, links, max_step)
    lo = np.array([center_xy[0] - radius, center_xy[1] - radius, z_min])
    shape = np.ceil((np.array([2 * radius, 2 * radius, z_max - z_min])) / max_step).astype(np.int64) + 1
    occupied = np.zeros(tuple(shape), dtype=np.bool_)
    found = np.empty((min(int(np.prod(shape)), 200_000), 3), dtype=np.int64)
    args = (points_B, link_of_point, X_WB, float(center_xy[0]), float(center_xy[1]),
            float(radius), float(z_max), lo, float(max_step), shape)
    count = _mark(*args, occupied, found)
    if count > len(found):  # rare: more voxels than the buffer; take them from the occupancy grid
        return lo + (np.argwhere(occupied) + 0.5) * max_step
    return lo + (found[:count] + 0.5) * max_step
