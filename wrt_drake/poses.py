"""Rigid-transform helpers on 4x4 homogeneous matrices (numpy only, no pydrake).

Monogram notation: ``X_AB`` is the pose of frame B in frame A, ``p_AQ`` the position of point Q in A, and
``X_AC = X_AB @ X_BC``. A planar object pose ``w = (x, y, theta)`` is the pose ``X_WO`` of the object frame O
in the world W: a translation (x, y, 0) and a rotation theta about the world z axis.
"""

from __future__ import annotations

import numpy as np


def rotation_x(angle: float) -> np.ndarray:
    """3x3 rotation about x by ``angle`` radians."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle: float) -> np.ndarray:
    """3x3 rotation about y by ``angle`` radians."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(angle: float) -> np.ndarray:
    """3x3 rotation about z by ``angle`` radians."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Drake's RollPitchYaw convention: ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``."""
    return rotation_z(yaw) @ rotation_y(pitch) @ rotation_x(roll)


def rpy_from_rotation(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rotation_rpy`: (roll, pitch, yaw), pitch in [-pi/2, pi/2]; at gimbal lock
    (pitch = +-pi/2) roll is 0 and the rotation about z goes into yaw."""
    R = np.asarray(R, dtype=float)
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if abs(np.cos(pitch)) < 1e-12:
        return np.array([0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])])
    return np.array([np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])])


def transform(R: np.ndarray | None = None, p: np.ndarray | None = None) -> np.ndarray:
    """4x4 transform from a rotation matrix and a translation (either may be omitted)."""
    X = np.eye(4)
    if R is not None:
        X[:3, :3] = R
    if p is not None:
        X[:3, 3] = p
    return X


def transform_from_xyz_rpy(xyz, rpy) -> np.ndarray:
    """4x4 transform from a translation and (roll, pitch, yaw) in radians."""
    return transform(rotation_rpy(*rpy), np.asarray(xyz, dtype=float))


def invert(X: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform (or a stack of them, shape (..., 4, 4))."""
    R = X[..., :3, :3]
    p = X[..., :3, 3]
    Xi = np.zeros_like(X)
    Rt = np.swapaxes(R, -1, -2)
    Xi[..., :3, :3] = Rt
    Xi[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, p)
    Xi[..., 3, 3] = 1.0
    return Xi


def planar_pose_matrix(x: float, y: float, theta: float) -> np.ndarray:
    """``X_WO`` for the planar pose (x, y, theta)."""
    return transform(rotation_z(theta), np.array([x, y, 0.0]))


def planar_pose_from_matrix(X_WO: np.ndarray) -> np.ndarray:
    """(x, y, theta) of a transform, projecting its rotation onto the world z axis."""
    return np.array([X_WO[0, 3], X_WO[1, 3], np.arctan2(X_WO[1, 0], X_WO[0, 0])])


def wrap_angle(angle):
    """Wrap to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def compose_planar(w_a, w_b) -> np.ndarray:
    """Planar composition ``w_a (+) w_b``: the pose ``w_b`` expressed in frame ``w_a``, returned in world."""
    xa, ya, ta = w_a
    xb, yb, tb = w_b
    c, s = np.cos(ta), np.sin(ta)
    return np.array([xa + c * xb - s * yb, ya + s * xb + c * yb, float(wrap_angle(ta + tb))])


def relative_planar(w_a, w_b) -> np.ndarray:
    """``w_a^-1 (+) w_b``: the pose ``w_b`` expressed in the frame of ``w_a``."""
    xa, ya, ta = w_a
    xb, yb, tb = w_b
    c, s = np.cos(ta), np.sin(ta)
    dx, dy = xb - xa, yb - ya
    return np.array([c * dx + s * dy, -s * dx + c * dy, float(wrap_angle(tb - ta))])


def rotation_angle(R: np.ndarray):
    """The angle (rad, in [0, pi]) of a rotation matrix, or of each of a stack of them (shape (..., 3, 3)):
    ``arccos((tr R - 1) / 2)``, the cosine clipped into [-1, 1] against rounding."""
    return np.arccos(np.clip((np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0))


def rotation_angle_between(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """The angle (rad) of the rotation that takes ``R_a`` to ``R_b``: that of ``R_a^T R_b``."""
    return float(rotation_angle(R_a.T @ R_b))


def slerp_rotation(R0: np.ndarray, R1: np.ndarray, s: float) -> np.ndarray:
    """Rotation a fraction ``s`` of the way from ``R0`` to ``R1`` along the geodesic (:func:`slerp_rotations`)."""
    return slerp_rotations(R0, R1, (s,))[0]


def slerp_rotations(R0: np.ndarray, R1: np.ndarray, fractions) -> list[np.ndarray]:
    """The rotations the fractions ``fractions`` of the way from ``R0`` to ``R1`` along the geodesic:
    ``R0 exp(s angle [k]x)``, with ``angle [k]x`` the axis-angle of ``R = R0^T R1`` (found once for all the
    fractions; Rodrigues' formula ``exp(a [k]x) = I + sin(a) [k]x + (1 - cos(a)) [k]x^2``). ``R0`` itself
    below 1e-9 rad; near a half turn the axis comes from the symmetric part of ``R``."""
    if len(fractions) == 0:
        return []
    R = R0.T @ R1
    angle = rotation_angle(R)
    if angle < 1e-9:
        return [R0.copy() for _ in fractions]
    if np.pi - angle < 1e-6:
        # Axis from the symmetric part for a half-turn.
        w, v = np.linalg.eigh((R + R.T) / 2.0)
        axis = v[:, np.argmax(w)]
    else:
        axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2.0 * np.sin(angle))
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return [R0 @ (np.eye(3) + np.sin(s * angle) * K + (1.0 - np.cos(s * angle)) * K @ K) for s in fractions]
