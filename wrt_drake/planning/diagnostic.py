"""The informativeness diagnostic of section III-D.

For a WRT ``tau`` instantiated at ``w_l``, ``f_k^l(o) = Pr(O = o | W = w_k, A = tau(w_l))`` and

``I_jk^l = integral sqrt(f_j^l(o) f_k^l(o)) do``  (the Bhattacharyya coefficient; 1 = indistinguishable).

The decision procedures terminate with the right answer when, for every non-goal pose ``w_j`` and goal pose
``w_k``, some WRT has ``I_jk^{j, tau} < 1`` and some has ``I_jk^{k, tau} < 1``. This module checks that on the
pose grid for the goal pose ``w_k = 0`` (the nominal pose) against every non-goal ``w_j`` of the grid.

Observation distributions are the observation model's Gaussians about the nominal observations: two
observations with different sets of sensors in contact have disjoint supports (``I = 0``); with the same set,
``I = exp(-sum_i |l_i - l'_i|^2 / 8 sigma_l^2 + angle(n_i, n'_i)^2 / 8 sigma_n^2 - |phi - phi'|^2 / 8 sigma_p^2)``
over the fingertip contacts and the arm's stopping point ``phi``. Two observations of no contact at all are
indistinguishable (``I = 1``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wrt_drake import poses
from wrt_drake.belief.grid import PoseGrid
from wrt_drake.planning.nominal import NominalObservations, PATH_STEP_M
from wrt_drake.planning.risk import goal_set
from wrt_drake.planning.search import OffsetIndex
from wrt_drake.task.goal import GoalRegion

SIGMA_LOCATION = 0.005
SIGMA_NORMAL = float(np.deg2rad(30.0))
SIGMA_ARM = 0.005
INDISTINGUISHABLE = 0.99


def bhattacharyya(nominal: NominalObservations, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``I`` between the observations at offset indices ``a`` and ``b`` (arrays of equal length; -1 = off the
    grid, treated as no contact at the end of the path)."""
    def take(values, index, fill):
        out = np.full((len(index),) + values.shape[1:], fill, dtype=float)
        ok = index >= 0
        out[ok] = values[index[ok]]
        return out

    mask_a, mask_b = take(nominal.contact_mask, a, 0), take(nominal.contact_mask, b, 0)
    last = float(nominal.arm_stop.max())
    stop_a, stop_b = take(nominal.arm_stop, a, last), take(nominal.arm_stop, b, last)
    la, lb = take(nominal.tip_location, a, np.nan), take(nominal.tip_location, b, np.nan)
    na, nb = take(nominal.tip_normal, a, np.nan), take(nominal.tip_normal, b, np.nan)
    d_loc = np.nansum(np.sum((la - lb) ** 2, axis=-1), axis=-1)
    cos = np.clip(np.nansum(na * nb, axis=-1), -1.0, 1.0)
    d_ang = np.where(np.isfinite(na[..., 0]) & np.isfinite(nb[..., 0]), np.arccos(cos) ** 2, 0.0).sum(axis=-1)
    d_arm = ((stop_a - stop_b) * PATH_STEP_M) ** 2
    value = np.exp(-d_loc / (8 * SIGMA_LOCATION ** 2) - d_ang / (8 * SIGMA_NORMAL ** 2) - d_arm / (8 * SIGMA_ARM ** 2))
    return np.where(mask_a == mask_b, value, 0.0)


@dataclass
class DiagnosticReport:
    """Non-goal poses that no WRT tells apart from the goal pose: ``unresolved`` (n, 3) poses, and the
    per-WRT coefficients for every non-goal pose of the grid."""

    grid: PoseGrid
    non_goal: np.ndarray
    unresolved: np.ndarray
    coefficients: dict

    @property
    def holds(self) -> bool:
        return len(self.unresolved) == 0

    def summary(self) -> str:
        if self.holds:
            return (f"termination condition holds: every one of the {len(self.non_goal)} non-goal poses is told "
                    f"apart from the goal pose by some WRT")
        u = self.unresolved
        lines = [f"{len(u)} of {len(self.non_goal)} non-goal poses are told apart from the goal pose by no WRT:"]
        for axis, name, scale, unit in ((0, "x", 100, "cm"), (1, "y", 100, "cm"), (2, "theta", 180 / np.pi, "deg")):
            others = [a for a in range(3) if a != axis]
            along = u[np.all(np.abs(u[:, others]) < self.grid.spacing[others] / 2, axis=1)]
            if len(along):
                lo, hi = np.abs(along[:, axis]).min() * scale, np.abs(along[:, axis]).max() * scale
                lines.append(f"  displacements along {name} alone: {len(along)} poses, |d{name}| from {lo:.1f} to "
                             f"{hi:.1f} {unit}")
        return "\n".join(lines)


def diagnose(actions: list[tuple[str, NominalObservations]], grid: PoseGrid, region: GoalRegion) -> DiagnosticReport:
    """Check the termination condition (module docstring). ``actions``: (WRT name, its nominal observations
    over the grid's offsets, as from a grid centred on the nominal pose)."""
    index = OffsetIndex(grid)
    cells = index.cells
    centre = np.asarray(grid.center)
    origin = int(index.flat_index(np.zeros(1), np.zeros(1), np.zeros(1))[0])
    in_goal = goal_set(grid, centre, region).ravel()
    non_goal = np.nonzero(~in_goal)[0]
    coefficients = {}
    told_at_k = np.zeros(len(non_goal), dtype=bool)
    told_at_j = np.zeros(len(non_goal), dtype=bool)
    zero = np.full(len(non_goal), origin)
    offsets_from_k = index.of(centre)[non_goal]                 # w_j relative to the goal pose w_k
    w_j = cells[non_goal]
    c, s = np.cos(w_j[:, 2]), np.sin(w_j[:, 2])
    dx, dy = centre[0] - w_j[:, 0], centre[1] - w_j[:, 1]
    inverse = index.flat_index(c * dx + s * dy, -s * dx + c * dy,
                               poses.wrap_angle(centre[2] - w_j[:, 2]))   # w_k relative to w_j
    for name, nominal in actions:
        i_k = bhattacharyya(nominal, zero, offsets_from_k)      # tau instantiated at w_k
        i_j = bhattacharyya(nominal, zero, inverse)             # tau instantiated at w_j
        coefficients[name] = (i_k, i_j)
        told_at_k |= i_k < INDISTINGUISHABLE
        told_at_j |= i_j < INDISTINGUISHABLE
    unresolved = ~(told_at_k & told_at_j)
    return DiagnosticReport(grid=grid, non_goal=cells[non_goal], unresolved=cells[non_goal][unresolved] - centre,
                            coefficients=coefficients)
