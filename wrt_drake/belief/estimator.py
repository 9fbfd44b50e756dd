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
finer grid about its MAP pose once (nearly) all of it fits there, and the window follows the MAP pose
(see :mod:`wrt_drake.belief.refinement`); ``UpdateInfo.refined`` says when.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from wrt_drake.belief.grid import Belief
from wrt_drake.belief.observation_model import ObservationModel, ObservationModelConfig, validate
from wrt_drake.belief.refinement import GridRefinement, Refined
from wrt_drake.belief.transition import (BumpModel, ReorientationModel, predict_contact, predict_reorientation,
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
    """``SE(b, a, o)`` for one object: its observation model, centre of mass and transition parameters."""

    observation_model: ObservationModel
    com_O: np.ndarray
    bump: BumpModel = BumpModel()
    mismatch_log_likelihood: float = -60.0
    refinement: GridRefinement | None = None

    @staticmethod
    def for_object(geometry, config: ObservationModelConfig = ObservationModelConfig(),
                   bump: BumpModel = BumpModel(), refinement: GridRefinement | None = None) -> "StateEstimator":
        """The estimator of an :class:`~wrt_drake.objects.geometry.ObjectGeometry` (its SDF grid is cached);
        ``refinement``: the adaptive grid (None: the belief stays on its initial grid)."""
        from wrt_drake.geometry.sdf import signed_distance_grid

        vertices = np.asarray(geometry.mesh.vertices)
        radius = float(np.max(np.hypot(vertices[:, 0], vertices[:, 1])))
        model = ObservationModel(signed_distance_grid(geometry), object_radius=radius,
                                 object_height=float(vertices[:, 2].max()), config=config)
        return StateEstimator(observation_model=model, com_O=np.asarray(geometry.center_of_mass, dtype=float),
                              bump=bump, refinement=refinement)

    def predict(self, belief: Belief, observation: Observation, reorientation: ReorientationModel | None = None) -> Belief:
        """``sum_w Pr(w' | w, a) b(w)``, conditioned on the observed contacts (each physical contact once:
        :func:`~wrt_drake.belief.transition.transition_contacts`)."""
        if reorientation is not None:
            if self.refinement is not None:  # the turn's outcomes do not fit in a refined window
                belief = self.refinement.coarsen(belief)
            return predict_reorientation(belief, self.com_O, reorientation)
        contacts = transition_contacts(observation)
        if not contacts:
            return belief.copy()
        points = np.stack([c.p_W for c in contacts])
        normals = np.stack([c.n_W for c in contacts])
        return predict_contact(belief, self.com_O, points, normals, self.bump)

    def update(self, belief: Belief, observation: Observation,
               reorientation: ReorientationModel | None = None) -> tuple[Belief, UpdateInfo]:
        """``SE(b, a, o)`` and what happened on the way (see the module docstring).

        A re-orientation's contacts are felt before it turns the object (the guarded move and the closing
        fingers, then the turn): the belief is conditioned on them first, as for an information WRT, and then
        turned, ``b' = T_turn(SE(b, a, o))`` (the order the lookahead search models)."""
        if reorientation is not None:
            observed, info = self.update(belief, observation)
            turned = self.predict(observed, observation, reorientation)
            if self.refinement is not None:
                turned, info.refined = self.refinement.apply(turned)
            return turned, info
        validate(observation)
        predicted = self.predict(belief, observation, reorientation)
        active = predicted.p > ACTIVE_FRACTION * predicted.p.max()
        with np.errstate(divide="ignore"):
            log_prior = np.log(predicted.p)
        log_l = self.observation_model.log_likelihood(observation, predicted.grid, active=active, log_prior=log_prior)
        best = float(log_l.max())
        if best < self.mismatch_log_likelihood:  # tempering must see every cell: evaluate without pruning
            log_l = self.observation_model.log_likelihood(observation, predicted.grid, active=active)
            best = float(log_l.max())
        info = UpdateInfo(log_evidence=0.0, max_log_likelihood=best, active_cells=int(np.isfinite(log_l).sum()))
        if not np.isfinite(best) or best < self.mismatch_log_likelihood:
            power = 0.0 if not np.isfinite(best) else self.mismatch_log_likelihood / best
            finite = np.where(np.isfinite(log_l), log_l, -np.inf)
            log_l = np.where(active, power * finite, -np.inf) if power > 0 else np.where(active, 0.0, -np.inf)
            message = (f"observation of {observation.wrt_name!r} is not explained by any pose on the grid "
                       f"(best log-likelihood {best:.1f} < {self.mismatch_log_likelihood}); "
                       f"likelihood tempered by power {power:.3f}")
            warnings.warn(message, ModelMismatchWarning, stacklevel=2)
            info.tempered, info.temper_power = True, power
            info.warnings.append(message)
            best = float(log_l[active].max())
        weights = predicted.p * np.exp(log_l - best)
        total = weights.sum()
        info.log_evidence = float(np.log(total) + best) if total > 0 else -np.inf
        if not np.isfinite(total) or total <= 0:  # cannot happen after tempering; keep the prediction if it does
            message = f"update with {observation.wrt_name!r} produced no mass; keeping the predicted belief"
            warnings.warn(message, ModelMismatchWarning, stacklevel=2)
            info.warnings.append(message)
            return predicted, info
        posterior = Belief(predicted.grid, weights)
        if self.refinement is not None:
            posterior, info.refined = self.refinement.apply(posterior)
        return posterior, info
