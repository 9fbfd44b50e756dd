"""Decision procedures (section III-C, V-A): what to do next given the belief.

* **open-loop**: execute the goal WRT once, at the MAP pose of the initial belief, and lift.
* **RRG-Goal**: execute the goal WRT at the MAP pose (as a probe, without lifting) until the risk
  ``rho(tau*(w_hat(b)), b)`` falls below ``delta``, then grasp with it and lift. At most ``max_actions``
  actions: the goal WRT is forced as the final grasp after ``max_actions - 1``.

* **RRG-Info** (depth D): choose among goal, information and re-orientation WRTs by lookahead search over
  canonical observations, until ``rho < delta``; **RRG-Info-Entropy** puts the entropy at the leaves.

**Lifting the grasp already held** (``lift_held_grasp``, off by default): the paper grasps with
``tau*(w_hat(b))`` at the end "if the hand is not already grasping at the new ``w_hat(b)``". After a goal
probe at ``w_p`` that closed every finger on the object, the hand *is* grasping with ``tau*(w_p)``, whose
risk under the updated belief is ``rho(tau*(w_p), b)``. With the option, the procedure lifts that grasp in
place when ``rho(tau*(w_p), b) < delta`` (or, at the action limit, when it is no riskier than the grasp at the
MAP pose), instead of letting go and grasping again at ``w_hat(b)``: no new approach, so no new bump.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wrt_drake.belief.grid import Belief
from wrt_drake.planning.risk import risk
from wrt_drake.task.goal import GoalRegion
from wrt_drake.task.wrt import REORIENT, WorldRelativeTrajectory

MAX_ACTIONS = 10
#: The most probable cells of the belief tried as the goal WRT's pose when the arm cannot execute it at the
#: MAP pose (:func:`executable_goal_pose`).
GOAL_POSE_CANDIDATES = 40
#: A rotationally symmetric object's MAP pose is also tried turned by multiples of this (rad).
SYMMETRIC_TURN_RAD = np.pi / 6

#: The decision procedures by name, in the order tables and figures list them (see the module docstring).
POLICIES = ("open-loop", "rrg-goal", "rrg-info", "rrg-info-entropy")
#: Those that search ahead, and so take a lookahead depth.
SEARCH_POLICIES = ("rrg-info", "rrg-info-entropy")


@dataclass(frozen=True)
class Decision:
    """One choice: execute ``wrt`` instantiated at ``w_hat``; ``final`` means grasp and lift (the episode
    ends after it). ``risk`` is the risk of the goal WRT at the MAP pose when the choice was made (for an
    ``in_place`` lift, the risk of the grasp held, at ``w_hat`` = the pose it was instantiated at)."""

    wrt: WorldRelativeTrajectory
    w_hat: np.ndarray
    final: bool
    risk: float
    reason: str
    in_place: bool = False
    #: A searching procedure's prediction of the risk after this action (:attr:`SearchResult.predicted_risk`)
    #: and its root value ``rho_D`` of the chosen WRT; None when no search chose it.
    predicted_risk: float | None = None
    search_value: float | None = None


def executable_goal_pose(belief: Belief, region: GoalRegion, goal_feasible, candidates: int = GOAL_POSE_CANDIDATES,
                         below: float | None = None) -> tuple[np.ndarray, float] | None:
    """Where to instantiate the goal WRT when the arm cannot execute it at the MAP pose ``w_hat(b)``: the pose
    ``w`` of least risk ``rho(tau*(w), b)`` at which ``goal_feasible(w)``, among the ``candidates`` most probable
    cells of the belief (their canonical poses) and, for a rotationally symmetric object (every turn about its
    axis is a goal, so ``rho(tau*(w_hat R_k), b) = rho(tau*(w_hat), b)``), the MAP pose turned by
    ``k SYMMETRIC_TURN_RAD``. Returns ``(w, rho(tau*(w), b))``, or None when the arm reaches none of them
    (with ``below``: none of those whose risk is below it).

    The risks are computed first and the feasibility (inverse kinematics along the whole WRT, the costly part)
    is asked in increasing order of risk, so the first feasible pose is the answer; with ``below``, poses of
    risk ``>= below`` are not asked about."""
    w_hat = belief.map_pose()
    flat = belief.p.ravel()
    count = min(candidates, int(np.count_nonzero(flat)))
    most = np.argsort(flat, kind="stable")[::-1][:count]
    tried = [np.asarray(belief.grid.pose(np.unravel_index(i, belief.p.shape)), dtype=float) for i in most]
    if region.symmetric:
        turns = int(round(2 * np.pi / SYMMETRIC_TURN_RAD))
        for k in range(1, turns):
            theta = (w_hat[2] + k * SYMMETRIC_TURN_RAD + np.pi) % (2 * np.pi) - np.pi
            tried.append(np.array([w_hat[0], w_hat[1], theta]))
    scored = sorted((risk(belief, region, w), k) for k, w in enumerate(tried))
    for rho, k in scored:
        if below is not None and rho >= below:
            break
        if goal_feasible(tried[k]):
            return tried[k], rho
    return None


def _pose_words(w) -> str:
    x, y, theta = (float(v) for v in w)
    return f"x={x:+.3f} m, y={y:+.3f} m, theta={np.degrees(theta):+.1f} deg"


def reachable_goal_decision(goal: WorldRelativeTrajectory, region: GoalRegion, belief: Belief, goal_feasible,
                            delta: float, forced: bool, found=None) -> Decision | None:
    """The final grasp when the goal WRT is out of reach at the MAP pose: at :func:`executable_goal_pose`
    (or ``found``, its answer already computed), if that pose's risk is below ``delta`` or the action limit
    has come (``forced``); else None (the procedure does something else: gathers information, or re-orients
    the object)."""
    if found is None:
        found = executable_goal_pose(belief, region, goal_feasible, below=None if forced else delta)
    if found is None:
        return None
    w, rho = found
    if not (rho < delta or forced):
        return None
    why = f"risk {rho:.3f} < {delta:.3f}" if rho < delta else f"action limit; risk {rho:.3f} there"
    return Decision(goal, w, final=True, risk=rho,
                    reason=f"the goal grasp is out of reach at the MAP pose; grasp at the reachable pose "
                           f"{_pose_words(w)} of the belief: {why}")


def terminal_decision(goal: WorldRelativeTrajectory, region: GoalRegion, belief: Belief, actions_taken: int,
                      delta: float, max_actions: int, held_at=None) -> tuple[Decision | None, float]:
    """The final grasp if the risk is below ``delta`` or the action limit is reached, else None; and the risk
    ``rho(tau*(w_hat(b)), b)``. ``held_at``: the pose ``w_p`` the goal WRT the hand now holds was
    instantiated at (None: the hand holds nothing); its grasp is lifted in place when
    ``rho(tau*(w_p), b) < delta``, or at the action limit when that is no more than the MAP grasp's risk."""
    rho = risk(belief, region)
    w_hat = belief.map_pose()
    forced = actions_taken >= max_actions - 1
    if held_at is not None:
        held_at = np.asarray(held_at, dtype=float)
        rho_held = risk(belief, region, held_at)
        if rho_held < delta or (forced and rho_held <= rho):
            why = (f"risk {rho_held:.3f} < {delta:.3f}" if rho_held < delta else
                   f"action limit after {actions_taken} actions; risk {rho_held:.3f} <= {rho:.3f} at the MAP pose")
            return Decision(goal, held_at, final=True, risk=rho_held, in_place=True,
                            reason=f"lift the grasp held: {why}"), rho
    if rho < delta:
        return Decision(goal, w_hat, final=True, risk=rho, reason=f"risk {rho:.3f} < {delta:.3f}"), rho
    if forced:
        return Decision(goal, w_hat, final=True, risk=rho,
                        reason=f"action limit: goal grasp forced after {actions_taken} actions"), rho
    return None, rho


