"""Goal grasps: the set ``G`` of hand-object poses that count as a successful grasp.

A goal grasp is a hand pose ``X_OH*`` in the object frame plus a tolerance region. The actual grasp
``X_OH`` is compared through the displacement ``X_err = X_OH @ inv(X_OH*)`` (expressed in O): its planar
part ``(dx, dy, dtheta)`` must lie inside the tolerance box, and its out-of-plane part (height change, tilt)
must be small. For a rotationally symmetric object every rotation of the goal about O's z axis is also a
goal, so ``dtheta`` is ignored and ``(dx, dy)`` is measured after removing that rotation (it is then the
displacement of the hand off the object's axis).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAX_TILT_RAD = np.deg2rad(20.0)
MAX_DZ_M = 0.03


@dataclass(frozen=True)
class GoalRegion:
    """A region of planar grasp displacements ``e = (ex, ey, etheta)`` about the goal grasp ``X_OH``:
    half-widths ``x``, ``y`` (m) in the object frame and ``theta`` (rad) about ``center`` (default zero; a
    calibrated goal set ``W_G`` may be lopsided, see :mod:`wrt_drake.task.goal_calibration`), and a ``shape``:
    with ``u_k = |e_k - c_k| / h_k``, ``box`` is ``max_k u_k <= 1``, ``ellipsoid`` is ``sum_k u_k^2 <= 1``,
    ``diamond`` is ``sum_k u_k <= 1`` (over x, y and, unless ``symmetric``, theta)."""

    X_OH: np.ndarray
    x: float
    y: float
    theta: float
    symmetric: bool = False
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shape: str = "box"

    def __post_init__(self):
        if self.shape not in SHAPE_EXPONENTS:
            raise ValueError(f"goal region shape must be one of {', '.join(SHAPE_EXPONENTS)}, got {self.shape!r}")

    @property
    def exponent(self) -> float:
        """The ``p`` of the shape's ``p``-norm ball (inf, 2 or 1)."""
        return SHAPE_EXPONENTS[self.shape]


#: Goal-region shapes and their norms' exponents.
SHAPE_EXPONENTS = {"box": np.inf, "ellipsoid": 2.0, "diamond": 1.0}


def inside_shape(u: np.ndarray, exponent: float) -> np.ndarray:
    """Whether the normalised offsets ``u`` (..., n), ``u_k = |e_k - c_k| / h_k``, lie in the unit ball of the
    ``exponent``-norm (a small relative tolerance keeps a ball's own calibration points inside)."""
    if np.isinf(exponent):
        return np.all(u <= 1.0, axis=-1)
    return np.sum(u ** exponent, axis=-1) <= 1.0 + 1e-9


@dataclass(frozen=True)
class GraspError:
    """How far an actual grasp is from the goal: planar ``dx, dy`` (m), ``dtheta`` (rad), height ``dz`` (m)
    and ``tilt`` (rad) of the hand relative to the goal."""

    dx: float
    dy: float
    dtheta: float
    dz: float
    tilt: float

    def to_dict(self) -> dict:
        return {k: float(v) for k, v in self.__dict__.items()}


def grasp_error(X_OH_actual: np.ndarray, region: GoalRegion) -> GraspError:
    """The displacement ``X_err = X_OH_actual @ inv(X_OH*)`` as a :class:`GraspError`."""
    X_OH_goal = region.X_OH
    R_err = X_OH_actual[:3, :3] @ X_OH_goal[:3, :3].T
    dtheta = float(np.arctan2(R_err[1, 0], R_err[0, 0]))
    tilt = float(np.arccos(np.clip(R_err[2, 2], -1.0, 1.0)))
    p_actual, p_goal = X_OH_actual[:3, 3], X_OH_goal[:3, 3]
    if region.symmetric:
        # Rotate the actual grasp back about O's z axis by its heading error: what remains is real offset.
        c, s = np.cos(-dtheta), np.sin(-dtheta)
        p_actual = np.array([c * p_actual[0] - s * p_actual[1], s * p_actual[0] + c * p_actual[1], p_actual[2]])
        d = p_actual - p_goal
        return GraspError(dx=float(d[0]), dy=float(d[1]), dtheta=0.0, dz=float(d[2]), tilt=tilt)
    d = p_actual - R_err @ p_goal
    return GraspError(dx=float(d[0]), dy=float(d[1]), dtheta=dtheta, dz=float(p_actual[2] - p_goal[2]), tilt=tilt)


def in_goal_region(error: GraspError, region: GoalRegion) -> bool:
    """Whether a grasp with this error is in ``G``."""
    cx, cy, ct = region.center
    u = [abs(error.dx - cx) / region.x, abs(error.dy - cy) / region.y]
    if not region.symmetric:
        u.append(abs(error.dtheta - ct) / region.theta)
    planar = bool(inside_shape(np.array(u), region.exponent))
    return bool(planar and abs(error.dz) <= MAX_DZ_M and error.tilt <= MAX_TILT_RAD)
