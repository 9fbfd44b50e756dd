"""The WRTs and goal region of an object, built from its object file."""

from __future__ import annotations

import numpy as np

from wrt_drake.objects.spec import ObjectSpec
from wrt_drake.task.goal import GoalRegion
from wrt_drake.task.wrt import GOAL, WorldRelativeTrajectory


def goal_wrt(spec: ObjectSpec) -> WorldRelativeTrajectory:
    """``tau*``: from the stand-off pose straight along the approach direction to the goal grasp."""
    grasp = spec.goal_grasp
    return WorldRelativeTrajectory(name="goal", kind=GOAL, X_OH=np.stack([grasp.X_OH_start(), grasp.X_OH()]),
                                   spread=np.deg2rad(grasp.spread_deg),
                                   description=f"goal grasp of the {spec.name}")


def goal_region(spec: ObjectSpec) -> GoalRegion:
    """The goal set ``G`` of the object's goal grasp."""
    tolerance = spec.goal_grasp.tolerance
    return GoalRegion(X_OH=spec.goal_grasp.X_OH(), x=tolerance.x_m, y=tolerance.y_m,
                      theta=np.deg2rad(tolerance.theta_deg), symmetric=spec.rotational_symmetry)
