"""WAM forward kinematics, geometric Jacobian and a damped-least-squares IK step, in plain numpy.

The chain is :data:`~wrt_drake.robot.barrett.WAM_DH` (standard DH, ``A_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``)
behind the base pose ``X_WB`` and ``X_B0``, with the hand frame H at ``X_7H``:

    X_WH(q) = X_WB X_B0 A_1(q_1) ... A_7(q_7) X_7H.

Joint i turns about the z axis ``z_{i-1}`` of DH frame i-1 through its origin ``o_{i-1}`` (both in world), so
the geometric Jacobian of H (``[v_H; w]`` = J dq, world frame) has the columns

    J_i = [z_{i-1} x (p_H - o_{i-1}); z_{i-1}].

:func:`solve_dls` moves from a seed by damped least squares (Levenberg-Marquardt),

    dq = J^T (J J^T + lambda^2 I)^-1 e,   e = [p* - p_H; log(R* R_H^T)],

each step clipped to ``MAX_STEP_RAD`` and to the joint limits (a joint at a limit that the step pushes outward
is held there and left out of the next steps), until the position error is below ``POSITION_EPS_M`` and the
rotation error below ``ANGLE_EPS_RAD``, far inside the IK's 1 mm / 0.01 rad tolerance. Near the seed (the next
1 cm sample of a path) it converges in two or three steps; the step of least joint motion makes the solution
the local one the previous sample's branch continues into. It returns None when it does not converge, and the
caller falls back to an optimiser (:mod:`wrt_drake.systems.wam_kinematics`).
"""

from __future__ import annotations

import math

import numpy as np

from wrt_drake.robot import barrett

#: Convergence thresholds of :func:`solve_dls` (m, rad).
POSITION_EPS_M = 1e-6
ANGLE_EPS_RAD = 1e-6
#: Largest change of any joint in one step (rad): keeps the linearisation valid from a far seed.
MAX_STEP_RAD = 0.3
#: Damping ``lambda`` of the least-squares step (m or rad): small, so steps near the solution are Newton steps,
#: but it bounds the step near a singular configuration.
DAMPING = 1e-3
#: Steps :func:`solve_dls` takes at most before it gives up.
MAX_ITERATIONS = 30
#: It gives up earlier when ``STALL_STEPS`` steps did not shrink the error ``|e|`` by ``STALL_FACTOR`` (an
#: unreachable target: the error stops shrinking within a few steps).
STALL_STEPS = 4
STALL_FACTOR = 0.9

_DH = np.array([(row.a, math.cos(row.alpha), math.sin(row.alpha), row.d) for row in barrett.WAM_DH])


