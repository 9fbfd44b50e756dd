"""The adaptive grid: once the belief fits in a small window, it moves onto a finer grid there, and the mass
outside the window is kept, on the coarse grid, as the belief's remainder.

The paper's grid has 31 x 31 x 25 cells over three standard deviations of the initial belief, so at the
high uncertainty (5 cm, 30 deg) a cell is 1 cm x 1 cm x 7.2 deg. Where the goal set ``W_G`` is about that
size or smaller (its cup and tea box; here also the drill, the pitcher and the toblerone), no belief on that
grid can make the goal grasp's risk small: a cell's poses are only partly inside ``W_G`` (section V-B, where
the paper expects "an adaptive grid size would improve the performance"). This module is that grid.

A **refinement** names a finer lattice: a window ``V(c)`` of the given half extents and shape (by default
the low-uncertainty grid: +-3 cm, +-3 cm, +-9 deg in 2 mm x 2 mm x 0.72 deg cells) centred on a pose ``c``.
A belief on a window is the mixture ``(1 - r) b_V + b_R`` of :mod:`wrt_drake.belief.grid`: ``b_V`` on the
window's cells, the **remainder** ``b_R`` (mass ``r``) on a coarse grid, a cell standing for all its poses
(uniform within it).

* **Window mass**: ``M(c) = sum_w b(w) f_c(w)``, ``f_c(w) = |w ∩ V(c)| / |w|`` the part of cell ``w``
  inside the window (a product of per-axis interval overlaps).
* **Absorb**: a remainder cell's part inside the window, ``b_R(w) f(w)``, moves into the window cells whose
  centres lie in ``w``, shared equally (piecewise constant); ``b_R(w) (1 - f(w))`` stays. Mass is exactly
  conserved. Done after every update, so the remainder is the mass outside the window.
* **Refine**: when the belief is on a coarser lattice and ``M(w_hat) >= min_mass`` at its MAP pose ``w_hat``,
  it moves onto ``V(w_hat)``: the whole coarse belief becomes the remainder and is absorbed. The window then
  holds ``M(w_hat)`` and the remainder ``1 - M(w_hat)`` (at most ``1 - min_mass``); nothing is dropped.
* **Re-centre**: on the fine cells (the window, or a grid of the fine cells' size but another extent, such
  as the low level's own prior grid), when the MAP pose has moved further than ``recentre_fraction`` of a
  half extent from the grid's centre (a bump, say) and the grid moved there would hold ``min_mass`` of the
  window part, the grid -- same cells, same shape -- moves to the MAP pose. They share the lattice, so the
  cells both grids have keep their mass exactly; the cells left behind are folded into the remainder (each
  added to the remainder cell containing its centre), and the remainder inside the new window absorbed.
* **Leave**: when the observations say the object is not in the window -- the remainder's posterior mass
  has grown past ``leave_mass`` (default ``1 - min_mass``, the most a refine leaves outside) -- the window
  part is folded onto the remainder's grid, which becomes the belief; it is refined again, about its new MAP
  pose, once ``M >= min_mass`` there (at once, if it already is).
* **Coarsen** (before a re-orientation, whose outcomes are tens of degrees apart, too far for the window):
  the belief, window and remainder, goes back onto the ``home`` grid (the initial one), each cell's mass
  added to the home cell containing its centre.

Folding clamps to the target grid: mass beyond its edge goes to its edge cells (as the transition does at
every grid's edge), so no operation here loses mass. The remainder lives on the grid the belief was refined
from (``home`` for a re-centred low-level grid, or the grid it left when there is none).

The fine window's centre is always a cell centre of the belief it came from, so a lookahead search prepared
for the fine lattice (its offsets from the MAP pose) indexes it exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from wrt_drake import poses
from wrt_drake.belief.grid import DEFAULT_SHAPE, Belief, BeliefError, PoseGrid

if TYPE_CHECKING:
    from wrt_drake.scenario import BeliefConfig


@dataclass(frozen=True)
class Refined:
    """What :meth:`GridRefinement.apply` did: ``kind`` is ``"refined"`` (moved onto the fine lattice),
    ``"recentred"``, ``"left"`` (the window given up: the belief is back on the remainder's grid) or
    ``"moved"`` (left and refined again about the new MAP pose); ``remainder_mass`` is the mass the belief
    then keeps outside its window (``r``)."""

    kind: str
    remainder_mass: float


def fold(weights: np.ndarray, source: PoseGrid, target: PoseGrid) -> np.ndarray:
    """Each cell's mass of ``weights`` (on ``source``) added to the cell of ``target`` containing its centre,
    clamped to ``target`` (mass beyond an edge goes to the edge cell): an array of ``target``'s shape with the
    same total."""
    ix, iy, it = (np.clip(i, 0, n - 1) for i, n in zip(_parent_indices(source, target)[:3], target.shape))
    nx, ny, nt = target.shape
    flat = (ix[:, None, None] * ny + iy[None, :, None]) * nt + it[None, None, :]
    return np.bincount(flat.ravel(), weights=np.asarray(weights, dtype=float).ravel(),
                       minlength=nx * ny * nt).reshape(target.shape)


def _parent_indices(fine: PoseGrid, coarse: PoseGrid):
    """Per axis, the index of the ``coarse`` cell containing each ``fine`` cell centre (unclamped; theta
    wrapped on a wrapping grid), and per axis whether it is on ``coarse``."""
    lower = np.asarray(coarse.center) - np.asarray(coarse.half_extent)
    ix = np.floor((fine.xs - lower[0]) / coarse.spacing[0]).astype(int)
    iy = np.floor((fine.ys - lower[1]) / coarse.spacing[1]).astype(int)
    it = np.floor((coarse.theta_offset(fine.thetas) + coarse.half_extent[2]) / coarse.spacing[2]).astype(int)
    if coarse.wraps:
        it %= coarse.shape[2]
    valid = tuple((i >= 0) & (i < n) for i, n in zip((ix, iy, it), coarse.shape))
    return ix, iy, it, valid


def inside_fraction(grid: PoseGrid, center, half_extent) -> np.ndarray:
    """``f(w) = |w ∩ V| / |w|`` for every cell of ``grid``, ``V`` the box of ``half_extent`` about ``center``:
    per axis the overlap of each cell's interval with the window's, as a fraction of the cell (theta
    measured from ``center`` and wrapped)."""
    half = np.asarray(half_extent, dtype=float)
    cell_half = 0.5 * grid.spacing
    offsets = (grid.xs - center[0], grid.ys - center[1], poses.wrap_angle(grid.thetas - center[2]))
    ox, oy, ot = (np.clip(np.minimum(o + h, H) - np.maximum(o - h, -H), 0.0, None) / (2 * h)
                  for o, h, H in zip(offsets, cell_half, half))
    return ox[:, None, None] * oy[None, :, None] * ot[None, None, :]


def absorb(window: PoseGrid, window_weights: np.ndarray, remainder_grid: PoseGrid,
           remainder_weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Move each remainder cell's part inside the window, ``q(w) f(w)``, into the window cells whose centres
    lie in ``w``, shared equally (a cell of which no window centre lies inside keeps it); returns the new
    window and remainder weights (same scale, same total)."""
    ix, iy, it, valid = _parent_indices(window, remainder_grid)
    counts = [np.bincount(i[v], minlength=n) for i, v, n in zip((ix, iy, it), valid, remainder_grid.shape)]
    count = counts[0][:, None, None] * counts[1][None, :, None] * counts[2][None, None, :]
    q = np.asarray(remainder_weights, dtype=float)
    moved = np.where(count > 0, q * inside_fraction(remainder_grid, window.center, window.half_extent), 0.0)
    share = moved / np.maximum(count, 1)
    clip = [np.clip(i, 0, n - 1) for i, n in zip((ix, iy, it), remainder_grid.shape)]
    mask = valid[0][:, None, None] & valid[1][None, :, None] & valid[2][None, None, :]
    gained = share[np.ix_(*clip)] * mask
    return np.asarray(window_weights, dtype=float) + gained, np.maximum(q - moved, 0.0)


@dataclass(frozen=True)
class GridRefinement:
    """A fine lattice to move a concentrated belief onto (see the module docstring).

    ``half_extent``: the window's half extents (m, m, rad); ``shape``: its cells; ``min_mass``: the window
    mass ``M`` needed to move (so at most ``1 - min_mass`` starts in the remainder); ``recentre_fraction``: how
    far the MAP pose may wander from the window's centre, as a fraction of each half extent, before it is
    re-centred; ``home``: the grid to :meth:`coarsen` onto (None: the belief is never coarsened), and the
    remainder's grid for a belief re-centred on the fine cells; ``leave_mass``: the remainder mass past which
    the belief leaves the window (None: ``1 - min_mass``).
    """

    half_extent: tuple[float, float, float]
    shape: tuple[int, int, int] = DEFAULT_SHAPE
    min_mass: float = 0.99
    recentre_fraction: float = 0.5
    home: PoseGrid | None = None
    leave_mass: float | None = None

    def __post_init__(self):
        if not 0.0 < self.min_mass <= 1.0:
            raise ValueError(f"min_mass must be in (0, 1], got {self.min_mass}")
        if not 0.0 < self.recentre_fraction <= 1.0:
            raise ValueError(f"recentre_fraction must be in (0, 1], got {self.recentre_fraction}")
        if self.leave_mass is not None and not 0.0 < self.leave_mass < 1.0:
            raise ValueError(f"leave_mass must be in (0, 1), got {self.leave_mass}")

    @property
    def leave_threshold(self) -> float:
        """The remainder mass past which the belief leaves its window."""
        return 1.0 - self.min_mass if self.leave_mass is None else self.leave_mass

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
        """``M(c) = sum_w b(w) |w ∩ V(c)| / |w|`` over ``belief``'s grid (its window part, for a belief with a
        remainder), ``V(c)`` of ``half_extent`` (default the refinement's)."""
        half = self.half_extent if half_extent is None else half_extent
        return float(np.sum(belief.p * inside_fraction(belief.grid, center, half)))

    def remainder_grid(self, belief: Belief) -> PoseGrid:
        """Where ``belief``'s mass outside its window is kept: its remainder's grid, else ``home``, else the
        belief's own grid."""
        if belief.remainder is not None:
            return belief.remainder.grid
        return belief.grid if self.home is None else self.home

    def refine(self, belief: Belief, center) -> Belief:
        """``belief`` (on a coarser grid) moved onto ``V(center)``: all of it becomes the remainder, and the
        window absorbs its part (see the module docstring). Raises :class:`BeliefError` when no window cell
        lies in a cell with mass."""
        fine = self.window(center)
        window, outside = absorb(fine, np.zeros(fine.shape), belief.grid, belief.p)
        return Belief.mixture(fine, window, belief.grid, outside)

    def recentre(self, belief: Belief, center) -> Belief:
        """``belief`` (on the fine cells) on the same-shaped grid moved to ``center`` (a cell centre): an
        exact shift; the cells left behind go to the remainder, which the new window then absorbs."""
        grid = belief.grid
        target = PoseGrid(center=tuple(float(v) for v in center), half_extent=grid.half_extent, shape=grid.shape)
        shift = np.rint((np.asarray(target.center) - np.asarray(grid.center)) / grid.spacing).astype(int)
        shift[2] = int(np.rint(float(grid.theta_offset(target.center[2])) / grid.spacing[2]))
        weights = (1.0 - belief.remainder_mass) * belief.p
        kept = np.zeros(grid.shape)
        src = tuple(slice(max(s, 0), n + min(s, 0)) for s, n in zip(shift, grid.shape))
        dst = tuple(slice(max(-s, 0), n + min(-s, 0)) for s, n in zip(shift, grid.shape))
        kept[dst] = weights[src]
        left_behind = weights.copy()
        left_behind[src] = 0.0
        rgrid = self.remainder_grid(belief)
        outside = fold(left_behind, grid, rgrid)
        if belief.remainder is not None:
            outside += belief.remainder.p
        window, outside = absorb(target, kept, rgrid, outside)
        return Belief.mixture(target, window, rgrid, outside)

    def leave(self, belief: Belief) -> Belief:
        """``belief`` folded, window and remainder, onto its remainder's grid (no remainder: as is)."""
        if belief.remainder is None:
            return belief
        rgrid = belief.remainder.grid
        return Belief(rgrid, fold((1.0 - belief.remainder_mass) * belief.p, belief.grid, rgrid) + belief.remainder.p)

    def coarsen(self, belief: Belief) -> Belief:
        """``belief`` moved back onto ``home`` if it is on the fine lattice (else as is): each fine cell's
        mass, and each remainder cell's, goes to the home cell containing its centre (clamped to the home
        grid). A home grid of the fine cells' size (the low level's) is never coarsened onto: its beliefs are
        re-centred instead."""
        home = self.home
        if home is None or not self.on_lattice(belief.grid) or not self.finer_than(home):
            return belief
        p = fold((1.0 - belief.remainder_mass) * belief.p, belief.grid, home)
        if belief.remainder is not None:
            r = belief.remainder
            p = p + (r.p if r.grid == home else fold(r.p, r.grid, home))
        return Belief(home, p) if p.sum() > 0 else belief

    def apply(self, belief: Belief) -> tuple[Belief, Refined | None]:
        """After an update: absorb the remainder's part inside the window; leave the window if the remainder
        has grown past ``leave_mass``; refine or re-centre ``belief`` if it is time to (see the module
        docstring). Returns the belief and what was done (None: nothing but absorbing)."""
        if belief.remainder is not None:
            r = belief.remainder
            window, outside = absorb(belief.grid, (1.0 - r.mass) * belief.p, r.grid, r.p)
            belief = Belief.mixture(belief.grid, window, r.grid, outside)
            if belief.remainder_mass > self.leave_threshold:
                coarse = self.leave(belief)
                again, how = self._move(coarse)
                if how is not None and how.kind == "refined":
                    return again, Refined(kind="moved", remainder_mass=again.remainder_mass)
                return coarse, Refined(kind="left", remainder_mass=0.0)
        return self._move(belief)

    def _move(self, belief: Belief) -> tuple[Belief, Refined | None]:
        """Refine or re-centre ``belief`` if it is time to, else return it as is with None."""
        w_hat = belief.map_pose()
        grid = belief.grid
        if self.same_cells(grid) and not grid.wraps:
            half = np.asarray(grid.half_extent, dtype=float)
            drift = np.abs([w_hat[0] - grid.center[0], w_hat[1] - grid.center[1], float(grid.theta_offset(w_hat[2]))])
            if np.all(drift <= self.recentre_fraction * half + 1e-12):
                return belief, None
            if self.window_mass(belief, w_hat, grid.half_extent) < self.min_mass:
                return belief, None
            moved = self.recentre(belief, w_hat)
            return moved, Refined(kind="recentred", remainder_mass=moved.remainder_mass)
        if not self.finer_than(grid) or self.window_mass(belief, w_hat) < self.min_mass:
            return belief, None
        try:
            moved = self.refine(belief, w_hat)
        except BeliefError:
            return belief, None
        return moved, Refined(kind="refined", remainder_mass=moved.remainder_mass)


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