class OpenLoop:
    """Execute the goal WRT once at the MAP pose and lift."""

    name = "open-loop"

    def __init__(self, goal: WorldRelativeTrajectory, region: GoalRegion, goal_feasible=None):
        self.goal, self.region = goal, region
        #: ``goal_feasible(w_hat) -> bool``: can the arm execute the goal WRT at ``w_hat``? None: always.
        self.goal_feasible = goal_feasible

    def decide(self, belief: Belief, actions_taken: int, exclude=frozenset(), held_at=None) -> Decision:
        """The goal grasp at the MAP pose; where the arm cannot execute it there, at the reachable pose of
        least risk (:func:`executable_goal_pose`)."""
        if self.goal_feasible is not None and not self.goal_feasible(belief.map_pose()):
            elsewhere = reachable_goal_decision(self.goal, self.region, belief, self.goal_feasible, 0.0, forced=True)
            if elsewhere is not None:
                return elsewhere
        return Decision(self.goal, belief.map_pose(), final=True, risk=risk(belief, self.region),
                        reason="open loop: one goal grasp")


class RrgGoal:
    """Repeat the goal WRT at the MAP pose until ``rho < delta``, then grasp (see the module docstring)."""

    name = "rrg-goal"

    def __init__(self, goal: WorldRelativeTrajectory, region: GoalRegion, delta: float,
                 max_actions: int = MAX_ACTIONS, lift_held_grasp: bool = False, goal_feasible=None):
        if not 0.0 < delta < 1.0:
            raise ValueError(f"the risk threshold must be in (0, 1), got {delta}")
        self.goal, self.region, self.delta, self.max_actions = goal, region, delta, max_actions
        self.lift_held_grasp = lift_held_grasp
        #: ``goal_feasible(w_hat) -> bool``: can the arm execute the goal WRT at ``w_hat``? None: always.
        self.goal_feasible = goal_feasible

    def decide(self, belief: Belief, actions_taken: int, exclude=frozenset(), held_at=None) -> Decision:
        """``held_at``: see :func:`terminal_decision` (used with ``lift_held_grasp``). Where the arm cannot
        execute the goal WRT at the MAP pose, the grasp and the probes go to the reachable pose of least risk
        (:func:`executable_goal_pose`)."""
        final, rho = terminal_decision(self.goal, self.region, belief, actions_taken, self.delta, self.max_actions,
                                       held_at if self.lift_held_grasp else None)
        w_hat = belief.map_pose()
        if self.goal_feasible is not None and not (final is not None and final.in_place) \
                and not self.goal_feasible(w_hat):
            found = executable_goal_pose(belief, self.region, self.goal_feasible)
            if found is not None:
                w, rho_w = found
                grasp = reachable_goal_decision(self.goal, self.region, belief, self.goal_feasible, self.delta,
                                                actions_taken >= self.max_actions - 1, found=found)
                if grasp is not None:
                    return grasp
                return Decision(self.goal, w, final=False, risk=rho_w,
                                reason=f"the goal grasp is out of reach at the MAP pose; probe at the reachable "
                                       f"pose {_pose_words(w)}: risk {rho_w:.3f} >= {self.delta:.3f}")
        if final is not None:
            return final
        return Decision(self.goal, w_hat, final=False, risk=rho,
                        reason=f"risk {rho:.3f} >= {self.delta:.3f}")


