"""Action selection time: the power drill's first action at high uncertainty, depths 1, 2 and 3.

The drill's five WRTs (the paper's Fig. 3 set: goal, two information WRTs with the funnel relation, a
third information WRT and a re-orientation), the paper's 31 x 31 x 25 grid at the
high-uncertainty prior (5 cm, 5 cm, 30 deg), observation reduction on. The nominal observations are
computed once and cached on disk (their one-off cost is printed separately); the figure is the search.
The paper reports 3 s at depth 1, ten times that at depth 2 and sixty times at depth 3 (unoptimised
Python); the targets here are 0.1 s, 1 s and 5 s. ``--model`` chooses the search's model of an update: the
estimator's (default, :mod:`wrt_drake.planning.search_model`) or the paper's noise-free clusters.

    python benchmarks/action_selection.py [--repeats 5] [--model estimator|noise_free]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

from wrt_drake.belief.estimator import StateEstimator
from wrt_drake.belief.grid import HIGH_UNCERTAINTY, initial_belief
from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.planning.procedures import prepare_search
from wrt_drake.task.object_goal import goal_grasp_region
from wrt_drake.task.wrt_library import wrt_set

PAPER_S = {1: 3.0, 2: 30.0, 3: 180.0}
TARGET_S = {1: 0.1, 2: 1.0, 3: 5.0}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--model", choices=("estimator", "noise_free"), default="estimator")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    spec = load_object("power_drill")
    geometry = object_geometry(spec)
    wrts = wrt_set(spec, geometry)   # the Fig. 3 set: goal, two funnel information WRTs, two more
    prior = initial_belief((0.0, 0.0, 0.0), HIGH_UNCERTAINTY)
    start = time.perf_counter()
    estimator = StateEstimator.for_object(geometry)
    search = prepare_search(wrts, signed_distance_grid(geometry), prior.grid, np.array(HIGH_UNCERTAINTY),
                            goal_grasp_region(spec), model=estimator if args.model == "estimator" else None)
    search.search(prior.p, 1)     # numba's first call compiles (cached on disk afterwards)
    print(f"{len(wrts)} WRTs: {', '.join(w.name for w in wrts)}; nominal observations and reduction "
          f"{time.perf_counter() - start:.1f} s (cached after the first run); clusters per WRT: "
          f"{[a.observations.num_clusters for a in search.actions]}")
    print(f"search model: {args.model}")
    print(f"{'depth':>5} {'median s':>9} {'paper s':>8} {'ratio':>7} {'target s':>9} {'nodes':>7}  choice")
    for depth in (1, 2, 3):
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            result = search.search(prior.p, depth)
            times.append(time.perf_counter() - t0)
        median = statistics.median(times)
        print(f"{depth:>5} {median:>9.3f} {PAPER_S[depth]:>8.0f} {PAPER_S[depth] / median:>6.0f}x "
              f"{TARGET_S[depth]:>9.1f} {result.nodes:>7}  {wrts[result.choice].name} (rho_{depth} = {result.value:.3f})")


if __name__ == "__main__":
    main()
