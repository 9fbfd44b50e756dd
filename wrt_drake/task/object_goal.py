"""The WRTs and goal region of an object, built from its object file."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import ObjectSpec
from wrt_drake.task.goal import GoalRegion
from wrt_drake.task.wrt import GOAL, WorldRelativeTrajectory


def goal_wrt(spec: ObjectSpec, robot: str = "floating") -> WorldRelativeTrajectory:
    """``tau*`` on ``robot``: from the stand-off pose straight along the approach direction to the goal grasp
    (on the WAM backed off by the grasp's ``wam_backoff_m``, :meth:`~wrt_drake.objects.spec.GoalGrasp.X_OH`,
    and approached along its ``wam_approach`` when given, :meth:`~wrt_drake.objects.spec.GoalGrasp.approach_on`,
    from ``rise_m`` straight above the approach's start: ``[X_start + rise_m z_O, X_start, X_grasp]``)."""
    grasp = spec.goal_grasp
    waypoints = [grasp.X_OH_start(robot), grasp.X_OH(robot)]
    rise_m = getattr(grasp.approach_on(robot), "rise_m", 0.0)
    if rise_m > 0.0:                    # the WAM's approach entered from straight above its start
        above = waypoints[0].copy()
        above[2, 3] += rise_m
        waypoints.insert(0, above)
    return WorldRelativeTrajectory(name="goal", kind=GOAL, X_OH=np.stack(waypoints),
                                   spread=np.deg2rad(grasp.spread_deg),
                                   description=f"goal grasp of the {spec.name}")


def goal_grasp_region(spec: ObjectSpec) -> GoalRegion:
    """The goal set ``G`` of the object's goal grasp: the grasp errors that count as a goal grasp."""
    return _region(spec, spec.goal_grasp.tolerance)


#: The goal sets a scenario may choose (``decision.goal_set``): the measured success map where the object has
#: one, else the inscribed region; or always the inscribed ``offset_tolerance`` region.
GOAL_SETS = ("map", "inscribed")


def goal_offset_region(spec: ObjectSpec, goal_set: str = "map") -> GoalRegion:
    """``W_G`` as a region of grasp displacements: where the object may sit relative to the pose the goal WRT
    is instantiated at and still end in ``G`` and be held (the goal grasp's ``offset_tolerance``, calibrated by
    ``wrt-drake calibrate-goal``; ``G`` itself if it has none). The risk counts this region as success.

    With ``goal_set="map"`` (default) and an object with a measured success map (``spec.success_map``,
    ``wrt-drake calibrate-goal --map``), the region carries it and the risk counts each displacement's
    measured probability of success instead (:mod:`wrt_drake.objects.success_map`); ``"inscribed"`` leaves it out."""
    if goal_set not in GOAL_SETS:
        raise ValueError(f"goal_set must be one of {', '.join(GOAL_SETS)}, got {goal_set!r}")
    region = _region(spec, spec.goal_grasp.offset_tolerance or spec.goal_grasp.tolerance)
    if goal_set == "map" and spec.success_map is not None:
        region = replace(region, success_map=spec.success_map)
    return region


def _region(spec: ObjectSpec, tolerance) -> GoalRegion:
    center = getattr(tolerance, "center", None)
    center = (0.0, 0.0, 0.0) if center is None else (center.x_m, center.y_m, float(np.deg2rad(center.theta_deg)))
    axis = (0.0, 0.0)
    if spec.symmetry_order > 1:
        axis = tuple(float(v) for v in object_geometry(spec).symmetry_axis_xy)
    return GoalRegion(X_OH=spec.goal_grasp.X_OH(), x=tolerance.x_m, y=tolerance.y_m,
                      theta=np.deg2rad(tolerance.theta_deg), symmetric=spec.rotational_symmetry, center=center,
                      shape=getattr(tolerance, "shape", "box"), symmetry_order=spec.symmetry_order,
                      symmetry_axis_xy=axis)
