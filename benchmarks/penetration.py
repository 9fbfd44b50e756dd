"""Micro-benchmark of the geometry layer: SDF grid builds and max_penetration on the paper's pose grids.

Swept path: the can's goal WRT at the nominal pose (hand 0.2 m above the stand-off, down to it, then the
0.1 m side approach), whole hand open, swept_points(max_step=3 mm). Grids: 31 x 31 x 25 over
+-0.15 m, +-0.15 m, +-90 deg and over +-0.03 m, +-0.03 m, +-9 deg. Prints the median and minimum of
``--repeats`` calls after JIT warm-up, without and with ``cap``.

    python benchmarks/penetration.py [--object can] [--repeats 7] [--cap 0.01] [--builds]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import numpy as np

from wrt_drake.geometry.hand_points import swept_points
from wrt_drake.geometry.penetration import candidate_points, max_penetration
from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import list_objects, load_object


def timed(fn, repeats):
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times), 1e3 * min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object", default="can")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cap", type=float, default=0.01)
    parser.add_argument("--builds", action="store_true", help="also time SDF builds (fresh cache) per object")
    args = parser.parse_args()
    if args.builds:
        import os

        os.environ["WRT_DRAKE_CACHE"] = tempfile.mkdtemp(prefix="wrt_sdf_bench_")
        for name in list_objects():
            geom = object_geometry(load_object(name))
            start = time.perf_counter()
            grid = signed_distance_grid(geom)
            build = time.perf_counter() - start
            start = time.perf_counter()
            signed_distance_grid(geom)
            load = time.perf_counter() - start
            print(f"sdf {name:14s} {str(grid.shape):18s} build {build:5.1f} s  load {1e3 * load:5.1f} ms")
    geom = object_geometry(load_object(args.object))
    sdf = signed_distance_grid(geom)
    goal = geom.spec.goal_grasp
    X_stand = goal.X_OH_start()
    X_above = X_stand.copy()
    X_above[2, 3] += 0.2
    start = time.perf_counter()
    points = swept_points(np.stack([X_above, X_stand, goal.X_OH()]), np.zeros((3, 8)))
    print(f"swept_points: {len(points)} points in {1e3 * (time.perf_counter() - start):.0f} ms")
    for half in ((0.15, 0.15, np.pi / 2), (0.03, 0.03, np.radians(9.0))):
        xs, ys = np.linspace(-half[0], half[0], 31), np.linspace(-half[1], half[1], 31)
        thetas = np.linspace(-half[2], half[2], 25)
        n = len(candidate_points(points, xs, ys, sdf))
        start = time.perf_counter()
        max_penetration(points, xs, ys, thetas, sdf)
        first = time.perf_counter() - start
        full = timed(lambda: max_penetration(points, xs, ys, thetas, sdf), args.repeats)
        capped = timed(lambda: max_penetration(points, xs, ys, thetas, sdf, cap=args.cap), args.repeats)
        print(f"grid +-{half[0]:.2f} m +-{np.degrees(half[2]):.0f} deg: {n} candidate points; first call "
              f"{first:.2f} s; median/min {full[0]:.1f}/{full[1]:.1f} ms, cap {args.cap} m "
              f"{capped[0]:.1f}/{capped[1]:.1f} ms")


if __name__ == "__main__":
    main()
