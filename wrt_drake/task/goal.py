"""Goal grasps: the set ``G`` of hand-object poses that count as a successful grasp.

A goal grasp is a hand pose ``X_OH*`` in the object frame plus a tolerance region. The actual grasp
``X_OH`` is compared through the displacement ``X_err = X_OH @ inv(X_OH*)`` (expressed in O): its planar
part ``(dx, dy, dtheta)`` must lie inside the tolerance box, and its out-of-plane part (height change, tilt)
must be small. For a rotationally symmetric object every rotation of the goal about O's z axis is also a
goal, so ``dtheta`` is ignored and ``(dx, dy)`` is measured after removing that rotation (it is then the
displacement of the hand off the object's axis).

An object with an ``n``-fold symmetry (``symmetry_order`` n: the same solid after turning by ``2 pi / n``
about a vertical axis through ``a`` in O, a Toblerone's triangle) has ``n`` equivalent goal grasps
``S_k X_OH*``, ``S_k`` the turn by ``2 pi k / n`` about that axis: the object at ``X_WO`` is the object at
``X_WO S_k``. A grasp is measured against the nearest of them (by the region's own norm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wrt_drake import poses
from wrt_drake.objects.success_map import SuccessMap

MAX_TILT_RAD = np.deg2rad(20.0)
MAX_DZ_M = 0.03


@dataclass(frozen=True)
class GoalRegion:
    """A region of planar grasp displacements ``e = (ex, ey, etheta)`` about the goal grasp ``X_OH``:
    half-widths ``x``, ``y`` (m) in the object frame and ``theta`` (rad) about ``center`` (default zero; a
    calibrated goal set ``W_G`` may be lopsided, see :mod:`wrt_drake.task.goal_calibration`), and a ``shape``:
    with ``u_k = |e_k - c_k| / h_k``, ``box`` is ``max_k u_k <= 1``, ``ellipsoid`` is ``sum_k u_k^2 <= 1``,
    ``diamond`` is ``sum_k u_k <= 1`` (over x, y and, unless ``symmetric``, theta). ``symmetry_order`` ``n``
    and ``symmetry_axis_xy`` ``a``: the object's discrete symmetry (module docstring; 1: none).

    ``success_map``: the measured ``P_s(e)`` of :mod:`wrt_drake.objects.success_map` (None: none). With one, the
    risk (:func:`wrt_drake.planning.risk.goal_fraction`) counts a displacement ``e`` as a success with
    probability ``P_s(e)`` instead of by the shape above; the shape still judges :func:`in_goal_region`'s
    callers and stays the inscribed set the map's 1s surround."""

    X_OH: np.ndarray
    x: float
    y: float
    theta: float
    symmetric: bool = False
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shape: str = "box"
    symmetry_order: int = 1
    symmetry_axis_xy: tuple[float, float] = (0.0, 0.0)
    success_map: SuccessMap | None = None

    def __post_init__(self):
        if self.shape not in SHAPE_EXPONENTS:
            raise ValueError(f"goal region shape must be one of {', '.join(SHAPE_EXPONENTS)}, got {self.shape!r}")
        if self.symmetry_order < 1 or (self.symmetric and self.symmetry_order > 1):
            raise ValueError(f"symmetry_order must be 1 for a rotationally symmetric object and >= 1 otherwise, "
                             f"got {self.symmetry_order}")
        if self.symmetry_order > 1 and abs(self.center[2]) + self.theta >= np.pi / self.symmetry_order:
            raise ValueError(f"a goal region of +-{np.rad2deg(self.theta):.1f} deg about {np.rad2deg(self.center[2]):.1f}"
                             f" deg overlaps its copies {360 / self.symmetry_order:g} deg away")
        if self.success_map is not None:
            if self.symmetric != self.success_map.ignores_theta:
                raise ValueError("a rotationally symmetric goal needs a success map with one point along theta, and "
                                 "only it may have one")
            if self.symmetry_order > 1 and self.success_map.half_extent[2] + abs(self.success_map.center[2]) \
                    >= np.pi / self.symmetry_order:
                raise ValueError(f"a success map spanning +-{np.rad2deg(self.success_map.half_extent[2]):.1f} deg "
                                 f"overlaps its copies {360 / self.symmetry_order:g} deg away")

    def symmetry_turns(self) -> list[tuple[float, float, float]]:
        """The planar transforms ``S_k = (t_k, 2 pi k / n)``, ``k = 0..n-1``, of the object's symmetry, in O:
        the turn by ``2 pi k / n`` about the axis through ``a``, so ``t_k = a - R_k a``."""
        a = np.asarray(self.symmetry_axis_xy, dtype=float)
        turns = []
        for k in range(self.symmetry_order):
            angle = 2.0 * np.pi * k / self.symmetry_order
            c, s = np.cos(angle), np.sin(angle)
            t = a - np.array([c * a[0] - s * a[1], s * a[0] + c * a[1]])
            turns.append((float(t[0]), float(t[1]), float(angle)))
        return turns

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
class GraspDeviation:
    """How far an actual grasp is from the goal: planar ``dx, dy`` (m), ``dtheta`` (rad), height ``dz`` (m)
    and ``tilt`` (rad) of the hand relative to the goal."""

    dx: float
    dy: float
    dtheta: float
    dz: float
    tilt: float

    def to_dict(self) -> dict:
        return {k: float(v) for k, v in self.__dict__.items()}


