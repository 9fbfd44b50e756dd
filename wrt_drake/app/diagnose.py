"""``wrt-drake diagnose``: does the object's WRT set satisfy the termination condition of section III-D?"""

from __future__ import annotations

import json

import numpy as np

from wrt_drake.belief.grid import PoseGrid
from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.planning.diagnostic import diagnose
from wrt_drake.planning.nominal import nominal_observations
from wrt_drake.scenario import UNCERTAINTY_LEVELS
from wrt_drake.task.object_goal import goal_offset_region
from wrt_drake.task.wrt_library import wrt_set


def main(args) -> int:
    spec = load_object(args.object_file or args.object)
    geometry = object_geometry(spec)
    wrts = wrt_set(spec, geometry)
    if args.goal_only:
        wrts = wrts[:1]
    sx, sy, st = UNCERTAINTY_LEVELS[args.uncertainty]
    grid = PoseGrid.around((0.0, 0.0, 0.0), (sx, sy, np.deg2rad(st)), shape=tuple(args.shape))
    sdf = signed_distance_grid(geometry)
    nominal = [(w.name, nominal_observations(w, sdf, grid.poses().reshape(-1, 3))) for w in wrts]
    report = diagnose(nominal, grid, goal_offset_region(spec))
    if args.json:
        print(json.dumps({"object": spec.name, "wrts": [w.name for w in wrts], "holds": report.holds,
                          "non_goal_poses": len(report.non_goal),
                          "unresolved": [[float(v) for v in w] for w in report.unresolved]}, indent=2))
    else:
        print(f"{spec.name}: WRTs {', '.join(w.name for w in wrts)}; grid {grid.shape} over the {args.uncertainty}-"
              f"uncertainty range")
        print(report.summary())
    return 0 if report.holds else 1
