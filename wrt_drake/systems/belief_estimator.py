"""BeliefEstimatorSystem: the belief as Drake state, updated by ``SE(b, a, o)`` after every completed action.

Input port ``result`` (the executor's ExecutionResult: the executed request and its observation).
Abstract state: the belief and the id of the last result used. Output ports: ``belief`` (Belief), ``X_WO_map``
(RigidTransform of the MAP pose), ``summary`` (vector: MAP x, y, theta; mean x, y, theta; std x, y, theta;
entropy; MAP probability) and ``updated_through`` (the id of the last result folded in, -1 before any). The system is a thin wrapper: the estimator (``wrt_drake.belief``) does the work.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from wrt_drake.belief.estimator import StateEstimator, UpdateInfo
from wrt_drake.belief.grid import Belief
from wrt_drake.belief.transition import ReorientationModel
from wrt_drake.task.wrt import REORIENT

SUMMARY_SIZE = 11


@dataclass
class EstimatorMemory:
    """The belief, the last result id folded in, and a log of every update."""

    belief: Belief
    last_result_id: int = -1
    history: list = field(default_factory=list)

    def __deepcopy__(self, memo):
        clone = copy.copy(self)
        clone.history = list(self.history)
        return clone


def summary_vector(belief: Belief) -> np.ndarray:
    mean, var = belief.mean(), belief.variance()
    return np.concatenate([belief.map_pose(), mean, np.sqrt(var), [belief.entropy(), belief.p.max()]])


class BeliefEstimatorSystem(LeafSystem):
    """Folds each new ExecutionResult into the belief with ``SE(b, a, o)``."""

    def __init__(self, estimator: StateEstimator, initial_belief: Belief, period: float = 0.02):
        super().__init__()
        self._estimator = estimator
        self._result_port = self.DeclareAbstractInputPort("result", AbstractValue.Make(None))
        self._index = self.DeclareAbstractState(AbstractValue.Make(EstimatorMemory(belief=initial_belief)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareAbstractOutputPort("belief", lambda: AbstractValue.Make(initial_belief), self._calc_belief,
                                       prerequisites_of_calc={self.all_state_ticket()})
        self.DeclareAbstractOutputPort("X_WO_map", lambda: AbstractValue.Make(RigidTransform()), self._calc_map,
                                       prerequisites_of_calc={self.all_state_ticket()})
        self.DeclareVectorOutputPort("summary", SUMMARY_SIZE, self._calc_summary,
                                       prerequisites_of_calc={self.all_state_ticket()})
        self.DeclareVectorOutputPort("updated_through", 1, self._calc_updated_through,
                                       prerequisites_of_calc={self.all_state_ticket()})

    def memory(self, context) -> EstimatorMemory:
        return context.get_abstract_state(self._index).get_value()

    def set_belief(self, context, belief: Belief):
        """Reset the belief (e.g. a new episode's prior)."""
        memory = copy.deepcopy(self.memory(context))
        memory.belief = belief
        context.get_mutable_abstract_state(self._index).set_value(memory)

    def _update(self, context, state):
        result = self._result_port.Eval(context)
        memory = self.memory(context)
        if result is None or result.request_id == memory.last_result_id:
            return
        memory = copy.deepcopy(memory)
        memory.last_result_id = result.request_id
        if result.observation is not None:
            request = result.request
            reorientation = None
            if request is not None and request.wrt.kind == REORIENT and result.turned:   # else it let go unturned
                reorientation = ReorientationModel(delta_theta=request.wrt.reorientation_angle)
            memory.belief, info = self._estimator.update(memory.belief, result.observation, reorientation)
        else:
            in_place = result.request is not None and result.request.in_place   # a lift of the grasp held
            info = UpdateInfo(log_evidence=0.0, max_log_likelihood=0.0,
                              warnings=[] if in_place else
                              [f"result {result.request_id} ({result.status}) had no observation"])
        memory.history.append(info)
        state.get_mutable_abstract_state(self._index).set_value(memory)

    def _calc_belief(self, context, output):
        output.set_value(self.memory(context).belief)

    def _calc_map(self, context, output):
        output.set_value(RigidTransform(self.memory(context).belief.X_WO_map()))

    def _calc_updated_through(self, context, output):
        output.SetFromVector([float(self.memory(context).last_result_id)])

    def _calc_summary(self, context, output):
        output.SetFromVector(summary_vector(self.memory(context).belief))
