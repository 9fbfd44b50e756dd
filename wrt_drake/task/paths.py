"""Hand paths: straight Cartesian segments between hand poses (positions linear, rotations by slerp)."""

from __future__ import annotations

import numpy as np

from wrt_drake import poses


def slerp_rotation(R0: np.ndarray, R1: np.ndarray, s: float) -> np.ndarray:
    """Rotation a fraction ``s`` of the way from ``R0`` to ``R1`` along the geodesic."""
    R = R0.T @ R1
    angle = np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))
    if angle < 1e-9:
        return R0.copy()
    if np.pi - angle < 1e-6:
        # Axis from the symmetric part for a half-turn.
        w, v = np.linalg.eigh((R + R.T) / 2.0)
        axis = v[:, np.argmax(w)]
    else:
        axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2.0 * np.sin(angle))
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = s * angle
    return R0 @ (np.eye(3) + np.sin(a) * K + (1.0 - np.cos(a)) * K @ K)


def densify_cartesian(X_WH_waypoints: np.ndarray, max_step: float = 0.01,
                      max_angle_step: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Sample straight Cartesian segments through the waypoints.

    Returns ``(X_WH_samples (N,4,4), waypoint_index (N,))`` where ``waypoint_index[k]`` is the index of the
    waypoint that sample k moves toward (0 for the first sample).
    """
    samples = [X_WH_waypoints[0]]
    towards = [0]
    for i in range(1, len(X_WH_waypoints)):
        X0, X1 = X_WH_waypoints[i - 1], X_WH_waypoints[i]
        distance = np.linalg.norm(X1[:3, 3] - X0[:3, 3])
        angle = poses.rotation_angle_between(X0[:3, :3], X1[:3, :3])
        steps = max(1, int(np.ceil(max(distance / max_step, angle / max_angle_step))))
        for k in range(1, steps + 1):
            s = k / steps
            X = np.eye(4)
            X[:3, :3] = slerp_rotation(X0[:3, :3], X1[:3, :3], s)
            X[:3, 3] = (1.0 - s) * X0[:3, 3] + s * X1[:3, 3]
            samples.append(X)
            towards.append(i)
    return np.stack(samples), np.array(towards)
