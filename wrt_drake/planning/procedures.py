"""Decision procedures (section III-C, V-A): what to do next given the belief.

* **open-loop**: execute the goal WRT once, at the MAP pose of the initial belief, and lift.
* **RRG-Goal**: execute the goal WRT at the MAP pose (as a probe, without lifting) until the risk
  ``rho(tau*(w_hat(b)), b)`` falls below ``delta``, then grasp with it and lift. At most ``max_actions``
  actions: the goal WRT is forced as the final grasp after ``max_actions - 1``.

The lookahead procedures (RRG-Info with depth D, RRG-Info-Entropy) choose among several WRTs by searching
over canonical observations; they build on the same :class:`Decision` interface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wrt_drake.belief.grid import Belief
from wrt_drake.planning.risk import risk
from wrt_drake.task.goal import GoalRegion
from wrt_drake.task.wrt import WorldRelativeTrajectory

MAX_ACTIONS = 10


@dataclass(frozen=True)
class Decision:
    """One choice: execute ``wrt`` instantiated at ``w_hat``; ``final`` means grasp and lift (the episode
    ends after it). ``risk`` is the risk of the goal WRT at the MAP pose when the choice was made."""

    wrt: WorldRelativeTrajectory
    w_hat: np.ndarray
    final: bool
    risk: float
    reason: str


class OpenLoop:
    """Execute the goal WRT once at the MAP pose and lift."""

    name = "open-loop"

    def __init__(self, goal: WorldRelativeTrajectory, region: GoalRegion):
        self.goal, self.region = goal, region

    def decide(self, belief: Belief, actions_taken: int) -> Decision:
        return Decision(self.goal, belief.map_pose(), final=True, risk=risk(belief, self.region),
                        reason="open loop: one goal grasp")


class RrgGoal:
    """Repeat the goal WRT at the MAP pose until ``rho < delta``, then grasp (see the module docstring)."""

    name = "rrg-goal"

    def __init__(self, goal: WorldRelativeTrajectory, region: GoalRegion, delta: float,
                 max_actions: int = MAX_ACTIONS):
        if not 0.0 < delta < 1.0:
            raise ValueError(f"the risk threshold must be in (0, 1), got {delta}")
        self.goal, self.region, self.delta, self.max_actions = goal, region, delta, max_actions

    def decide(self, belief: Belief, actions_taken: int) -> Decision:
        rho = risk(belief, self.region)
        w_hat = belief.map_pose()
        if rho < self.delta:
            return Decision(self.goal, w_hat, final=True, risk=rho, reason=f"risk {rho:.3f} < {self.delta:.3f}")
        if actions_taken >= self.max_actions - 1:
            return Decision(self.goal, w_hat, final=True, risk=rho,
                            reason=f"action limit: goal grasp forced after {actions_taken} actions")
        return Decision(self.goal, w_hat, final=False, risk=rho, reason=f"risk {rho:.3f} >= {self.delta:.3f}")
