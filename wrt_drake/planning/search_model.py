"""The estimator's model as the lookahead search simulates it: ``SE(b, o_c, tau)`` for a canonical observation.

The estimator (:mod:`wrt_drake.belief.estimator`) updates a belief with the transition conditioned on the
observed contacts and then the observation model's likelihood,

``SE(b, o, tau)(w') ∝ Pr(o | w', tau) sum_w Pr(w' | w, tau, o) b(w)``.

The search (:mod:`wrt_drake.planning.search`) simulates the same update for each canonical observation it
expands (a cluster ``c`` of nominal observations, :mod:`wrt_drake.planning.reduction`), in the same order, with
the estimator's own parameter objects (its :class:`~wrt_drake.belief.observation_model.ObservationModelConfig`
and its :class:`~wrt_drake.belief.transition.BumpModel` for the WRT, see :class:`SearchModel`):

* **The observation** ``o_c`` is the nominal observation of the cluster's *representative*: the cluster's most
  likely cell under the belief being expanded (the observation the estimator is likeliest to receive from
  that cluster; the reduction's fixed representative, chosen under the diffuse prior, can lie far from a
  focused belief).
* **Its likelihood** at a cell ``w'`` whose own nominal observation (the WRT at the same instantiation pose) is
  ``o'`` is the observation model's, evaluated in the space of nominal observations
  (:meth:`NominalFeatures.log_likelihood`):

  ``log Pr(o_c | w') = -k_s |S(o_c) xor S(o')| + sum_i [-d_i^2 / 2 sigma_l^2 - a_i^2 / 2 sigma_n^2]``,

  the sum over the fingertips touching in both, with ``d_i = n'_i . (l_i - l'_i)`` the distance of ``o_c``'s
  contact location ``l_i`` from the surface at ``w'`` (the tangent plane through ``w'``'s own contact ``l'_i``
  with its normal ``n'_i``) and ``a_i`` the angle between the two sensed normals; ``sigma_l``, ``sigma_n`` the
  fingertips' sigmas of the estimator's configuration. A sensor touching in one observation and not in the
  other costs ``k_s = depth_cap_sigmas^2 / 2`` (8 nats): the most a swept path through the object costs in the
  observation model, which is what a finger that touched at ``w'`` but closed freely in ``o_c`` (or the
  reverse) amounts to. Approximations: first order in the surface's curvature; the swept-path term of a
  contact that ended a little deeper or shallower is left out (the model's floored path forgives the last
  5 mm); pads have no location in the nominal observations, so they count only through the contact set.
* **The transition** of an observation without contacts is the identity (the object stays). With contacts it
  is the estimator's mixture ``(1 - p_b) G(sigma_stay) + p_b G(bump(w), sigma_bump)``, the stay part exactly as
  the estimator computes it (:func:`~wrt_drake.belief.transition.separable_blur`), the bump from ``o_c``'s
  fingertip contacts (unit forces ``-n_i`` at ``l_i``). Approximations: the bump's torque is taken about the
  centre of mass at the instantiation pose for every cell (the estimator takes it at each cell's own pose: the
  centres differ by the belief's spread, a few mm to cm, against a lever of several cm, and the bump's own
  spread is 0.1 rad), so the bump is one rigid shift of the belief followed by the blur; pad contacts, which
  have no location here, push nothing.

The branch probabilities ``Pr(o_c | b, tau)`` stay the cluster's belief mass (the mass of the cells whose
nominal observation is in the cluster, normalised over the clusters expanded): the likelihood is a density at
one observation, and a cluster holds many; to first order in the noise the probability that the observation
falls in the cluster is the mass of the cells that nominally produce it.

This module holds the numbers and the maths; the search applies them (:class:`~wrt_drake.planning.search.LookaheadSearch`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numba
import numpy as np

from wrt_drake.belief.grid import PoseGrid
from wrt_drake.belief.observation_model import ObservationModelConfig
from wrt_drake.belief.transition import BumpModel, _blur_matrices
from wrt_drake.planning.nominal import NominalObservations

#: Cells of a predicted belief below this fraction of its largest are not weighed, and cells of a child below
#: :data:`CHILD_FLOOR` of its largest are dropped: each drops at most the fraction times the grid's cell count
#: of its largest cell's mass (0.05 of it on the fine window's 47 000 cells, far less in practice: values moved
#: by less than 1e-4 against a floor of 1e-9 on the drill's first decision).
PREDICTED_FLOOR = 1e-6
CHILD_FLOOR = 1e-6
#: Entries of a (row-normalised) blur matrix below this are left out of the search's blur (:func:`blur`).
BAND_FLOOR = 1e-12


def estimator_bump(estimator, wrt) -> BumpModel:
    """The bump model the estimator applies after ``wrt``'s contacts: ``estimator.bump_for(wrt)`` where the
    estimator has one (a model per WRT), else its single ``estimator.bump``."""
    bump_for = getattr(estimator, "bump_for", None)
    return bump_for(wrt) if callable(bump_for) else estimator.bump


@dataclass(frozen=True)
class SearchModel:
    """The estimator's parameter objects, as the search uses them: its observation model's configuration and
    the bump model of each WRT (by name). Built from the estimator by :meth:`of_estimator`, never copied."""

    observation: ObservationModelConfig
    bumps: dict = field(default_factory=dict)

    @staticmethod
    def of_estimator(estimator, wrts) -> "SearchModel":
        """The model of the :class:`~wrt_drake.belief.estimator.StateEstimator` ``estimator`` for ``wrts``."""
        return SearchModel(observation=estimator.observation_model.config,
                           bumps={w.name: estimator_bump(estimator, w) for w in wrts})

    def bump(self, wrt_name: str) -> BumpModel:
        if wrt_name not in self.bumps:
            raise KeyError(f"the search model has no bump model for the WRT {wrt_name!r}")
        return self.bumps[wrt_name]


@dataclass(frozen=True)
class NominalFeatures:
    """A WRT's nominal observations as the likelihood needs them, per offset of the lattice: the contact set
    ``mask``; for each fingertip whether it touched (``touched``, (n, 3)), its contact location ``location``
    and outward normal ``normal`` ((n, 3, 3), zero where it did not touch) and the plane constant
    ``plane = normal . location`` ((n, 3))."""

    mask: np.ndarray
    touched: np.ndarray
    location: np.ndarray
    normal: np.ndarray
    plane: np.ndarray

    @staticmethod
    def of(nominal: NominalObservations) -> "NominalFeatures":
        touched = np.isfinite(nominal.tip_location).all(axis=-1) & np.isfinite(nominal.tip_normal).all(axis=-1)
        location = np.where(touched[..., None], nominal.tip_location, 0.0)
        normal = np.where(touched[..., None], nominal.tip_normal, 0.0)
        return NominalFeatures(mask=np.asarray(nominal.contact_mask, dtype=np.int64), touched=touched,
                               location=location, normal=normal, plane=np.einsum("nkx,nkx->nk", normal, location))

    def has_contact(self, rep: int) -> bool:
        return bool(self.mask[rep] != 0)

    def log_likelihood(self, cells: np.ndarray, rep: int, config: ObservationModelConfig) -> np.ndarray:
        """``log Pr(o_rep | w')`` for the cells at the lattice offsets ``cells`` (-1: off the lattice, -inf), the
        observation being the nominal one at offset ``rep`` (see the module docstring)."""
        return _log_likelihood(np.asarray(cells, dtype=np.int64), self.mask, self.touched, self.location,
                               self.normal, self.plane, int(rep), float(config.fingertip_sigma_location),
                               float(config.fingertip_sigma_normal), 0.5 * float(config.depth_cap_sigmas) ** 2)

    def bump(self, rep: int, com_O, theta_hat: float, model: BumpModel) -> tuple[float, float, float]:
        """The rigid bump ``(dx, dy, dtheta)`` (world frame) of the nominal contacts at offset ``rep`` of the WRT
        instantiated at a pose of heading ``theta_hat``: unit forces ``v_i = -n_i`` at the fingertip contacts
        ``l_i`` (the instantiation frame, where the object at zero offset has its centre of mass at ``com_O``),
        translation ``metres_per_unit_force * R(theta_hat) sum v_i``, turn ``radians_per_unit_torque * sum
        ((l_i - com_O) x v_i)_z`` (see the module docstring)."""
        touched = self.touched[rep]
        v = -self.normal[rep][touched][:, :2]
        lever = self.location[rep][touched][:, :2] - np.asarray(com_O, dtype=float)[:2]
        force = v.sum(axis=0)
        torque = float((lever[:, 0] * v[:, 1] - lever[:, 1] * v[:, 0]).sum())
        c, s = np.cos(theta_hat), np.sin(theta_hat)
        return (model.metres_per_unit_force * (c * force[0] - s * force[1]),
                model.metres_per_unit_force * (s * force[0] + c * force[1]),
                model.radians_per_unit_torque * torque)


@functools.lru_cache(maxsize=64)
def _banded_blur(grid: PoseGrid, sigma: float):
    """The estimator's blur matrices of ``sigma`` on ``grid`` (:func:`~wrt_drake.belief.transition.separable_blur`)
    with, per source row, the target indices where the row is above :data:`BAND_FLOOR` (its band)."""
    bands = []
    for M in _blur_matrices(grid, float(sigma)):
        count = (M > BAND_FLOOR).sum(axis=1)
        index = np.zeros(M.shape, dtype=np.int64)
        for row in range(len(M)):
            nonzero = np.nonzero(M[row] > BAND_FLOOR)[0]
            index[row, :len(nonzero)] = nonzero
        bands += [np.ascontiguousarray(M), index, count.astype(np.int64)]
    return tuple(bands)


@numba.njit(cache=True)
def _banded_separable(p, Mx, ix, cx, My, iy, cy, Mt, it, ct):
    """``out[a, b, c] = sum_ijk Mx[i, a] My[j, b] Mt[k, c] p[i, j, k]``, each factor over its band, zero
    sources skipped (the sum of :func:`~wrt_drake.belief.transition.separable_blur`, without BLAS)."""
    nx, ny, nt = p.shape
    a = np.zeros((nx, ny, nt))
    for i in range(nx):
        for j in range(ny):
            for k in range(nt):
                v = p[i, j, k]
                if v != 0.0:
                    for m in range(cx[i]):
                        a[ix[i, m], j, k] += Mx[i, ix[i, m]] * v
    b = np.zeros((nx, ny, nt))
    for i in range(nx):
        for j in range(ny):
            for k in range(nt):
                v = a[i, j, k]
                if v != 0.0:
                    for m in range(cy[j]):
                        b[i, iy[j, m], k] += My[j, iy[j, m]] * v
    out = np.zeros((nx, ny, nt))
    for i in range(nx):
        for j in range(ny):
            for k in range(nt):
                v = b[i, j, k]
                if v != 0.0:
                    for m in range(ct[k]):
                        out[i, j, it[k, m]] += Mt[k, it[k, m]] * v
    return out


def blur(p: np.ndarray, grid: PoseGrid, sigma: float) -> np.ndarray:
    """:func:`~wrt_drake.belief.transition.separable_blur` (the same matrices, entries below :data:`BAND_FLOOR`
    of a source's row left out), computed without BLAS: the search calls it on small arrays hundreds of
    times per decision, where a threaded BLAS on a busy machine is slower than one plain loop."""
    return _banded_separable(np.ascontiguousarray(p, dtype=float), *_banded_blur(grid, float(sigma)))


@numba.njit(cache=True)
def _mix_shifted(stay, bumped, p_bump, sx, sy, st, wraps):
    """``(1 - p_bump) stay[w] + p_bump bumped[w - s]``, the shift ``s`` in cells, ``bumped`` read by trilinear
    interpolation (clamped to the grid; theta wrapped when the grid wraps)."""
    nx, ny, nt = stay.shape
    out = np.empty((nx, ny, nt))
    for i in range(nx):
        fx = i - sx
        bx = int(np.floor(fx))
        ax = fx - bx
        for j in range(ny):
            fy = j - sy
            by = int(np.floor(fy))
            ay = fy - by
            for k in range(nt):
                ft = k - st
                bt = int(np.floor(ft))
                at = ft - bt
                v = 0.0
                for dx in range(2):
                    wx = ax if dx == 1 else 1.0 - ax
                    x = bx + dx
                    if x < 0 or x >= nx:
                        continue
                    for dy in range(2):
                        wy = ay if dy == 1 else 1.0 - ay
                        y = by + dy
                        if y < 0 or y >= ny:
                            continue
                        for dt in range(2):
                            wt = at if dt == 1 else 1.0 - at
                            t = bt + dt
                            if wraps:
                                t = t % nt
                            elif t < 0 or t >= nt:
                                continue
                            v += wx * wy * wt * bumped[x, y, t]
                out[i, j, k] = (1.0 - p_bump) * stay[i, j, k] + p_bump * v
    return out


@numba.njit(cache=True)
def _log_likelihood(cells, mask, touched, location, normal, plane, rep, sigma_l, sigma_n, switch_cost):
    """:meth:`NominalFeatures.log_likelihood`, one cell at a time."""
    out = np.empty(cells.shape[0])
    for n in range(cells.shape[0]):
        c = cells[n]
        if c < 0:
            out[n] = -np.inf
            continue
        diff = mask[c] ^ mask[rep]
        switched = 0
        while diff:
            switched += diff & 1
            diff >>= 1
        total = -switch_cost * switched
        for tip in range(3):
            if touched[c, tip] and touched[rep, tip]:
                d = -plane[c, tip]
                cos = 0.0
                for x in range(3):
                    d += normal[c, tip, x] * location[rep, tip, x]
                    cos += normal[c, tip, x] * normal[rep, tip, x]
                angle = np.arccos(min(1.0, max(-1.0, cos)))
                total -= 0.5 * (d / sigma_l) ** 2 + 0.5 * (angle / sigma_n) ** 2
        out[n] = total
    return out


class NodeTransition:
    """The contact transition of one search node's belief (``p`` on the cells ``support`` of ``grid``): its
    stay blur and its bump blur are computed once and shared by every WRT and observation expanded from the
    node; each observation's bump is then a shift of the latter (trilinear, see :func:`_mix_shifted`: the blur
    and the shift commute but for the grid's edges, where the estimator renormalises each source's spread and
    the shift clamps)."""

    def __init__(self, grid: PoseGrid, support: np.ndarray, p: np.ndarray):
        self.grid, self.support, self.p = grid, support, p
        self._dense = None
        self._blurred: dict = {}

    @property
    def dense(self) -> np.ndarray:
        if self._dense is None:
            dense = np.zeros(self.grid.num_cells)
            dense[self.support] = self.p
            self._dense = dense.reshape(self.grid.shape)
        return self._dense

    def _blur(self, sigma: float) -> np.ndarray:
        if sigma not in self._blurred:
            self._blurred[sigma] = blur(self.dense, self.grid, sigma)
        return self._blurred[sigma]

    def predict(self, model: BumpModel, shift) -> tuple[np.ndarray, np.ndarray]:
        """``sum_w Pr(w' | w) b(w)`` for an observation with contacts whose bump is ``shift = (dx, dy,
        dtheta)``: ``(cells, mass)`` of the predicted belief above :data:`PREDICTED_FLOOR` of its largest."""
        spacing = self.grid.spacing
        mixed = _mix_shifted(self._blur(model.sigma_stay), self._blur(model.sigma_bump), float(model.p_bump),
                             shift[0] / spacing[0], shift[1] / spacing[1], shift[2] / spacing[2],
                             bool(self.grid.wraps)).ravel()
        cells = np.nonzero(mixed > PREDICTED_FLOOR * mixed.max())[0]
        return cells, mixed[cells]
