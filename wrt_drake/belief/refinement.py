"""The adaptive grid: once the belief fits in a small window, it moves onto a finer grid there.

The paper's grid has 31 x 31 x 25 cells over three standard deviations of the initial belief, so at the
high uncertainty (5 cm, 30 deg) a cell is 1 cm x 1 cm x 7.2 deg. Where the goal set ``W_G`` is about that
size or smaller (its cup and tea box; here also the drill, the pitcher and the toblerone), no belief on that
grid can make the goal grasp's risk small: a cell's poses are only partly inside ``W_G`` (section V-B, where
the paper expects "an adaptive grid size would improve the performance"). This module is that grid.

A **refinement** names a finer lattice: a window ``V(c)`` of the given half extents and shape (by default
the low-uncertainty grid: +-3 cm, +-3 cm, +-9 deg in 2 mm x 2 mm x 0.72 deg cells) centred on a pose ``c``.

* **Window mass**, a cell standing for all its poses (uniform within it):
  ``M(c) = sum_w b(w) |w ∩ V(c)| / |w|``.
* **Refine**: when the belief is on another lattice and ``M(w_hat) >= min_mass`` at its MAP pose
  ``w_hat``, the belief moves onto ``V(w_hat)``, piecewise constant: every fine cell ``w'`` gets the
  probability density of the cell containing its centre, ``b'(w') ∝ b(cell(w_bar'))``. The mass
  ``1 - M(w_hat)`` outside the window is dropped (it is at most ``1 - min_mass``).
* **Re-centre**: on the fine cells (the window, or a grid of the fine cells' size but another extent, such
  as the low level's own prior grid), when the MAP pose has moved further than ``recentre_fraction`` of a
  half extent from the grid's centre (a bump, say) and the grid moved there would hold ``min_mass``, the
  grid -- same cells, same shape -- moves to the MAP pose. They share the lattice, so this is an exact
  shift.

* **Coarsen** (before a re-orientation, whose outcomes are tens of degrees apart, too far for the window):
  the belief goes back onto the ``home`` grid (the initial one), each fine cell's mass added to the cell
  containing its centre.

The fine window's centre is always a cell centre of the belief it came from, so a lookahead search prepared
for the fine lattice (its offsets from the MAP pose) indexes it exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from wrt_drake import poses
from wrt_drake.belief.grid import DEFAULT_SHAPE, Belief, PoseGrid

if TYPE_CHECKING:
    from wrt_drake.scenario import BeliefConfig


@dataclass(frozen=True)
class Refined:
    """What :meth:`GridRefinement.apply` did: ``kind`` is ``"refined"`` (moved onto the fine lattice) or
    ``"recentred"``; ``dropped_mass`` is the belief mass that fell outside the new window."""

    kind: str
    dropped_mass: float


@dataclass(frozen=True)
class GridRefinement:
    """A fine lattice to move a concentrated belief onto (see the module docstring).

    ``half_extent``: the window's half extents (m, m, rad); ``shape``: its cells; ``min_mass``: the window
    mass ``M`` needed to move (so at most ``1 - min_mass`` is dropped); ``recentre_fraction``: how far the MAP
    pose may wander from the window's centre, as a fraction of each half extent, before it is re-centred;
    ``home``: the grid to :meth:`coarsen` onto (None: the belief is never coarsened).
    """

    half_extent: tuple[float, float, float]
    shape: tuple[int, int, int] = DEFAULT_SHAPE
    min_mass: float = 0.99
    recentre_fraction: float = 0.5
    home: PoseGrid | None = None

    def __post_init__(self):
        if not 0.0 < self.min_mass <= 1.0:
            raise ValueError(f"min_mass must be in (0, 1], got {self.min_mass}")
        if not 0.0 < self.recentre_fraction <= 1.0:
            raise ValueError(f"recentre_fraction must be in (0, 1], got {self.recentre_fraction}")

    def window(self, center) -> PoseGrid:
        """The fine grid ``V(c)`` centred on ``center``."""
        return PoseGrid(center=tuple(float(v) for v in center), half_extent=self.half_extent, shape=self.shape)

    def on_lattice(self, grid: PoseGrid) -> bool:
        """Whether ``grid`` has the fine lattice (shape and cell sizes; its centre may be anywhere)."""
        return tuple(grid.shape) == tuple(self.shape) and self.same_cells(grid)

    def same_cells(self, grid: PoseGrid) -> bool:
        """Whether ``grid``'s cells have the fine lattice's sizes (its shape and centre may differ)."""
        return bool(np.allclose(grid.spacing, self.window((0.0, 0.0, 0.0)).spacing, rtol=1e-9, atol=0.0))

    def finer_than(self, grid: PoseGrid) -> bool:
        """Whether the fine lattice's cells are smaller than ``grid``'s on every axis (else refining would
        coarsen it: the known-pose grid is already finer)."""
        return bool(np.all(self.window((0.0, 0.0, 0.0)).spacing < grid.spacing * (1 - 1e-9)))

    def window_mass(self, belief: Belief, center, half_extent=None) -> float:
        """``M(c) = sum_w b(w) |w ∩ V(c)| / |w|``: per axis the overlap of each cell's interval with the
        window's (of ``half_extent``, default the refinement's), as a fraction of the cell (theta measured
        from ``c`` and wrapped)."""
        grid = belief.grid
        half = np.asarray(self.half_extent if half_extent is None else half_extent, dtype=float)
        cell_half = 0.5 * grid.spacing
        offsets = (grid.xs - center[0], grid.ys - center[1], poses.wrap_angle(grid.thetas - center[2]))
        overlap = [np.clip(np.minimum(o + h, H) - np.maximum(o - h, -H), 0.0, None) / (2 * h)
                   for o, h, H in zip(offsets, cell_half, half)]
        return float(np.einsum("ijk,i,j,k->", belief.p, *overlap))

    def resample(self, belief: Belief, center, target: PoseGrid | None = None) -> tuple[Belief | None, float]:
        """The belief moved onto ``target`` (default ``V(center)``) piecewise constant (see the module
        docstring), and the mass dropped; ``(None, 1.0)`` when no target cell lies in a cell with mass."""
        fine = self.window(center) if target is None else target
        grid = belief.grid
        lower = np.asarray(grid.center) - np.asarray(grid.half_extent)
        ix = np.floor((fine.xs - lower[0]) / grid.spacing[0]).astype(int)
        iy = np.floor((fine.ys - lower[1]) / grid.spacing[1]).astype(int)
        it = np.floor((grid.theta_offset(fine.thetas) + grid.half_extent[2]) / grid.spacing[2]).astype(int)
        if grid.wraps:
            it %= grid.shape[2]
        valid = [(i >= 0) & (i < n) for i, n in zip((ix, iy, it), grid.shape)]
        p = belief.p[np.ix_(np.clip(ix, 0, grid.shape[0] - 1), np.clip(iy, 0, grid.shape[1] - 1),
                            np.clip(it, 0, grid.shape[2] - 1))]
        p = p * (valid[0][:, None, None] & valid[1][None, :, None] & valid[2][None, None, :])
        if p.sum() <= 0:
            return None, 1.0
        return Belief(fine, p), max(0.0, 1.0 - self.window_mass(belief, center, fine.half_extent))

    def coarsen(self, belief: Belief) -> Belief:
        """``belief`` moved back onto ``home`` if it is on the fine lattice (else as is): each fine cell's
        mass goes to the home cell containing its centre; mass off the home grid is dropped. A home grid of
        the fine cells' size (the low level's) is never coarsened onto: its beliefs are re-centred instead."""
        home = self.home
        if home is None or not self.on_lattice(belief.grid) or not self.finer_than(home):
            return belief
        W = belief.grid.poses().reshape(-1, 3)
        lower = np.asarray(home.center[:2]) - np.asarray(home.half_extent[:2])
        i = np.floor((W[:, 0] - lower[0]) / home.spacing[0]).astype(int)
        j = np.floor((W[:, 1] - lower[1]) / home.spacing[1]).astype(int)
        k = np.floor((home.theta_offset(W[:, 2]) + home.half_extent[2]) / home.spacing[2]).astype(int)
        if home.wraps:
            k %= home.shape[2]
        inside = (i >= 0) & (i < home.shape[0]) & (j >= 0) & (j < home.shape[1]) & (k >= 0) & (k < home.shape[2])
        p = np.zeros(home.shape)
        np.add.at(p, (i[inside], j[inside], k[inside]), belief.p.ravel()[inside])
        return Belief(home, p) if p.sum() > 0 else belief

    def apply(self, belief: Belief) -> tuple[Belief, Refined | None]:
        """Refine or re-centre ``belief`` if it is time to (see the module docstring); else return it as is
        with None."""
        w_hat = belief.map_pose()
        grid = belief.grid
        if self.same_cells(grid) and not grid.wraps:
            half = np.asarray(grid.half_extent, dtype=float)
            drift = np.abs([w_hat[0] - grid.center[0], w_hat[1] - grid.center[1], float(grid.theta_offset(w_hat[2]))])
            if np.all(drift <= self.recentre_fraction * half + 1e-12):
                return belief, None
            kind, target = "recentred", PoseGrid(center=tuple(float(v) for v in w_hat),
                                                 half_extent=grid.half_extent, shape=grid.shape)
        elif self.finer_than(grid):
            kind, target = "refined", self.window(w_hat)
        else:
            return belief, None
        if self.window_mass(belief, w_hat, target.half_extent) < self.min_mass:
            return belief, None
        moved, dropped = self.resample(belief, w_hat, target)
        if moved is None:
            return belief, None
        return moved, Refined(kind=kind, dropped_mass=dropped)


def from_config(config: BeliefConfig) -> GridRefinement | None:
    """The refinement a scenario's ``belief`` section asks for (None when ``refined_grid`` is ``off``): the
    grid ``num_sigma`` standard deviations of the ``refined_grid`` level each way with the belief's ``shape``,
    its theta axis extended to ``2 n - 1`` cells of the same size (an odd count keeps a cell centred on the
    MAP pose), so its theta half extent is ``num_sigma sigma_theta (2 n - 1) / n``."""
    sigma = config.refined_sigma()
    if sigma is None:
        return None
    nx, ny, nt = config.shape
    half = [config.num_sigma * v for v in sigma]
    wide = 2 * nt - 1
    half[2] *= wide / nt
    return GridRefinement(half_extent=tuple(float(v) for v in half), shape=(int(nx), int(ny), int(wide)))
