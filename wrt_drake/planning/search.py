"""Lookahead search over WRTs and canonical observations (section III-C.2):

``rho_k(b) = min_j sum_o Pr(o | b, tau_j(b)) rho_{k-1}(SE(b, o, tau_j(b)))``,  ``rho_0(b) = rho(tau*(w_hat(b)), b)``

with every WRT considered only at the MAP pose ``w_hat(b)``. Observations are the canonical ones of
:mod:`wrt_drake.planning.reduction`: ``Pr(o_c | b, tau_j(b))`` is the belief mass of the cells whose offset
from ``w_hat`` carries label ``c``, and the search-time update ``SE(b, o_c, tau_j)`` keeps exactly those cells
(the nominal observations are the centres of the observation model's Gaussians; search ignores the arm
pose and the swept path, as the paper does). Belief-dependent sub-sampling: only the most likely clusters
whose probabilities sum past ``coverage`` (0.5) are expanded, their probabilities renormalised.
Belief-dependent clustering, at the root only: observations leading to beliefs whose standard deviations
agree within ``variance_tolerance`` in every dimension are merged into one branch. The entropy variant puts
``H(b)`` instead of the risk at the leaves.

Ties at the root: WRTs whose ``rho_D`` is the least (to :data:`TIE_TOLERANCE`) are told apart by
``rho_{D-1}``, then ``rho_{D-2}``, ..., ``rho_1``: the leaf risk has a floor, and a deep search from a broad
belief can find every WRT reaching it (see :meth:`LookaheadSearch._break_ties`).

Everything is indexed by the offset of each cell from the node's MAP pose, computed once per node and
shared by all WRTs: labels and the goal set ``W_G`` are then gathers from per-WRT (and per-object) tables.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from wrt_drake import poses
from wrt_drake.belief.grid import PoseGrid
from wrt_drake.planning.reduction import REST, ReducedObservations
from wrt_drake.planning.risk import goal_fraction, turned_poses
from wrt_drake.planning.search_model import CHILD_FLOOR, NodeTransition, NominalFeatures, SearchModel
from wrt_drake.task.goal import GoalRegion
from wrt_drake.task.wrt import WorldRelativeTrajectory


#: Root values within this of the least are a tie (:meth:`LookaheadSearch._break_ties`): exact ties up to
#: the rounding of the expectation's sums.
TIE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class SearchAction:
    """One WRT with its reduced observations, indexed by the offset grid, and (for the estimator's model) its
    nominal observations' features."""

    wrt: WorldRelativeTrajectory
    observations: ReducedObservations
    features: NominalFeatures | None = None


@dataclass
class SearchResult:
    """The chosen WRT index, the root value ``rho_D(b)`` and each WRT's value at the root."""

    choice: int
    value: float
    values: list
    nodes: int = 0
    #: ``[(d, {j: rho_d}), ...]``: the shallower values that broke a tie at the root (empty when none did).
    tiebreak: list = field(default_factory=list)
    #: The search's prediction of the risk after the chosen WRT, ``sum_o Pr(o | b, tau) rho_0(SE(b, o, tau))``:
    #: its depth-1 value with the risk at the leaves (whatever the search's depth and leaf); None at depth 0.
    predicted_risk: float | None = None


@dataclass
class OffsetIndex:
    """Maps cells of a belief grid to the offset grid (the same grid, centred on its centre): for a MAP pose
    ``w_hat``, offset ``delta = w_hat^-1 (+) w`` of every cell, rounded to the offset lattice (or -1 outside)."""

    grid: PoseGrid
    cells: np.ndarray = field(init=False)

    def __post_init__(self):
        self.cells = self.grid.poses().reshape(-1, 3)

    def of(self, w_hat, support: np.ndarray | None = None) -> np.ndarray:
        """Flat offset index of each cell (or of the cells in ``support``), -1 outside the offset grid
        (:meth:`of_poses` of those cells, one cell at a time)."""
        support = np.arange(len(self.cells)) if support is None else np.asarray(support, dtype=np.int64)
        g = self.grid
        return _offsets_of(self.cells, support, float(w_hat[0]), float(w_hat[1]), float(w_hat[2]),
                           np.asarray(g.spacing, dtype=float), np.asarray(g.shape, dtype=np.int64), bool(g.wraps))

    def of_poses(self, w_hat, cells: np.ndarray) -> np.ndarray:
        """Flat offset index of the poses ``cells`` (n, 3) from ``w_hat``, -1 outside the offset grid."""
        xh, yh, th = w_hat
        c, s = np.cos(th), np.sin(th)
        dx, dy = cells[:, 0] - xh, cells[:, 1] - yh
        ox, oy = c * dx + s * dy, -s * dx + c * dy
        ot = poses.wrap_angle(cells[:, 2] - th)
        return self.flat_index(ox, oy, ot)

    def flat_index(self, ox, oy, ot) -> np.ndarray:
        """Flat index of the offsets (ox, oy, ot) rounded to the offset lattice, -1 outside it."""
        g = self.grid
        spacing = g.spacing
        nx, ny, nt = g.shape
        i = np.rint(ox / spacing[0] + (nx - 1) / 2).astype(np.int64)
        j = np.rint(oy / spacing[1] + (ny - 1) / 2).astype(np.int64)
        k = np.rint(ot / spacing[2] + (nt - 1) / 2).astype(np.int64)
        if g.wraps:
            k %= nt
        inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny) & (k >= 0) & (k < nt)
        flat = (i * ny + j) * nt + k
        return np.where(inside, flat, -1)