class RrgInfo:
    """RRG-Info: choose among the goal, information and re-orientation WRTs by depth-``depth`` lookahead
    search (:class:`~wrt_drake.planning.search.LookaheadSearch`) until ``rho < delta``, then grasp.
    ``leaf="entropy"`` is RRG-Info-Entropy (the belief's entropy at the leaves instead of the risk).

    ``search`` is a prepared search over the WRT set (see :func:`prepare_search`); index 0 is the goal WRT.
    With an adaptive grid, ``refined_search`` is the same WRT set prepared for the refined lattice: each
    decision searches with the one whose lattice the belief is on.
    """

    def __init__(self, search, delta: float, depth: int = 2, max_actions: int = MAX_ACTIONS, refined_search=None,
                 lift_held_grasp: bool = False, wrt_feasible=None):
        if not 0.0 < delta < 1.0:
            raise ValueError(f"the risk threshold must be in (0, 1), got {delta}")
        if depth < 1:
            raise ValueError(f"the search depth must be at least 1, got {depth}")
        self.search, self.delta, self.depth, self.max_actions = search, delta, depth, max_actions
        self.lift_held_grasp = lift_held_grasp
        #: ``wrt_feasible(wrt, w_hat) -> bool``: can the arm execute ``wrt`` at ``w_hat``? None: always (the
        #: floating hand). The search only chooses among the WRTs the arm can execute at the MAP pose.
        self.wrt_feasible = wrt_feasible
        self.searches = [search] + ([refined_search] if refined_search is not None else [])
        self.name = "rrg-info-entropy" if search.leaf == "entropy" else "rrg-info"
        self.goal = search.actions[0].wrt

    def search_for(self, grid):
        """The prepared search whose lattice ``grid`` has (see :meth:`LookaheadSearch.on_lattice`)."""
        for search in self.searches:
            if search.on_lattice(grid):
                return search
        raise ValueError(f"no search was prepared for the belief's grid (cells {grid.spacing}, shape {grid.shape}); "
                         f"prepared: {[tuple(s.grid.spacing) for s in self.searches]}")

    def decide(self, belief: Belief, actions_taken: int, exclude=frozenset(), held_at=None) -> Decision:
        """``exclude``: names of WRTs the arm could not execute from this belief's MAP pose (skipped; with
        ``wrt_feasible``, those it cannot execute there are skipped before trying them);
        ``held_at``: see :func:`terminal_decision` (used with ``lift_held_grasp``)."""
        final, rho = terminal_decision(self.goal, self.search.region, belief, actions_taken, self.delta,
                                       self.max_actions, held_at if self.lift_held_grasp else None)
        w_hat = belief.map_pose()
        feasible = self.search.feasible is None or self.search.feasible(w_hat)
        forced = actions_taken >= self.max_actions - 1
        if final is not None and (final.in_place or feasible):
            return final
        if not feasible:
            # The arm cannot execute the goal grasp at the MAP pose: grasp at a reachable pose of the belief if
            # that is safe enough, or at the action limit; else gather information or re-orient.
            elsewhere = reachable_goal_decision(self.goal, self.search.region, belief, self.search.feasible,
                                                self.delta, forced)
            if elsewhere is not None:
                return elsewhere
            if forced:
                return final
        if final is not None:  # confident, but the arm cannot execute the goal grasp here: re-orient first
            rho = final.risk
        search = self.search_for(belief.grid)
        # Re-orientation is for a goal grasp the arm cannot execute (the paper's second case): where it can,
        # turning the object only moves it (the search valued repeated turns like touches, and the drill was
        # turned past the belief's range).
        allowed = [j for j, a in enumerate(search.actions) if a.wrt.name not in exclude
                   and not (feasible and a.wrt.kind == REORIENT)
                   and (self.wrt_feasible is None or (feasible if j == 0 else self.wrt_feasible(a.wrt, w_hat)))]
        if not allowed:
            if not feasible:
                elsewhere = reachable_goal_decision(self.goal, self.search.region, belief, self.search.feasible,
                                                    self.delta, forced=True)
                if elsewhere is not None:
                    return elsewhere
            return Decision(self.goal, w_hat, final=True, risk=rho, reason="no executable WRT left: goal grasp")
        result = search.search(belief.p, self.depth, grid=belief.grid, allowed=allowed)
        wrt = search.actions[result.choice].wrt
        values = ", ".join(f"{a.wrt.name} {v:.3f}" for a, v in zip(search.actions, result.values))
        why = f"risk {rho:.3f} >= {self.delta:.3f}" if feasible else "the goal grasp is out of reach at the MAP pose"
        ties = "".join(f"; tied, depth-{d} values: " + ", ".join(f"{search.actions[j].wrt.name} {v:.4f}"
                                                                for j, v in by.items())
                       for d, by in result.tiebreak)
        return Decision(wrt, w_hat, final=False, risk=rho,
                        reason=f"{why}; depth-{self.depth} values: {values}{ties}",
                        predicted_risk=result.predicted_risk, search_value=float(result.value))


