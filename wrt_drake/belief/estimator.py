"""The state estimator ``SE(b, a, o)`` (section III-B):

``SE(b, a, o)(w') = Pr(o | w', a) sum_w Pr(w' | w, a) b(w) / Pr(o | b, a)``

The transition is conditioned on the observed contacts (section IV-B): none leaves the object where it was;
contacts mix staying and being bumped; a re-orientation WRT mixes its three outcomes, after the belief has been
conditioned on the contacts it felt before turning.

Model mismatch. When no cell explains the observation (the best cell's log-likelihood is below
``mismatch_log_likelihood``, i.e. some reading is many sigmas from every pose) the plain update would collapse
the belief onto an arbitrary "least bad" cell. Instead the likelihood is *tempered*: raised to the power
``mismatch_log_likelihood / max log-likelihood`` (< 1), so the best cell sits exactly at the threshold and
the belief keeps its spread, and a :class:`ModelMismatchWarning` is issued. The result is always a valid,
normalised belief: never NaN, never all zero.

Adaptive grid. With a :class:`~wrt_drake.belief.refinement.GridRefinement`, the posterior moves onto the
finer grid about its MAP pose once (nearly) all of it fits there, the mass outside kept as a coarse
remainder; the window follows the MAP pose, and is given up when the remainder's posterior grows past
``leave_mass`` (see :mod:`wrt_drake.belief.refinement`); ``UpdateInfo.refined`` says when.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from wrt_drake.belief.grid import Belief
from wrt_drake.belief.motion_model import MotionModel
from wrt_drake.belief.mixture import EMPTY_WINDOW, predict_contact_mixture, predict_reorientation_mixture
from wrt_drake.belief.observation_model import ObservationModel, ObservationModelConfig, validate
from wrt_drake.belief.refinement import GridRefinement, Refined, fold
from wrt_drake.belief.transition import (BumpModel, ReorientationModel, predict_contact,
                                        transition_contacts)
from wrt_drake.task.observation import Observation

#: Cells whose predicted probability is below this fraction of the largest are not evaluated (their
#: posterior would stay below it times the likelihood ratio, i.e. negligible).
ACTIVE_FRACTION = 1e-12


class ModelMismatchWarning(RuntimeWarning):
    """An observation that no pose on the grid explains."""


@dataclass
class UpdateInfo:
    """What one update did: ``log_evidence = log Pr(o | b, a)`` (up to the dropped constants), whether the
    likelihood was tempered (model mismatch) and by what power, the cells evaluated, and any warnings."""

    log_evidence: float
    max_log_likelihood: float
    tempered: bool = False
    temper_power: float = 1.0
    active_cells: int = 0
    warnings: list = field(default_factory=list)
    refined: Refined | None = None


@dataclass(frozen=True)
class StateEstimator:
    """``SE(b, a, o)`` for one object: its observation model, centre of mass and transition parameters
    (``motion``: the object's fitted models, see :meth:`bump_model`; None: ``bump`` for every action)."""

    observation_model: ObservationModel
    com_O: np.ndarray
    bump: BumpModel = BumpModel()
    mismatch_log_likelihood: float = -60.0
    refinement: GridRefinement | None = None
    motion: MotionModel | None = None

    @staticmethod
    def for_object(geometry, config: ObservationModelConfig = ObservationModelConfig(),
                   bump: BumpModel = BumpModel(), refinement: GridRefinement | None = None,
                   motion: MotionModel | None = None) -> "StateEstimator":
        """The estimator of an :class:`~wrt_drake.objects.geometry.ObjectGeometry` (its SDF grid is cached);
        ``refinement``: the adaptive grid (None: the belief stays on its initial grid); ``motion``: the
        object's fitted transition models (None: ``bump``)."""
        from wrt_drake.geometry.sdf import signed_distance_grid

        vertices = np.asarray(geometry.mesh.vertices)
        radius = float(np.max(np.hypot(vertices[:, 0], vertices[:, 1])))
        model = ObservationModel(signed_distance_grid(geometry), object_radius=radius,
                                 object_height=float(vertices[:, 2].max()), config=config)
        return StateEstimator(observation_model=model, com_O=np.asarray(geometry.center_of_mass, dtype=float),
                              bump=bump, refinement=refinement, motion=motion)

    def bump_model(self, observation: Observation) -> BumpModel:
        """The stay/bump model of the action that made ``observation``: the fitted model of its group (its
        WRT, or its contact type: :class:`~wrt_drake.belief.motion_model.MotionModel`) when the object has
        fitted models, else ``bump``."""
        if self.motion is None:
            return self.bump
        return self.motion.bump_for(observation.wrt_name, (a.name for a in observation.aspects if a.contacts))

    def bump_for(self, wrt) -> BumpModel:
        """The stay/bump model the estimator will apply after a contact of the WRT ``wrt``, as the lookahead
        search predicts it (before the contacts are known): the WRT's fitted model, or under a contact-type
        grouping the arm's (a guarded move stopped by the object); ``bump`` without fitted models."""
        if self.motion is None:
            return self.bump
        return self.motion.bump_for(wrt.name, ("arm",))

    def predict(self, belief: Belief, observation: Observation, reorientation: ReorientationModel | None = None) -> Belief:
        """``sum_w Pr(w' | w, a) b(w)``, conditioned on the observed contacts (each physical contact once:
        :func:`~wrt_drake.belief.transition.transition_contacts`). A belief on a fine window moves with its
        remainder, and a bump can push its mass out of the window (:mod:`wrt_drake.belief.mixture`)."""
        if reorientation is not None:
            if self.refinement is not None:  # the turn's outcomes do not fit in a refined window
                belief = self.refinement.coarsen(belief)
            return predict_reorientation_mixture(belief, self.com_O, reorientation)
        contacts = transition_contacts(observation)
        if not contacts:
            return belief.copy()
        points = np.stack([c.p_W for c in contacts])
        normals = np.stack([c.n_W for c in contacts])
        bump = self.bump_model(observation)
        outside = self._outside(belief)
        if belief.remainder is None and outside is None:
            return predict_contact(belief, self.com_O, points, normals, bump)
        return predict_contact_mixture(belief, self.com_O, points, normals, bump, outside)

    def _outside(self, belief: Belief):
        """The grid that holds ``belief``'s mass outside its fine window (None: it is on no window)."""
        if belief.remainder is not None:
            return belief.remainder.grid
        if self.refinement is None or not self.refinement.same_cells(belief.grid):
            return None
        grid = self.refinement.remainder_grid(belief)
        return None if grid == belief.grid else grid

    def update(self, belief: Belief, observation: Observation,
               reorientation: ReorientationModel | None = None) -> tuple[Belief, UpdateInfo]:
        """``SE(b, a, o)`` and what happened on the way (see the module docstring).

        A re-orientation's contacts are felt before it turns the object (the guarded move and the closing
        fingers, then the turn): the belief is conditioned on them first, as for an information WRT, and then
        turned, ``b' = T_turn(SE(b, a, o))`` (the order the lookahead search models).

        A belief with a remainder is updated part by part with one normaliser: every cell of the window and
        of the remainder is weighed by its likelihood, ``(1 - r) b_V(w) Pr(o | w)`` and ``b_R(w) Pr(o | w)``,
        so the remainder's posterior mass grows when the observation is likelier outside the window."""
        if reorientation is not None:
            observed, info = self.update(belief, observation)
            turned = self.predict(observed, observation, reorientation)
            if self.refinement is not None:
                turned, info.refined = self.refinement.apply(turned)
            return turned, info
        validate(observation)
        predicted = self.predict(belief, observation, reorientation)
        parts = [(predicted.grid, (1.0 - predicted.remainder_mass) * predicted.p)]
        if predicted.remainder is not None:
            parts.append((predicted.remainder.grid, predicted.remainder.p))
        top = max(float(w.max()) for _, w in parts)
        actives = [w > ACTIVE_FRACTION * top for _, w in parts]

        def likelihoods(prune: bool) -> list[np.ndarray]:
            out = []
            for (grid, w), active in zip(parts, actives):
                if not active.any():
                    out.append(np.full(grid.shape, -np.inf))
                    continue
                with np.errstate(divide="ignore"):
                    log_prior = np.log(w) if prune else None
                out.append(self.observation_model.log_likelihood(observation, grid, active=active,
                                                                 log_prior=log_prior))
            return out

        log_ls = likelihoods(prune=True)
        best = max(float(l.max()) for l in log_ls)
        if best < self.mismatch_log_likelihood:  # tempering must see every cell: evaluate without pruning
            log_ls = likelihoods(prune=False)
            best = max(float(l.max()) for l in log_ls)
        info = UpdateInfo(log_evidence=0.0, max_log_likelihood=best,
                          active_cells=int(sum(np.isfinite(l).sum() for l in log_ls)))
        if not np.isfinite(best) or best < self.mismatch_log_likelihood:
            power = 0.0 if not np.isfinite(best) else self.mismatch_log_likelihood / best
            log_ls = [np.where(active, power * np.where(np.isfinite(l), l, -np.inf), -np.inf) if power > 0
                      else np.where(active, 0.0, -np.inf) for l, active in zip(log_ls, actives)]
            message = (f"observation of {observation.wrt_name!r} is not explained by any pose on the grid "
                       f"(best log-likelihood {best:.1f} < {self.mismatch_log_likelihood}); "
                       f"likelihood tempered by power {power:.3f}")
            warnings.warn(message, ModelMismatchWarning, stacklevel=2)
            info.tempered, info.temper_power = True, power
            info.warnings.append(message)
            best = max(float(l[active].max()) for l, active in zip(log_ls, actives) if active.any())
        weights = [w * np.exp(l - best) for (_, w), l in zip(parts, log_ls)]
        total = float(sum(w.sum() for w in weights))
        info.log_evidence = float(np.log(total) + best) if total > 0 else -np.inf
        if not np.isfinite(total) or total <= 0:  # cannot happen after tempering; keep the prediction if it does
            message = f"update with {observation.wrt_name!r} produced no mass; keeping the predicted belief"
            warnings.warn(message, ModelMismatchWarning, stacklevel=2)
            info.warnings.append(message)
            return predicted, info
        if len(parts) == 1:
            posterior = Belief(predicted.grid, weights[0])
        elif weights[0].sum() > EMPTY_WINDOW * total:
            posterior = Belief.mixture(predicted.grid, weights[0], parts[1][0], weights[1])
        else:  # the observation rules out the whole window: the belief is its remainder
            posterior = Belief(parts[1][0], weights[1] + fold(weights[0], predicted.grid, parts[1][0]))
        if self.refinement is not None:
            posterior, info.refined = self.refinement.apply(posterior)
        return posterior, info
