"""Hand paths: straight Cartesian segments between hand poses (positions linear, rotations by slerp,
:func:`~wrt_drake.poses.slerp_rotation`)."""

from __future__ import annotations

import numpy as np

from wrt_drake import poses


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
            X[:3, :3] = poses.slerp_rotation(X0[:3, :3], X1[:3, :3], s)
            X[:3, 3] = (1.0 - s) * X0[:3, 3] + s * X1[:3, 3]
            samples.append(X)
            towards.append(i)
    return np.stack(samples), np.array(towards)