def prepare_search(wrts, sdf, grid, sigma, region, leaf: str = "risk", feasible=None, com_O=None, model=None):
    """Nominal observations (cached) and their reduction for every WRT, over the belief grid's offsets;
    pruning uses the diffuse prior ``sigma``, ``sigma / 5`` and ``sigma / 25``. ``feasible`` and ``com_O``
    let the search plan re-orientations (see :class:`~wrt_drake.planning.search.LookaheadSearch`).

    ``model``: the :class:`~wrt_drake.belief.estimator.StateEstimator` whose observation noise and transition
    the search's simulated updates use (:mod:`wrt_drake.planning.search_model`; its centre of mass is then the
    default ``com_O``); None: the paper's noise-free clusters."""
    from wrt_drake.belief.grid import Belief as _Belief
    from wrt_drake.belief.grid import PoseGrid
    from wrt_drake.planning.nominal import nominal_observations
    from wrt_drake.planning.reduction import reduce_observations
    from wrt_drake.planning.search import LookaheadSearch, SearchAction
    from wrt_drake.planning.search_model import NominalFeatures, SearchModel

    centred = PoseGrid(center=(0.0, 0.0, 0.0), half_extent=grid.half_extent, shape=grid.shape)
    offsets = centred.poses().reshape(-1, 3)
    sigma = np.asarray(sigma, dtype=float)
    references = [_Belief.gaussian(centred, sigma * f).p for f in (1.0, 0.2, 0.04)]
    actions = []
    for w in wrts:
        nominal = nominal_observations(w, sdf, offsets)
        actions.append(SearchAction(w, reduce_observations(nominal, references),
                                    features=None if model is None else NominalFeatures.of(nominal)))
    search_model = None if model is None else SearchModel.of_estimator(model, wrts)
    if model is not None and com_O is None:
        com_O = model.com_O
    return LookaheadSearch(grid, actions, region, leaf=leaf, feasible=feasible, com_O=com_O, model=search_model)