def grasp_error(X_OH_actual: np.ndarray, region: GoalRegion) -> GraspDeviation:
    """The displacement ``X_err = X_OH_actual @ inv(X_OH*)`` as a :class:`GraspDeviation`; for an ``n``-fold
    symmetric object, the one from the nearest equivalent goal: ``X_OH_actual`` seen from the turned object
    frame, ``S_k^-1 X_OH_actual``, with the ``k`` whose error has the smallest region norm."""
    if region.symmetry_order == 1:
        return _grasp_error(X_OH_actual, region)
    errors = []
    for tx, ty, angle in region.symmetry_turns():
        S = np.eye(4)
        S[:3, :3] = poses.rotation_z(angle)
        S[:2, 3] = (tx, ty)
        errors.append(_grasp_error(np.linalg.solve(S, X_OH_actual), region))
    return min(errors, key=lambda e: region_norm(e, region))


def _grasp_error(X_OH_actual: np.ndarray, region: GoalRegion) -> GraspDeviation:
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
        return GraspDeviation(dx=float(d[0]), dy=float(d[1]), dtheta=0.0, dz=float(d[2]), tilt=tilt)
    d = p_actual - R_err @ p_goal
    return GraspDeviation(dx=float(d[0]), dy=float(d[1]), dtheta=dtheta, dz=float(p_actual[2] - p_goal[2]), tilt=tilt)


def _normalised_offsets(error: GraspDeviation, region: GoalRegion) -> np.ndarray:
    """``u_k = |e_k - c_k| / h_k`` over x, y and (unless ``symmetric``) theta."""
    cx, cy, ct = region.center
    u = [abs(error.dx - cx) / region.x, abs(error.dy - cy) / region.y]
    if not region.symmetric:
        u.append(abs(error.dtheta - ct) / region.theta)
    return np.array(u)


def region_norm(error: GraspDeviation, region: GoalRegion) -> float:
    """The planar error's norm in the region's shape: at most 1 inside (the ``p``-norm of the ``u_k``)."""
    return float(np.linalg.norm(_normalised_offsets(error, region), ord=region.exponent))


def in_goal_region(error: GraspDeviation, region: GoalRegion) -> bool:
    """Whether a grasp with this error is in ``G``."""
    planar = bool(inside_shape(_normalised_offsets(error, region), region.exponent))
    return bool(planar and abs(error.dz) <= MAX_DZ_M and error.tilt <= MAX_TILT_RAD)