class WamChain:
    """The WAM's kinematic chain with its base at ``X_WB`` (4x4, world)."""

    def __init__(self, X_WB: np.ndarray):
        self.X_WB = np.asarray(X_WB, dtype=float)
        self._X_W0 = self.X_WB @ barrett.X_B0
        self._X_7H = np.asarray(barrett.X_7H, dtype=float)
        a, ca, sa, d = _DH.T
        # The constant entries of the seven A_i (see frames()).
        self._A = np.zeros((7, 4, 4))
        self._A[:, 2, 1], self._A[:, 2, 2], self._A[:, 2, 3], self._A[:, 3, 3] = sa, ca, d, 1.0
        self._a, self._ca, self._sa = a, ca, sa

    def frames(self, q: np.ndarray) -> np.ndarray:
        """``X_W0, X_W1, ..., X_W7`` (8x4x4): the DH frames in world for joint angles ``q``, with
        ``A_i = [[c, -s ca, s sa, a c], [s, c ca, -c sa, a s], [0, sa, ca, d], [0, 0, 0, 1]]``
        (``c, s`` of ``q_i``; ``ca, sa`` of ``alpha_i``)."""
        c, s = np.cos(q), np.sin(q)
        A = self._A.copy()
        A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = c, -s * self._ca, s * self._sa, self._a * c
        A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = s, c * self._ca, -c * self._sa, self._a * s
        out = np.empty((8, 4, 4))
        out[0] = X = self._X_W0
        for i in range(7):
            out[i + 1] = X = X @ A[i]
        return out

    def hand_pose(self, q: np.ndarray) -> np.ndarray:
        """``X_WH(q)`` (4x4)."""
        return self.frames(q)[-1] @ self._X_7H

    def hand_pose_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``X_WH(q)`` and the 6x7 geometric Jacobian ``[v; w]`` of H in world (see the module docstring)."""
        frames = self.frames(q)
        X_WH = frames[-1] @ self._X_7H
        z = frames[:7, :3, 2]                                  # 7x3: z_{i-1}
        r = X_WH[:3, 3] - frames[:7, :3, 3]                    # 7x3: p_H - o_{i-1}
        J = np.empty((6, 7))
        J[0] = z[:, 1] * r[:, 2] - z[:, 2] * r[:, 1]
        J[1] = z[:, 2] * r[:, 0] - z[:, 0] * r[:, 2]
        J[2] = z[:, 0] * r[:, 1] - z[:, 1] * r[:, 0]
        J[3:] = z.T
        return X_WH, J


def rotation_log(R: np.ndarray) -> np.ndarray:
    """The rotation vector ``theta * axis`` of the rotation matrix ``R`` (``|theta| <= pi``)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    wx, wy, wz = 0.5 * (r21 - r12), 0.5 * (r02 - r20), 0.5 * (r10 - r01)
    s = math.sqrt(wx * wx + wy * wy + wz * wz)                 # sin(theta)
    c = max(-1.0, min(1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    theta = math.atan2(s, c)
    if s > 1e-9:
        k = theta / s
        return np.array((wx * k, wy * k, wz * k))
    if c > 0.0:
        return np.array((wx, wy, wz))                          # theta ~ 0: log(R) ~ the skew part
    # theta ~ pi: the axis is the column of (R + I) / 2 = a a^T with the largest norm.
    B = 0.5 * (np.asarray(R) + np.eye(3))
    column = B[:, int(np.argmax(np.diag(B)))]
    return math.pi * column / np.linalg.norm(column)


def pose_error(X_target: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``[p* - p; log(R* R^T)]`` (m, rad; world frame)."""
    e = np.empty(6)
    e[:3] = X_target[:3, 3] - X[:3, 3]
    e[3:] = rotation_log(X_target[:3, :3] @ X[:3, :3].T)
    return e


def solve_dls(chain: WamChain, X_WH: np.ndarray, q_seed: np.ndarray, q_lower: np.ndarray,
              q_upper: np.ndarray) -> np.ndarray | None:
    """Joint angles within ``[q_lower, q_upper]`` putting H at ``X_WH`` (to ``POSITION_EPS_M`` and
    ``ANGLE_EPS_RAD``), reached from ``q_seed`` by damped least-squares steps; None if they do not converge
    within ``MAX_ITERATIONS``, or stall (see ``STALL_STEPS``)."""
    X_WH = np.asarray(X_WH, dtype=float)
    q = np.clip(np.asarray(q_seed, dtype=float), q_lower, q_upper)
    damping = DAMPING * DAMPING * np.eye(6)
    errors = []
    for _ in range(MAX_ITERATIONS):
        X, J = chain.hand_pose_and_jacobian(q)
        e = pose_error(X_WH, X)
        if e[:3] @ e[:3] < POSITION_EPS_M ** 2 and e[3:] @ e[3:] < ANGLE_EPS_RAD ** 2:
            return q
        errors.append(math.sqrt(e @ e))
        if len(errors) > STALL_STEPS and errors[-1] > STALL_FACTOR * errors[-1 - STALL_STEPS]:
            return None
        dq = J.T @ np.linalg.solve(J @ J.T + damping, e)
        # Hold the joints at a limit that the step pushes further out, and solve again without them.
        held = ((q <= q_lower) & (dq < 0.0)) | ((q >= q_upper) & (dq > 0.0))
        if held.any():
            J_free = J * ~held
            dq = J_free.T @ np.linalg.solve(J_free @ J_free.T + damping, e)
        largest = np.max(np.abs(dq))
        if largest > MAX_STEP_RAD:
            dq *= MAX_STEP_RAD / largest
        q = np.clip(q + dq, q_lower, q_upper)
    return None
