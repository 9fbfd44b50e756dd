"""Wall time of whole simulated episodes (the closed loop: station, executor, estimator, decision procedure).

Runs a few fixed trials (floating hand, fixed seeds) with :func:`wrt_drake.experiments.trial.run_trial` after
one warm-up trial (imports, numba caches), ``--repeats`` times each, and prints the best and median seconds
per episode and the best seconds per action. With ``--callbacks`` it runs every trial once more with the
Python callbacks of the Drake systems in :mod:`wrt_drake.systems` timed (exclusive time per system, so the
tactile sensor read inside the executor's update counts for the sensor), and prints their share of the wall
time; the rest is Drake's C++ (mostly the plant's contact solver) and the runner's own Python.

    WRT_DRAKE_CACHE=.cache/wrt_drake python benchmarks/episode.py [--repeats 3] [--callbacks]
"""

from __future__ import annotations

import argparse
import functools
import inspect
import os
import platform
import statistics
import time
from collections import defaultdict

from pydrake.systems.framework import LeafSystem

from wrt_drake.experiments.campaign import Trial
from wrt_drake.experiments.trial import run_trial

#: (object, uncertainty, strategy, seed, pose_seed): a 10-action, a 1-action and a 2-action episode.
EPISODES = (
    ("power_drill", "high", "rrg-goal", 1360737008, 89810200),
    ("box", "low", "open-loop", 11, 21),
    ("cup", "high", "rrg-info:2", 16, 26),
)
WARM_UP = ("power_drill", "high", "open-loop", 1, 2)


def trial(obj: str, uncertainty: str, strategy: str, seed: int, pose_seed: int) -> Trial:
    return Trial(object=obj, uncertainty=uncertainty, strategy=strategy, target_success=0.9, robot="floating",
                 index=0, seed=seed, pose_seed=pose_seed)


class CallbackTimer:
    """Wraps the ``_update*`` and ``_calc*`` methods of the LeafSystems in :mod:`wrt_drake.systems` (before
    the systems are built, since Drake keeps the bound methods) and sums each system's exclusive wall time."""

    def __init__(self):
        self.exclusive = defaultdict(float)
        self._stack: list[list[float]] = []  # per active callback: [start, time spent in nested callbacks]
        self._originals = []

    def install(self):
        from wrt_drake.systems import belief_estimator, decision, executor, station, tactile
        for module in (belief_estimator, decision, executor, station, tactile):
            for _, cls in inspect.getmembers(module, inspect.isclass):
                if not issubclass(cls, LeafSystem) or cls.__module__ != module.__name__:
                    continue
                for name, method in list(vars(cls).items()):
                    if callable(method) and name.startswith(("_update", "_calc")):
                        self._originals.append((cls, name, method))
                        setattr(cls, name, self._timed(cls.__name__, method))

    def uninstall(self):
        for cls, name, method in self._originals:
            setattr(cls, name, method)
        self._originals.clear()

    def _timed(self, label: str, method):
        @functools.wraps(method)
        def wrapper(*args, **kwargs):
            frame = [time.perf_counter(), 0.0]
            self._stack.append(frame)
            try:
                return method(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - frame[0]
                self._stack.pop()
                self.exclusive[label] += elapsed - frame[1]
                if self._stack:
                    self._stack[-1][1] += elapsed
        return wrapper


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--callbacks", action="store_true", help="also time the systems' Python callbacks")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    run_trial(trial(*WARM_UP))
    print(f"{'episode':<34}{'actions':>8}{'best s':>8}{'median s':>10}{'best s/action':>15}")
    best_total = 0.0
    for spec in EPISODES:
        times, record = [], None
        for _ in range(args.repeats):
            start = time.perf_counter()
            record = run_trial(trial(*spec))
            times.append(time.perf_counter() - start)
        if record["status"] == "error":
            raise SystemExit(f"{spec} failed: {record['failure_reason']}")
        actions = max(int(record["actions"]), 1)
        best_total += min(times)
        print(f"{' '.join(map(str, spec[:3])):<34}{record['actions']:>8}{min(times):>8.2f}"
              f"{statistics.median(times):>10.2f}{min(times) / actions:>15.3f}")
    print(f"{'total (best of each)':<42}{best_total:>8.2f}")
    if args.callbacks:
        timer = CallbackTimer()
        timer.install()
        try:
            start = time.perf_counter()
            for spec in EPISODES:
                run_trial(trial(*spec))
            wall = time.perf_counter() - start
        finally:
            timer.uninstall()
        total = sum(timer.exclusive.values())
        print(f"\nPython callbacks (one timed run of every episode, {wall:.2f} s): {total:.2f} s = "
              f"{100 * total / wall:.0f}% of the wall time")
        for label, seconds in sorted(timer.exclusive.items(), key=lambda item: -item[1]):
            print(f"  {label:<32}{seconds:>7.2f} s {100 * seconds / wall:>4.0f}%")


if __name__ == "__main__":
    main()
