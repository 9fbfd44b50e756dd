"""``wrt-drake calibrate-goal``: the goal set ``W_G`` as a region of grasp displacements, checked in physics.

Starting from ``--grow`` times the goal region's tolerance box, each end of each axis is found, then the
largest of a box, an ellipsoid and a diamond through those ends whose check points all succeed (the goal
WRT, with the object displaced there, ends with a grasp inside the tolerance that holds when lifted), or a
shrunk diamond (:mod:`wrt_drake.task.goal_calibration`). The result is the goal grasp's ``offset_tolerance``
(what the risk counts as success): half-widths about a centre, and a shape.

The oracle runs the goal WRT in simulation, instantiated at the nominal pose ``w_hat`` while the object sits
at ``w`` with ``X_WO(w) = X_WO(w_hat) X_err^-1``: the hand then meets the object displaced by exactly
``X_err = (ex, ey, etheta)`` from the goal grasp (:mod:`wrt_drake.task.goal_calibration`).
"""

from __future__ import annotations

import json
import sys

import numpy as np

from wrt_drake import poses
from wrt_drake.app.common import load_cli_scenario
from wrt_drake.scenario import PlanarPose
from wrt_drake.systems.station_runner import execute_wrt
from wrt_drake.systems.station import load_scenario_object
from wrt_drake.task.goal_calibration import calibrate_tolerance


def grasp_oracle(scenario):
    """``succeeds(e)``: the goal WRT at the nominal pose, the object displaced so the grasp error is ``e``."""
    X_WO_hat = poses.planar_pose_matrix(*scenario.nominal_pose.as_vector())

    def succeeds(e) -> bool:
        X_WO_true = X_WO_hat @ poses.invert(poses.planar_pose_matrix(*e))
        true_pose = PlanarPose.from_vector(poses.planar_pose_from_matrix(X_WO_true))
        return execute_wrt(scenario.with_changes(true_pose=true_pose)).success

    return succeeds


def main(args) -> int:
    scenario = load_cli_scenario(args.scenario)
    changes = {key: value for key, value in (("object", args.object), ("object_file", args.object_file),
                                             ("robot", args.robot)) if value is not None}
    if args.object is not None:
        changes["object_file"] = None
    if args.object_file is not None:
        changes["object"] = None
    scenario = scenario.with_changes(**changes)
    spec = load_scenario_object(scenario)
    tolerance = spec.goal_grasp.tolerance  # start from G grown: a guarded approach forgives more along it
    half_widths = (tolerance.x_m, tolerance.y_m, np.deg2rad(tolerance.theta_deg))
    say = None if args.json else (lambda message: print(f"  {spec.name}: {message}", file=sys.stderr, flush=True))
    result = calibrate_tolerance(half_widths, grasp_oracle(scenario), symmetric=spec.rotational_symmetry,
                                 shrink=args.shrink, max_rounds=args.max_rounds, progress=say, grow=args.grow)

    def as_units(box):
        return {"x_m": round(float(box[0]), 4), "y_m": round(float(box[1]), 4),
                "theta_deg": round(float(np.rad2deg(box[2])), 1)}

    report = {"object": spec.name, "robot": scenario.robot, "original": as_units(result.original),
              "calibrated": as_units(result.calibrated), "center": as_units(result.center), "shape": result.shape,
              "lower": as_units(result.lower), "upper": as_units(result.upper), "holds": result.holds,
              "simulations": len(result.trials), "failed_displacements": [as_units(e) for e in result.failures]}
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        c, m = report["calibrated"], report["center"]
        verdict = "every check point succeeds" if result.holds else "SOME CHECK POINTS STILL FAIL"
        print(f"{spec.name} ({scenario.robot}): offset_tolerance: {{x_m: {c['x_m']}, y_m: {c['y_m']}, "
              f"theta_deg: {c['theta_deg']}, center: {{x_m: {m['x_m']}, y_m: {m['y_m']}, "
              f"theta_deg: {m['theta_deg']}}}, shape: {result.shape}}}  ({verdict}; {len(result.trials)} simulations)")
    return 0 if result.holds else 1
