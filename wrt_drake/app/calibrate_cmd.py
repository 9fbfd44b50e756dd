"""``wrt-drake calibrate-goal``: the goal set ``W_G`` as a region of grasp displacements, checked in physics.

Starting from ``--grow`` times the goal region's tolerance box, each end of each axis is found, then the
largest of a box, an ellipsoid and a diamond through those ends whose check points all succeed (the goal
WRT, with the object displaced there, ends with a grasp inside the tolerance that holds when lifted), or a
shrunk diamond (:mod:`wrt_drake.task.goal_calibration`). The result is the goal grasp's ``offset_tolerance``
(what the risk counts as success): half-widths about a centre, and a shape.

The oracle runs the goal WRT in simulation, instantiated at the nominal pose ``w_hat`` while the object sits
at ``w`` with ``X_WO(w) = X_WO(w_hat) X_err^-1``: the hand then meets the object displaced by exactly
``X_err = (ex, ey, etheta)`` from the goal grasp (:mod:`wrt_drake.task.goal_calibration`).

With ``--map`` it measures the object's success map ``P_s`` instead (:mod:`wrt_drake.objects.success_map`): the
oracle at every point of a lattice of ``--points`` per axis over the inscribed set's centre ``+- 3`` times its
half-widths (or ``--extent``), smoothed into probabilities, written atomically to the robot's map file beside
the object file's folder, ``goal_maps/NAME.npz`` on the floating hand and ``goal_maps/NAME.ROBOT.npz`` on another
robot (``NAME.wam.npz``; or ``--out``), where the object's definition picks it up for that robot
(:mod:`wrt_drake.objects.goal_map`); its info records the robot. The outcomes measured so far are kept in
``FILE.partial.json`` beside the map, so an interrupted run resumes where it stopped (on the same object, robot
and lattice).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from wrt_drake import poses
from wrt_drake.app.common import load_cli_scenario
from wrt_drake.scenario import PlanarPose
from wrt_drake.systems.station_runner import execute_wrt
from wrt_drake.systems.station import load_scenario_object
from wrt_drake.cache import atomic_write_text
from wrt_drake.objects.goal_map import goal_map_path, save_goal_map
from wrt_drake.task.goal_calibration import MAP_SCALE, calibrate_tolerance, map_lattice, measure_outcomes
from wrt_drake.task.object_goal import goal_offset_region
from wrt_drake.objects.success_map import SELF_WEIGHT, success_map_from_outcomes

#: New outcomes between two saves of the partial file of ``--map``.
CHECKPOINT_EVERY = 20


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
    map_options = [flag for flag, value in (("--points", args.points), ("--extent", args.extent), ("--out", args.out))
                   if value is not None]
    if not args.map and map_options:
        print(f"wrt-drake calibrate-goal: error: {', '.join(map_options)} only with --map", file=sys.stderr)
        return 2
    if args.out is not None and not args.out.endswith(".npz"):
        print(f"wrt-drake calibrate-goal: error: --out {args.out}: a success map file must end in .npz",
              file=sys.stderr)
        return 2
    spec = load_scenario_object(scenario)
    if args.map:
        return measure_map(args, scenario, spec)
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


def measure_map(args, scenario, spec) -> int:
    """``--map``: measure the success map on the lattice and write it (see the module docstring)."""
    inscribed = goal_offset_region(spec, "inscribed")
    extent = None
    if args.extent is not None:
        extent = (args.extent[0], args.extent[1], float(np.deg2rad(args.extent[2])))
    axes = map_lattice(inscribed.center, (inscribed.x, inscribed.y, inscribed.theta), spec.rotational_symmetry,
                       args.points or 11, extent=extent)
    out = Path(args.out) if args.out is not None else goal_map_path(spec.source, spec.name, scenario.robot)
    partial = out.with_name(out.name + ".partial.json")
    header = {"object": spec.name, "robot": scenario.robot, "axes": [np.round(a, 9).tolist() for a in axes]}
    known = _resumed(partial, header)
    total = int(np.prod([len(a) for a in axes]))
    from tqdm import tqdm
    bar = tqdm(total=total, initial=len(known), unit="grasp", desc=f"{spec.name} map", file=sys.stderr,
               disable=args.json or None)
    fresh = 0

    def save_partial():
        atomic_write_text(partial, json.dumps({**header, "outcomes": {str(k): v for k, v in known.items()}}))

    def on_outcome(flat, outcome):
        nonlocal fresh
        known[flat] = outcome
        fresh += 1
        bar.update(1)
        if fresh % CHECKPOINT_EVERY == 0:
            save_partial()

    try:
        outcomes = measure_outcomes(axes, grasp_oracle(scenario), known=known, on_outcome=on_outcome)
    except BaseException:
        if fresh:
            save_partial()
        raise
    finally:
        bar.close()
    info = {"object": spec.name, "robot": scenario.robot, "points": [len(a) for a in axes],
            "extent": "given" if extent is not None else f"inscribed centre +- {MAP_SCALE:g} half-widths",
            "smoothing": f"neighbour average ({SELF_WEIGHT:g} s_i + sum of face neighbours) / ({SELF_WEIGHT:g} + their count)"}
    success_map = success_map_from_outcomes(axes, outcomes, info)
    save_goal_map(out, success_map)
    if partial.exists():
        partial.unlink()
    border = _border(outcomes)
    report = {"object": spec.name, "robot": scenario.robot, "file": str(out), "points": info["points"],
              "lower": [round(float(v), 5) for v in success_map.lower],
              "upper": [round(float(v), 5) for v in success_map.upper],
              "succeeded": int(outcomes.sum()), "simulations": total, "border_succeeded": int(outcomes[border].sum()),
              "inscribed_mean_success": _inscribed_mean(axes, outcomes, inscribed)}
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"{spec.name} ({scenario.robot}): success map of {'x'.join(map(str, info['points']))} points written "
              f"to {out}: {report['succeeded']} of {total} displacements succeed "
              f"({report['border_succeeded']} on the lattice's border, beyond which the map says 0)")
    return 0


def _resumed(partial: Path, header: dict) -> dict:
    """The outcomes of a partial file written for the same object, robot and lattice (else none)."""
    if not partial.is_file():
        return {}
    try:
        data = json.loads(partial.read_text())
    except (OSError, json.JSONDecodeError):
        return {}
    if {key: data.get(key) for key in header} != header:
        print(f"  {partial.name}: for another object, robot or lattice; starting afresh", file=sys.stderr)
        return {}
    return {int(k): int(v) for k, v in data.get("outcomes", {}).items()}


def _border(outcomes: np.ndarray) -> np.ndarray:
    """The mask of the lattice points on its box's faces (x and y faces; theta too when it has points)."""
    border = np.zeros(outcomes.shape, dtype=bool)
    for axis, n in enumerate(outcomes.shape):
        if n > 1:
            index = [slice(None)] * 3
            index[axis] = [0, n - 1]
            border[tuple(index)] = True
    return border


def _inscribed_mean(axes, outcomes: np.ndarray, region) -> float | None:
    """The fraction of the lattice points inside the inscribed region that succeeded (None if none lie in it)."""
    from wrt_drake.task.goal import inside_shape
    grids = np.meshgrid(*axes, indexing="ij")
    half = (region.x, region.y, region.theta)
    dims = 2 if region.symmetric else 3
    u = np.stack([np.abs(grids[k] - region.center[k]) / half[k] for k in range(dims)], axis=-1)
    inside = inside_shape(u, region.exponent)
    return round(float(outcomes[inside].mean()), 3) if inside.any() else None
