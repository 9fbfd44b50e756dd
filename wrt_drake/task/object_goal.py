"""The WRTs and goal region of an object, built from its object file."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.goal_map import DEFAULT_ROBOT
from wrt_drake.objects.spec import ObjectSpec
from wrt_drake.objects.success_map import SuccessMap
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
                                   description=f"goal grasp of the {spec.name}",
                                   finger_speed_rad_s=spec.finger_speed_on(robot))


def goal_grasp_region(spec: ObjectSpec) -> GoalRegion:
    """The goal set ``G`` of the object's goal grasp: the grasp errors that count as a goal grasp."""
    return _region(spec, spec.goal_grasp.tolerance)


#: The goal sets a scenario may choose (``decision.goal_set``): the measured success map where the object has
#: one (:func:`goal_success_map`), else the inscribed region; or always the inscribed ``offset_tolerance`` region.
GOAL_SETS = ("map", "inscribed")


def goal_offset_region(spec: ObjectSpec, goal_set: str = "map", robot: str = DEFAULT_ROBOT) -> GoalRegion:
    """``W_G`` as a region of grasp displacements: where the object may sit relative to the pose the goal WRT
    is instantiated at and still end in ``G`` and be held (the goal grasp's ``offset_tolerance``, calibrated by
    ``wrt-drake calibrate-goal``; ``G`` itself if it has none). The risk counts this region as success.

    With ``goal_set="map"`` (default) and an object with a measured success map for ``robot``
    (:func:`goal_success_map`; ``wrt-drake calibrate-goal --map --robot ROBOT``), the region carries it and the
    risk counts each displacement's measured probability of success instead
    (:mod:`wrt_drake.objects.success_map`); ``"inscribed"`` leaves it out."""
    if goal_set not in GOAL_SETS:
        raise ValueError(f"goal_set must be one of {', '.join(GOAL_SETS)}, got {goal_set!r}")
    region = _region(spec, spec.goal_grasp.offset_tolerance or spec.goal_grasp.tolerance)
    success_map = goal_success_map(spec, robot) if goal_set == "map" else None
    if success_map is not None:
        region = replace(region, success_map=success_map)
    return region


def goal_success_map(spec: ObjectSpec, robot: str = DEFAULT_ROBOT) -> SuccessMap | None:
    """The success map ``P_s`` the goal set of ``robot`` carries: the one measured on ``robot``
    (``goal_maps/NAME.npz`` on the floating hand, ``goal_maps/NAME.ROBOT.npz`` on another robot, see
    :mod:`wrt_drake.objects.goal_map`); None if the object has none at all.

    A robot without a map of its own borrows the floating hand's (:func:`borrowed_map_note` says so): it is
    measured, if with another goal WRT and a stiffer robot, so it is nearer the robot's ``P_s`` than the
    inscribed region, whose risk the floating hand's campaigns showed to be far too pessimistic (issue 16);
    and it is what every robot used before maps were per robot, so an object without a map of that robot
    runs as it did."""
    if robot == DEFAULT_ROBOT:
        return spec.success_map
    return spec.robot_success_maps.get(robot, spec.success_map)


def borrowed_map_note(spec: ObjectSpec, robot: str, goal_set: str = "map") -> str | None:
    """One line saying that the goal set of ``robot`` borrows the floating hand's success map (``goal_set`` is
    ``"map"``, ``robot`` has no map of its own and the floating hand has one), else None."""
    if goal_set != "map" or robot == DEFAULT_ROBOT or robot in spec.robot_success_maps or spec.success_map is None:
        return None
    return (f"{spec.name}: no success map measured on the {robot} (goal_maps/{spec.name}.{robot}.npz); its risk "
            f"reads the floating hand's (goal_maps/{spec.name}.npz). Measure it with: wrt-drake calibrate-goal "
            f"--object {spec.name} --robot {robot} --map")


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
