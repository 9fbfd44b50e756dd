"""Reachability of an object's WRTs over its initial belief: which WRTs can the arm execute, and for how much
of the probability mass of the object's pose.

A WRT ``tau`` instantiated at pose ``w`` is *reachable* when the arm has a joint solution, within its joint
limits, for every checkpoint of ``tau(w)``: each of its waypoints ``X_WH_k = X_WO(w) X_OH_k`` and, for the goal
WRT, the lift pose (the last waypoint raised by ``lift_height_m``). The first waypoint is solved from several
seeds (the transit to it is free in joint space); each later checkpoint is seeded by the previous solution,
as the executor's path planner does.

``tau(w)`` is *executable* when, beyond that, the executor could run it: IK along its whole densely sampled
path from the start configuration (:meth:`~wrt_drake.systems.kinematics.ArmKinematics.plan`, the straight
Cartesian segments and no jump between IK branches) and a transit to its first waypoint that keeps the arm and
the hand :data:`~wrt_drake.systems.transit.TRANSIT_MARGIN_M` clear of the table and of the object at ``w``
(the kinematics' transit planner), the check :func:`wrt_drake.systems.closed_loop.wrt_feasibility` makes
in an episode. Executable implies reachable; the report counts it only where asked (it costs more).

The reachable mass of ``tau`` is ``sum_w Pr(w) [tau(w) reachable]`` over a product quadrature of the initial
Gaussian belief ``N(nominal, diag(sigma_x^2, sigma_y^2, sigma_theta^2))`` truncated at ``num_sigma``: each
axis is cut into equal cells, each cell represented by its centre and weighted by its Gaussian mass
(:func:`prior_quadrature`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wrt_drake import poses
from wrt_drake.systems.kinematics import ArmKinematics, Unreachable
from wrt_drake.task.execution_machine import TransitScene
from wrt_drake.task.wrt import GOAL, WorldRelativeTrajectory

#: Quadrature points per axis (x, y, theta) of the reachability report.
DEFAULT_POINTS = (5, 5, 9)


def _normal_cdf(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.vectorize(math.erf)(np.asarray(z) / math.sqrt(2.0)))


def axis_quadrature(sigma: float, num_sigma: float, points: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres and masses of ``N(0, sigma^2)`` on ``[-num_sigma sigma, num_sigma sigma]`` cut into
    ``points`` equal cells, the masses normalised to sum to one."""
    edges = np.linspace(-num_sigma, num_sigma, points + 1)
    mass = np.diff(_normal_cdf(edges))
    centres = 0.5 * (edges[1:] + edges[:-1]) * sigma
    return centres, mass / mass.sum()


def prior_quadrature(nominal_xyt: np.ndarray, sigma_xyt: tuple[float, float, float], num_sigma: float,
                     points: tuple[int, int, int] = DEFAULT_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """Poses ``(N, 3)`` (x, y, theta) and weights ``(N,)`` (summing to one) of the initial belief's quadrature.
    Theta is cut over at most the full circle."""
    axes = []
    for k, (sigma, n) in enumerate(zip(sigma_xyt, points)):
        span = num_sigma if k < 2 else min(num_sigma, np.pi / sigma)
        axes.append(axis_quadrature(sigma, span, n))
    grids = np.meshgrid(*(c for c, _ in axes), indexing="ij")
    masses = np.meshgrid(*(m for _, m in axes), indexing="ij")
    offsets = np.stack([g.ravel() for g in grids], axis=1)
    weights = masses[0].ravel() * masses[1].ravel() * masses[2].ravel()
    return np.asarray(nominal_xyt, dtype=float) + offsets, weights / weights.sum()


def checkpoints(wrt: WorldRelativeTrajectory, X_WO: np.ndarray, lift_height_m: float) -> np.ndarray:
    """The hand poses ``(K, 4, 4)`` that must be reachable for ``tau(w)``: every waypoint, plus the lift pose
    of a goal WRT."""
    X_WH = wrt.instantiate(X_WO)
    if wrt.kind == GOAL:
        X_lift = X_WH[-1].copy()
        X_lift[2, 3] += lift_height_m
        X_WH = np.concatenate([X_WH, X_lift[None]])
    return X_WH


def reachable(kinematics: ArmKinematics, X_WH_checkpoints: np.ndarray) -> bool:
    """Whether the arm has a joint solution for every checkpoint, each seeded by the previous one."""
    q = kinematics.solve_anywhere(X_WH_checkpoints[0], kinematics.q_start)
    if q is None:
        return False
    for X_WH in X_WH_checkpoints[1:]:
        q = kinematics.solve(X_WH, q)
        if q is None or not kinematics.within_limits(q):
            return False
    return True


def executable(kinematics: ArmKinematics, wrt: WorldRelativeTrajectory, X_WO: np.ndarray,
               lift_height_m: float) -> bool:
    """Whether the executor could run ``wrt`` with the object at ``X_WO`` from the start configuration: the
    whole path planned (:meth:`ArmKinematics.plan`), its transit kept clear of the object at ``X_WO`` and the
    table when ``kinematics`` has a transit planner (see the module docstring)."""
    try:
        kinematics.plan(checkpoints(wrt, X_WO, lift_height_m), kinematics.q_start,
                        scene=TransitScene(X_WO, wrt.preshape_command()))
    except Unreachable:
        return False
    return True


@dataclass(frozen=True)
class WrtReach:
    """One WRT's row of the report: its reachable fraction of the prior's mass per uncertainty level, and
    (when asked for) its executable fraction."""

    name: str
    kind: str
    mass: dict[str, float]
    executable_mass: dict[str, float] | None = None


def reach_report(kinematics: ArmKinematics, wrts: list[WorldRelativeTrajectory], nominal_xyt: np.ndarray,
                 sigmas: dict[str, tuple[float, float, float]], num_sigma: float, lift_height_m: float,
                 points: tuple[int, int, int] = DEFAULT_POINTS,
                 progress=None, check_execution: bool = False) -> list[WrtReach]:
    """The reachable mass of every WRT at every uncertainty level in ``sigmas`` (level -> (sx, sy, st)); with
    ``check_execution`` also the executable mass (:func:`executable`, tried only where reachable).
    ``progress(k, n)`` is called after each of the ``n`` (WRT, level) cells."""
    rows = []
    total = len(wrts) * len(sigmas)
    done = 0
    for wrt in wrts:
        mass, executable_mass = {}, {}
        for level, sigma in sigmas.items():
            xyt, weights = prior_quadrature(nominal_xyt, sigma, num_sigma, points)
            X_WO = [poses.planar_pose_matrix(x, y, theta) for x, y, theta in xyt]
            hit = np.array([reachable(kinematics, checkpoints(wrt, X, lift_height_m)) for X in X_WO])
            mass[level] = float(np.sum(weights[hit]))
            if check_execution:
                runs = np.array([bool(h) and executable(kinematics, wrt, X, lift_height_m)
                                 for h, X in zip(hit, X_WO)])
                executable_mass[level] = float(np.sum(weights[runs]))
            done += 1
            if progress is not None:
                progress(done, total)
        rows.append(WrtReach(wrt.name, wrt.kind, mass, executable_mass if check_execution else None))
    return rows
