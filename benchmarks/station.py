"""Wall time of one WRT execution on the simulated station, per robot variant.

For each variant: build the station diagram (reported separately), then execute the can's goal WRT from the
start configuration: once as an information-gathering action (guarded move + finger closing) and once as a
final grasp (plus squeeze, lift and hold). Prints the median and range over ``--repeats`` runs.

    python benchmarks/station.py [--repeats 5] [--object can]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import os

from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.station_runner import StationRunner


def measure(robot: str, obj: str, lift: bool, repeats: int) -> tuple[list[float], list[float], float]:
    build, execute = [], []
    sim_time = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        runner = StationRunner(scenario_from_dict({"robot": robot, "object": obj}))
        build.append(time.perf_counter() - start)
        start = time.perf_counter()
        run = runner.execute(runner.station.goal_wrt(), runner.station.X_WO_nominal, lift=lift)
        execute.append(time.perf_counter() - start)
        sim_time = run.sim_time_s
        if lift and not run.success:
            raise SystemExit(f"benchmark run failed: {run.message or run.grasp_error}")
    return build, execute, sim_time


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--object", default="can")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"{'robot':<10}{'action':<14}{'median s':>10}{'min s':>8}{'max s':>8}{'sim s':>8}{'build s':>9}")
    for robot in ("floating", "wam"):
        for lift, label in ((False, "info (probe)"), (True, "final grasp")):
            build, execute, sim_time = measure(robot, args.object, lift, args.repeats)
            print(f"{robot:<10}{label:<14}{statistics.median(execute):>10.3f}{min(execute):>8.3f}"
                  f"{max(execute):>8.3f}{sim_time:>8.2f}{statistics.median(build):>9.3f}")


if __name__ == "__main__":
    main()