@numba.njit(cache=True)
def _offsets_of(cells, support, xh, yh, th, spacing, shape, wraps):
    """:meth:`OffsetIndex.of_poses` of ``cells[support]`` from ``(xh, yh, th)``, written out for numba."""
    c, s = np.cos(th), np.sin(th)
    nx, ny, nt = shape[0], shape[1], shape[2]
    out = np.empty(support.shape[0], dtype=np.int64)
    for n in range(support.shape[0]):
        x, y, theta = cells[support[n], 0], cells[support[n], 1], cells[support[n], 2]
        dx, dy = x - xh, y - yh
        ox, oy = c * dx + s * dy, -s * dx + c * dy
        ot = (theta - th + np.pi) % (2.0 * np.pi) - np.pi
        i = int(np.rint(ox / spacing[0] + (nx - 1) / 2))
        j = int(np.rint(oy / spacing[1] + (ny - 1) / 2))
        k = int(np.rint(ot / spacing[2] + (nt - 1) / 2))
        if wraps:
            k %= nt
        if 0 <= i < nx and 0 <= j < ny and 0 <= k < nt:
            out[n] = (i * ny + j) * nt + k
        else:
            out[n] = -1
    return out


class LookaheadSearch:
    """``rho_D`` over a set of WRTs for one object (see the module docstring)."""

    def __init__(self, grid: PoseGrid, actions: list[SearchAction], region: GoalRegion, coverage: float = 0.5,
                 leaf: str = "risk", variance_tolerance: float = 0.2, feasible=None, com_O=None,
                 model: SearchModel | None = None):
        if leaf not in ("risk", "entropy"):
            raise ValueError(f"leaf must be 'risk' or 'entropy', got {leaf!r}")
        if model is not None:
            missing = [a.wrt.name for a in actions if a.features is None or a.wrt.name not in model.bumps]
            if missing:
                raise ValueError(f"the estimator's model needs every WRT's nominal features and bump model; "
                                 f"missing for {', '.join(missing)}")
        #: The model of the simulated updates: the estimator's (:mod:`wrt_drake.planning.search_model`), or None
        #: for the paper's noise-free clusters (a child keeps exactly its cluster's cells, nothing moves).
        self.model = model
        self.grid, self.actions, self.region, self.coverage, self.leaf = grid, actions, region, coverage, leaf
        self.variance_tolerance = variance_tolerance
        #: ``feasible(w_hat) -> bool``: can the arm execute the goal WRT at ``w_hat``? None: always (the floating
        #: hand). A leaf whose goal grasp is infeasible has risk 1, which is what makes re-orienting pay.
        self.feasible = feasible
        self.com_O = np.zeros(3) if com_O is None else np.asarray(com_O, dtype=float)
        self.index = OffsetIndex(grid)
        # |w ∩ W_G| / |w| by offset from w_hat (the lattice centred on zero offset), with a last entry 0 for
        # offsets off the lattice (index -1).
        lattice = PoseGrid(center=(0.0, 0.0, 0.0), half_extent=grid.half_extent, shape=grid.shape)
        self._goal_offsets = np.append(goal_fraction(lattice, np.zeros(3), region).ravel(), 0.0)
        # An n-fold symmetric object's other goal sets lie 360/n deg away, off the lattice: a cell w counts
        # with the turned pose w S_k whose offset is in W_G (the copies do not overlap, so the most is the sum).
        self._turns = region.symmetry_turns()[1:]
        self._labels = [np.append(a.observations.labels, REST) for a in actions]   # index -1 -> REST
        self.nodes = 0

    def leaf_value(self, p: np.ndarray, offsets: np.ndarray, support: np.ndarray | None = None) -> float:
        """``rho_0``: the mass outside ``W_G`` of the MAP pose (or the entropy) of the sparse belief ``p``
        (on the cells ``support``, whose ``offsets`` from the MAP pose are given; for a symmetric object the
        cells are needed too, to turn them)."""
        if self.leaf == "entropy":
            q = p[p > 0]
            return float(-(q * np.log(q)).sum())
        inside = self._goal_offsets[offsets]
        if self._turns:
            cells = self.index.cells[support]
            w_hat = cells[int(np.argmax(p))]
            for turn in self._turns:
                turned = self.index.of_poses(w_hat, turned_poses(cells, turn))
                inside = np.maximum(inside, self._goal_offsets[turned])
        return max(0.0, float(1.0 - p @ inside))

    def goal_feasible_at(self, support: np.ndarray, p: np.ndarray, turn: float = 0.0) -> bool:
        """Whether the arm can execute the goal WRT at the MAP pose of the belief, that pose turned by ``turn``
        about the object's centre of mass (a re-orientation the grid could not hold, see :meth:`_turned`)."""
        if self.feasible is None:
            return True
        w_hat = self.index.cells[support[int(np.argmax(p))]]
        return bool(self.feasible(self.turned_pose(w_hat, turn) if turn else w_hat))

    def turned_pose(self, w: np.ndarray, angle: float) -> np.ndarray:
        """The planar pose ``w`` turned by ``angle`` about the object's centre of mass (its vertical axis):
        the centre of mass ``c = p + R(theta) com_O`` stays, ``p' = c + R(angle) (p - c)``, ``theta' = theta +
        angle``."""
        x, y, theta = (float(v) for v in w)
        c, s = np.cos(theta), np.sin(theta)
        com_x, com_y = x + c * self.com_O[0] - s * self.com_O[1], y + s * self.com_O[0] + c * self.com_O[1]
        ca, sa = np.cos(angle), np.sin(angle)
        return np.array([com_x + ca * (x - com_x) - sa * (y - com_y), com_y + sa * (x - com_x) + ca * (y - com_y),
                         float(poses.wrap_angle(theta + angle))])

    def _turned(self, support: np.ndarray, p: np.ndarray, angle: float) -> tuple[np.ndarray, np.ndarray, float]:
        """The belief after a successful re-orientation: every cell's pose turned by ``angle`` about the
        object's centre of mass, rounded to the grid (the search's model of a re-orientation WRT); and the turn
        left to apply, 0. When every turned cell falls off the grid (an adaptive grid's window spans a few
        degrees, a turn 45), the belief is kept on its cells and the whole ``angle`` is returned as the turn
        left: a rigid turn of the whole belief leaves each cell's offset from the MAP pose nearly as it was
        (exactly so about the centre of mass of the MAP pose), so the later risks and observations are those of
        the unturned cells and only where the arm must reach moves (:meth:`goal_feasible_at`)."""
        cells = self.index.cells[support]
        c, s = np.cos(cells[:, 2]), np.sin(cells[:, 2])
        com_x = cells[:, 0] + c * self.com_O[0] - s * self.com_O[1]
        com_y = cells[:, 1] + s * self.com_O[0] + c * self.com_O[1]
        ca, sa = np.cos(angle), np.sin(angle)
        x = com_x + ca * (cells[:, 0] - com_x) - sa * (cells[:, 1] - com_y)
        y = com_y + sa * (cells[:, 0] - com_x) + ca * (cells[:, 1] - com_y)
        theta = cells[:, 2] + angle
        centre = np.asarray(self.grid.center)
        flat = self.index.flat_index(x - centre[0], y - centre[1], poses.wrap_angle(theta - centre[2]))
        keep = flat >= 0                      # turned off the grid: that mass is lost to the model
        if not keep.any():
            return support, p, angle
        cells_new, inverse = np.unique(flat[keep], return_inverse=True)
        mass = np.bincount(inverse.ravel(), weights=p[keep])
        return cells_new, mass / mass.sum(), 0.0

    def _merge_by_variance(self, support: np.ndarray, p: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """Belief-dependent clustering (root only): observations whose resulting beliefs have similar
        standard deviations in every dimension (within ``variance_tolerance``, relative, in cells) are
        merged. The per-observation moments come from one weighted bincount per coordinate."""
        seen = obs >= 0
        if not seen.any():
            return obs
        labels, inverse = np.unique(obs[seen], return_inverse=True)
        if len(labels) < 2:
            return obs
        cells = self.index.cells[support[seen]]
        w = p[seen]
        centre_theta = cells[int(np.argmax(w)), 2]
        coords = np.stack([cells[:, 0], cells[:, 1], poses.wrap_angle(cells[:, 2] - centre_theta)], 1)
        mass = np.bincount(inverse, weights=w)
        first = np.stack([np.bincount(inverse, weights=w * coords[:, a]) for a in range(3)], 1) / mass[:, None]
        second = np.stack([np.bincount(inverse, weights=w * coords[:, a] ** 2) for a in range(3)], 1) / mass[:, None]
        stds = np.sqrt(np.maximum(second - first ** 2, 0.0)) / self.grid.spacing
        target = labels.copy()
        representatives: list[int] = []
        for index in range(len(labels)):
            for r in representatives:
                if np.all(np.abs(stds[index] - stds[r]) <= self.variance_tolerance * np.maximum(stds[r], 1.0)):
                    target[index] = labels[r]
                    break
            else:
                representatives.append(index)
        merged = obs.copy()
        merged[seen] = target[inverse]
        return merged

    def value(self, support: np.ndarray, p: np.ndarray, depth: int, root: bool = False,
              turn: float = 0.0) -> tuple[float, int, list]:
        """``(rho_depth(b), best WRT index, per-WRT values)`` for the belief with mass ``p`` on the cells
        ``support`` (beliefs in the tree are sparse: an observation keeps only its cluster's cells), turned by
        ``turn`` beyond its grid (see :meth:`_turned`)."""
        self.nodes += 1
        offsets = self.index.of(self.index.cells[support[int(np.argmax(p))]], support)
        if depth == 0:
            if self.leaf == "risk" and not self.goal_feasible_at(support, p, turn):
                return 1.0, -1, []
            return self.leaf_value(p, offsets, support), -1, []
        transition = NodeTransition(self.grid, support, p)
        values = [self.action_value(j, support, p, offsets, depth, root, turn, transition)
                  for j in range(len(self.actions))]
        best = int(np.argmin(values))
        return values[best], best, values

    def action_value(self, j: int, support: np.ndarray, p: np.ndarray, offsets: np.ndarray, depth: int,
                     root: bool = False, turn: float = 0.0, transition: NodeTransition | None = None) -> float:
        """``sum_o Pr(o | b, tau_j(b)) rho_{depth-1}(SE(b, o, tau_j(b)))`` for WRT ``j`` (``depth >= 1``);
        ``transition``: the node's (shared by its WRTs; made here when not given)."""
        action = self.actions[j]
        obs = self._labels[j][offsets]
        if root and self.variance_tolerance > 0:
            obs = self._merge_by_variance(support, p, obs)
        seen = obs >= 0
        probs = np.bincount(obs[seen], weights=p[seen]) if seen.any() else np.zeros(0)
        order = np.argsort(probs)[::-1]
        chosen, total = [], 0.0
        for c in order:
            if probs[c] <= 0:
                break
            chosen.append(c)
            total += probs[c]
            if total >= self.coverage * probs.sum():
                break
        if not chosen:      # nothing predicted (all offsets pruned): the WRT is uninformative here
            return self.value(support, p, depth - 1, turn=turn)[0]
        if self.model is not None and transition is None:
            transition = NodeTransition(self.grid, support, p)
        expected = 0.0
        for c in chosen:
            keep = obs == c
            if self.model is None:
                child_support, child = support[keep], p[keep] / p[keep].sum()
            else:
                child_support, child = self.estimator_update(j, support, p, offsets, keep, transition)
            child_turn = turn
            if action.wrt.kind == "reorient":
                child_support, child, left = self._turned(child_support, child, action.wrt.reorientation_angle)
                child_turn = turn + left
            expected += probs[c] / total * self.value(child_support, child, depth - 1, turn=child_turn)[0]
        return expected

    def estimator_update(self, j: int, support: np.ndarray, p: np.ndarray, offsets: np.ndarray, keep: np.ndarray,
                         transition: NodeTransition) -> tuple[np.ndarray, np.ndarray]:
        """``SE(b, o_c, tau_j)`` with the estimator's model (:mod:`wrt_drake.planning.search_model`) for the
        cluster whose cells (of ``support``, at ``offsets`` from the MAP pose) are ``keep``: the observation is
        the nominal one of its most likely cell; the belief is moved by the transition that observation's
        contacts condition, then weighed by its likelihood. Returns the child's cells and normalised mass."""
        action = self.actions[j]
        features = action.features
        members = np.flatnonzero(keep)
        rep = int(offsets[members[int(np.argmax(p[members]))]])
        w_hat = self.index.cells[support[int(np.argmax(p))]]
        if features.has_contact(rep):
            bump = self.model.bump(action.wrt.name)
            cells, predicted = transition.predict(bump, features.bump(rep, self.com_O, float(w_hat[2]), bump))
            cell_offsets = self.index.of(w_hat, cells)
        else:
            cells, predicted, cell_offsets = support, p, offsets
        log_l = features.log_likelihood(cell_offsets, rep, self.model.observation)
        weights = predicted * np.exp(log_l - log_l.max())
        kept = weights > CHILD_FLOOR * weights.max()
        return cells[kept], weights[kept] / weights[kept].sum()

    def _break_ties(self, support: np.ndarray, p: np.ndarray, depth: int, values: list, candidates) -> tuple:
        """The root's choice among ``candidates``: least ``rho_depth``; WRTs within :data:`TIE_TOLERANCE` of
        it are told apart by ``rho_{depth-1}``, then ``rho_{depth-2}``, ... down to ``rho_1``; the first
        (in WRT order) of those still tied. Returns ``(choice, [(d, {j: rho_d}), ...])``, the depths used.

        Why: the leaf risk has a floor (a belief on one cell keeps the mass of that cell outside ``W_G``), and
        once the belief is on a few cells a deep search can find that every WRT reaches it within ``depth``
        steps, so their values tie exactly and the first WRT, the goal, would win by its place in the list
        (measured on the drill at depth 3 in Fig. 6: 123 of 262 decisions tied, the goal chosen in 106). The
        shallower value says which WRT gets there sooner."""
        tied = sorted(set(candidates))
        used = []
        offsets = self.index.of(self.index.cells[support[int(np.argmax(p))]], support)
        for d in range(depth, 0, -1):
            if d == depth:
                by = {j: values[j] for j in tied}
            else:
                by = {j: self.action_value(j, support, p, offsets, d, root=True) for j in tied}
                used.append((d, by))
            least = min(by.values())
            tied = [j for j in tied if by[j] <= least + TIE_TOLERANCE]
            if len(tied) == 1:
                break
        return tied[0], used

    def on_lattice(self, grid: PoseGrid) -> bool:
        """Whether ``grid`` has this search's lattice (shape and cell sizes; its centre may differ)."""
        return tuple(grid.shape) == tuple(self.grid.shape) and bool(
            np.allclose(grid.spacing, self.grid.spacing, rtol=1e-9, atol=0.0))

    def use_grid(self, grid: PoseGrid) -> None:
        """Index beliefs on ``grid``: the same lattice as the search's, centred elsewhere (an adaptive grid's
        window). The offsets, labels and goal fractions depend on the lattice only, so they carry over."""
        if grid == self.grid:
            return
        if not self.on_lattice(grid):
            raise ValueError(f"the search was prepared for cells of {self.grid.spacing} (shape {self.grid.shape}); "
                             f"the belief's grid has cells of {grid.spacing} (shape {grid.shape})")
        self.grid, self.index = grid, OffsetIndex(grid)

    def search(self, p: np.ndarray, depth: int, grid: PoseGrid | None = None, allowed=None) -> SearchResult:
        """Choose among the WRTs by ``depth``-step lookahead from the belief ``p`` (grid-shaped or flat) on
        ``grid`` (default: the grid the search was prepared on, or last used). ``allowed``: the indices of
        the WRTs that may be chosen (default all; ``values`` has every WRT's). Ties are broken by shallower
        lookahead (:meth:`_break_ties`)."""
        if grid is not None:
            self.use_grid(grid)
        self.nodes = 0
        flat = np.asarray(p, dtype=float).ravel()
        support = np.nonzero(flat > 1e-12 * flat.max())[0]
        weights = flat[support] / flat[support].sum()
        value, choice, values = self.value(support, weights, depth, root=True)
        if depth == 0:
            return SearchResult(choice=choice, value=value, values=values, nodes=self.nodes)
        candidates = range(len(self.actions)) if allowed is None else list(allowed)
        if not candidates:
            raise ValueError("no WRT is allowed: nothing to choose from")
        choice, tiebreak = self._break_ties(support, weights, depth, values, candidates)
        return SearchResult(choice=choice, value=values[choice], values=values, nodes=self.nodes, tiebreak=tiebreak,
                            predicted_risk=self.predicted_risk(support, weights, choice))

    def predicted_risk(self, support: np.ndarray, p: np.ndarray, j: int) -> float:
        """``sum_o Pr(o | b, tau_j) rho_0(SE(b, o, tau_j))``: the depth-1 value of WRT ``j`` at the root with the
        risk at the leaves (also for the entropy variant), the risk the search expects the estimator to report
        after executing ``tau_j``."""
        leaf, self.leaf = self.leaf, "risk"
        try:
            offsets = self.index.of(self.index.cells[support[int(np.argmax(p))]], support)
            return float(self.action_value(j, support, p, offsets, 1, root=True))
        finally:
            self.leaf = leaf
