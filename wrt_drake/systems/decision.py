"""DecisionProcedureSystem: chooses the next WRT from the belief and issues it to the executor.

Inputs ``belief`` and ``updated_through`` (from the BeliefEstimatorSystem), ``result`` (from the executor).
Outputs ``request`` (ActionRequest) and ``log`` (the EpisodeLog). It issues the first request from the
initial belief, then waits until the executor has finished a request *and* the estimator has folded that
result in, and decides again with the updated belief. The choice itself is made by a decision procedure of
:mod:`wrt_drake.planning.procedures`; this system owns the timing and the log.

The log is the one owner of the episode's status (``done``, ``status``, ``reason``). The system ends the episode
itself on the executor's outcomes (:func:`episode_outcome`: the final grasp lifted, or an action that failed) and
when the procedure can make no progress: after a WRT was found unreachable (nothing moved, so the belief is the
same), a procedure that chooses a WRT already found unreachable from this belief would be refused again and again
(RRG-Goal has only its goal WRT), so the episode ends as ``unreachable`` with the reason
(:func:`repeated_unreachable`). Between two executed actions each WRT can be found unreachable at most once, so
an episode makes at most ``(actions + 1) * |WRTs|`` decisions. The episode runner ends it through
:meth:`DecisionProcedureSystem.end_episode` on what only the simulation knows (the object lost, the executor
timing out, the episode's time bound), and stops the simulator when the log says the episode is over.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from wrt_drake import poses
from wrt_drake.systems.episode_step import UNREACHABLE, EpisodeStep, executed_actions
from wrt_drake.systems.executor import ActionRequest
from wrt_drake.task.observation import FINGER_ASPECTS
from wrt_drake.task.wrt import GOAL


#: ``EpisodeLog.status`` while the episode goes on; the final grasp lifted ends it as :data:`GRASPED`.
RUNNING = "running"
GRASPED = "grasped"
#: ``EpisodeLog.status`` of an episode whose final grasp lifted, on a station that cannot see the object, when
#: the hand felt nothing when it closed or lost every contact during the lift (set by the episode runner).
EMPTY_HAND = "empty_hand"


def episode_outcome(request: ActionRequest, result) -> str | None:
    """The status an executor ``result`` for ``request`` ends the episode with, or None if it goes on: the
    final grasp done ends it as ``grasped``; an action that did not complete ends it with the executor's status,
    except a probe found unreachable (nothing moved: the procedure chooses again)."""
    if result.status == UNREACHABLE and not request.lift:
        return None
    if result.status != "done":
        return result.status
    return GRASPED if request.lift else None


def repeated_unreachable(steps, wrt_name: str, w_hat) -> str:
    """Why an episode whose procedure chose ``wrt_name`` (at the MAP pose ``w_hat``) again, after the executor
    found it unreachable from the same belief, cannot go on: the reason in words, with the executor's message
    from the last time it was refused (the latest step of ``steps`` with that WRT and outcome ``unreachable``)."""
    refused = next((step for step in reversed(steps) if step.wrt == wrt_name and step.outcome == UNREACHABLE), None)
    why = f" ({refused.message})" if refused is not None and refused.message else ""
    x, y, theta = (float(v) for v in w_hat)
    return (f"the decision procedure chose {wrt_name!r} again at the MAP pose x={x:+.3f} m, y={y:+.3f} m, "
            f"theta={math.degrees(theta):+.1f} deg after the arm found it unreachable from the same "
            f"belief{why}; no WRT it can choose is reachable, so the episode cannot make progress")


@dataclass
class EpisodeLog:
    """Every decision of the episode (:class:`EpisodeStep`: step, WRT, risk at decision time, MAP pose, reason,
    the time taken to choose, the outcome), the current request, and the episode's status: ``done`` once it is
    over, ``status`` why (``running`` until then) and ``reason`` in words (empty when the status says it)."""

    steps: list = field(default_factory=list)
    request: ActionRequest | None = None
    done: bool = False
    status: str = RUNNING
    reason: str = ""
    excluded: frozenset = frozenset()   # WRTs found unreachable from the current belief (cleared after an action)
    held_at: tuple | None = None        # the pose of the goal probe whose grasp the hand now holds, if any

    def __deepcopy__(self, memo):
        clone = copy.copy(self)
        clone.steps = list(self.steps)
        return clone


def held_grasp(request: ActionRequest, result) -> tuple | None:
    """The planar pose the goal probe ``request`` was instantiated at if it left the hand holding the object
    (every finger stopped by a contact), else None: what a procedure may lift in place next."""
    observation = result.observation
    if request.lift or request.wrt.kind != GOAL or observation is None:
        return None
    fingers = [a for a in observation.aspects if a.name in FINGER_ASPECTS]
    if len(fingers) != len(FINGER_ASPECTS) or not all(a.stopped_by_contact for a in fingers):
        return None
    return tuple(float(v) for v in poses.planar_pose_from_matrix(request.X_WO))


class DecisionProcedureSystem(LeafSystem):
    """Runs a decision procedure in the loop (see the module docstring)."""

    def __init__(self, procedure, initial_belief, period: float = 0.02):
        super().__init__()
        self._procedure = procedure
        self._belief_port = self.DeclareAbstractInputPort("belief", AbstractValue.Make(initial_belief))
        self._updated_port = self.DeclareVectorInputPort("updated_through", 1)
        self._result_port = self.DeclareAbstractInputPort("result", AbstractValue.Make(None))
        self._index = self.DeclareAbstractState(AbstractValue.Make(EpisodeLog()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareAbstractOutputPort("request", lambda: AbstractValue.Make(None), self._calc_request,
                                       prerequisites_of_calc={self.all_state_ticket()})
        # The episode log (every decision so far, its risk; done and status), e.g. for a visualiser.
        self.DeclareAbstractOutputPort("log", lambda: AbstractValue.Make(EpisodeLog()), self._calc_log,
                                       prerequisites_of_calc={self.all_state_ticket()})

    def log(self, context) -> EpisodeLog:
        return context.get_abstract_state(self._index).get_value()

    def end_episode(self, context, status: str, reason: str = ""):
        """End the episode in ``context`` (this system's context) with ``status`` (and ``reason``), between
        simulator steps; no decision follows. An episode already over keeps its status: a different one raises
        RuntimeError (two verdicts on one episode), except that ``grasped`` (the final grasp lifted, this system's
        verdict) may be judged :data:`EMPTY_HAND` by the runner, which felt the lift."""
        log = self.log(context)
        if log.done and not (log.status == GRASPED and status == EMPTY_HAND):
            if log.status != status:
                raise RuntimeError(f"the episode already ended as {log.status!r}; cannot end it as {status!r}")
            return
        log = copy.deepcopy(log)
        log.done, log.status, log.reason = True, status, reason
        context.get_mutable_abstract_state(self._index).set_value(log)

    def _decide(self, log: EpisodeLog, belief, request_id: int):
        """Ask the procedure for request ``request_id`` and log it as the current request; or, if it chose a
        WRT in ``log.excluded``, end the episode instead (see the module docstring), issuing nothing."""
        executed = executed_actions(log.steps)
        start = time.perf_counter()
        decision = self._procedure.decide(belief, actions_taken=executed, exclude=log.excluded,
                                          held_at=log.held_at)
        selection_time_s = time.perf_counter() - start   # wall time the procedure took to choose (s)
        if decision.wrt.name in log.excluded:
            # Refused from this very belief before: issuing it again would be refused again, forever.
            log.done, log.status = True, UNREACHABLE
            log.reason = repeated_unreachable(log.steps, decision.wrt.name, decision.w_hat)
            return
        X_WO = poses.planar_pose_matrix(*decision.w_hat)
        log.request = ActionRequest(request_id=request_id, wrt=decision.wrt, X_WO=X_WO, lift=decision.final,
                                    in_place=decision.in_place)
        log.steps.append(EpisodeStep(step=request_id, wrt=decision.wrt.name, kind=decision.wrt.kind,
                                     final=decision.final, risk=decision.risk, in_place=bool(decision.in_place),
                                     map_pose=[float(v) for v in decision.w_hat], reason=decision.reason,
                                     selection_time_s=selection_time_s,
                                     grid_spacing=[float(v) for v in belief.grid.spacing],
                                     predicted_risk=decision.predicted_risk, search_value=decision.search_value))

    def _update(self, context, state):
        log = self.log(context)
        if log.done:
            return
        if log.request is None:
            log = copy.deepcopy(log)
            self._decide(log, self._belief_port.Eval(context), 0)
            state.get_mutable_abstract_state(self._index).set_value(log)
            return
        result = self._result_port.Eval(context)
        current = log.request.request_id
        if result is None or result.request_id != current:
            return
        log = copy.deepcopy(log)
        outcome = episode_outcome(log.request, result)
        if result.status == UNREACHABLE and not log.request.lift:
            # Nothing moved: skip this WRT for the current belief and choose again.
            log.steps[-1] = log.steps[-1].with_changes(outcome=UNREACHABLE, message=result.message)
            log.excluded = log.excluded | {log.request.wrt.name}
            log.held_at = None          # the executor let go before it found the WRT unreachable
            self._decide(log, self._belief_port.Eval(context), current + 1)
        elif outcome is not None:
            log.done, log.status = True, outcome
            if outcome != GRASPED:
                log.steps[-1] = log.steps[-1].with_changes(outcome=result.message)
        elif int(self._updated_port.Eval(context)[0]) == current:
            log.excluded = frozenset()
            log.held_at = held_grasp(log.request, result)
            self._decide(log, self._belief_port.Eval(context), current + 1)
        else:
            return  # the estimator has not folded this result in yet
        state.get_mutable_abstract_state(self._index).set_value(log)

    def _calc_request(self, context, output):
        output.set_value(self.log(context).request)

    def _calc_log(self, context, output):
        output.set_value(self.log(context))
