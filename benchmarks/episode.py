"""Wall time of whole simulated episodes (the closed loop: station, executor, estimator, decision procedure).

Runs a few fixed trials (fixed seeds) with :func:`wrt_drake.experiments.trial.run_trial` after one warm-up trial
(imports, numba caches), ``--repeats`` times each, and prints the best and median seconds per episode and the
best seconds per action.

``--robot wam`` runs every trial on the floating hand and on the WAM (the same trial seeds, so the same true pose
and sensor noise; ``--wam-base X Y Z`` moves the WAM's base) in one process and prints both and the WAM/floating
ratio per episode and per executed action: the arm may choose other actions than the floating hand (its
reachability differs), so the ratio per action is the fair one. It adds :data:`WAM_EPISODES` (one in which the
WAM finds WRTs out of reach) to the episodes. The WAM's IK cache
(:mod:`wrt_drake.systems.wam_kinematics`) is emptied before every WAM episode, so each is timed cold, as the
first episode of a campaign's worker would be.

``--baseline`` runs every trial with the baseline's motions (``execution.motion_profile: baseline``, as the committed
campaign records ran) and with the fast ones (full speed where the belief says nothing can be touched) in
one process, prints both and the baseline/fast ratio of the wall time per executed action (per robot), and the
split of both (as ``--split``).

``--split`` runs every trial once more per robot and attributes the wall time to phases (:class:`PhaseClock`):
set-up (building the diagram and the decision procedure), IK/path planning, the executor's motions (free, guarded,
closing, lift, ...; Drake's plant steps and the executor's own Python, by the executor's phase), the belief
estimator, the decision procedure (without the IK it asks for) and the rest (the runner). With ``--callbacks``
it times the Python callbacks of the Drake systems in :mod:`wrt_drake.systems` (exclusive time per system, so the
tactile sensor read inside the executor's update counts for the sensor), and prints their share of the wall
time; the rest is Drake's C++ (mostly the plant's contact solver) and the runner's own Python.

    WRT_DRAKE_CACHE=.cache/wrt_drake python benchmarks/episode.py [--repeats 3] [--callbacks]
    WRT_DRAKE_CACHE=.cache/wrt_drake python benchmarks/episode.py --robot wam --split [--wam-base -0.55 0 -0.1]
    WRT_DRAKE_CACHE=.cache/wrt_drake python benchmarks/episode.py --baseline [--robot wam] [--repeats 1]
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

import numpy as np
from pydrake.systems.framework import LeafSystem

from wrt_drake.experiments.campaign import Trial
from wrt_drake.experiments.trial import run_trial
from wrt_drake.scenario import BASELINE_MOTION, FAST_MOTION

#: (object, uncertainty, strategy, seed, pose_seed): a 10-action, a 1-action and a 2-action episode.
EPISODES = (
    ("power_drill", "high", "rrg-goal", 1360737008, 89810200),
    ("box", "low", "open-loop", 11, 21),
    ("cup", "high", "rrg-info:2", 16, 26),
)
#: With ``--robot wam`` also: an episode in which the WAM finds WRTs out of reach (their IK from many seeds).
WAM_EPISODES = (
    ("giant_tea_cup", "high", "rrg-info:2", 21, 31),
)
WARM_UP = ("power_drill", "high", "open-loop", 1, 2)


def trial(obj: str, uncertainty: str, strategy: str, seed: int, pose_seed: int, robot: str = "floating",
          motion_profile: str = BASELINE_MOTION) -> Trial:
    return Trial(object=obj, uncertainty=uncertainty, strategy=strategy, target_success=0.9, robot=robot,
                 index=0, seed=seed, pose_seed=pose_seed, motion_profile=motion_profile)


def run(spec: tuple, robot: str, wam_base: tuple[float, float, float] | None = None,
        motion_profile: str = BASELINE_MOTION) -> dict:
    """One trial's record on ``robot`` with ``motion_profile``; on the WAM with an empty IK cache and, if given,
    the base at ``wam_base`` (the trial's true pose is drawn from the belief around the nominal pose, so it does
    not depend on it)."""
    if robot != "wam":
        return run_trial(trial(*spec, robot=robot, motion_profile=motion_profile))
    from wrt_drake.experiments import trial as trial_module
    from wrt_drake.systems.wam_kinematics import clear_ik_cache

    clear_ik_cache()
    if wam_base is None:
        return run_trial(trial(*spec, robot=robot, motion_profile=motion_profile))
    original = trial_module.base_scenario
    trial_module.base_scenario = lambda t: original(t).with_changes(wam_base=tuple(wam_base))
    try:
        return run_trial(trial(*spec, robot=robot, motion_profile=motion_profile))
    finally:
        trial_module.base_scenario = original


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


SETUP, IK, ESTIMATOR, DECISION, OTHER = "set-up", "IK/path planning", "estimator", "decision", "other (runner)"
FREE, GUARDED = "free motion", "guarded motion"
#: The executor's phases -> the split's labels (``follow`` is free motion until the end of its transit, then guarded,
#: except the segments the fast profile runs at full speed, which are free motion wherever they are).
PHASE_LABELS = {"idle": "idle (between actions)", "done": "idle (between actions)", "open": "hand open/preshape",
                "preshape": "hand open/preshape", "release": "hand open/preshape", "retreat": FREE,
                "withdraw": FREE, "close": "closing", "squeeze": "closing", "lift": "lift", "hold": "lift",
                "turn": "turn (re-orientation)"}
SPLIT_ORDER = (SETUP, IK, FREE, GUARDED, "closing", "lift", "hand open/preshape", "turn (re-orientation)",
               ESTIMATOR, DECISION, "idle (between actions)", OTHER)


class PhaseClock:
    """Attributes every moment of wall time to one label: the innermost wrapped call running (set-up, IK/path
    planning, estimator, decision), else the executor's phase at its last control tick (the plant's steps until
    the next tick run that phase's motion), else ``other``. Installed before the episodes are built (Drake keeps
    the systems' bound methods)."""

    def __init__(self):
        self.seconds = defaultdict(float)
        self._stack: list[str] = []
        self._background = OTHER
        self._mark = time.perf_counter()
        self._transit_end = 0
        self._originals = []

    def _charge(self):
        now = time.perf_counter()
        self.seconds[self._stack[-1] if self._stack else self._background] += now - self._mark
        self._mark = now

    def _labelled(self, label: str, function):
        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            self._charge()
            self._stack.append(label)
            try:
                return function(*args, **kwargs)
            finally:
                self._charge()
                self._stack.pop()
        return wrapper

    def _patch(self, owner, name: str, replacement):
        self._originals.append((owner, name, vars(owner)[name] if name in vars(owner) else getattr(owner, name)))
        setattr(owner, name, replacement)

    def install(self):
        from wrt_drake.systems import belief_estimator, closed_loop, decision, kinematics, wam_kinematics
        from wrt_drake.task import execution_machine

        self._patch(closed_loop, "build_episode_diagram", self._labelled(SETUP, closed_loop.build_episode_diagram))
        for cls, names in ((kinematics.ArmKinematics, ("plan", "solve_anywhere")),
                           (kinematics.GantryKinematics, ("plan", "solve")), (wam_kinematics.WamKinematics, ("solve",))):
            for name in names:
                self._patch(cls, name, self._labelled(IK, vars(cls)[name]))
        for cls, label in ((belief_estimator.BeliefEstimatorSystem, ESTIMATOR),
                           (decision.DecisionProcedureSystem, DECISION)):
            for name, method in list(vars(cls).items()):
                if callable(method) and name.startswith("_update"):
                    self._patch(cls, name, self._labelled(label, method))
        original_index = execution_machine.transit_end_index

        def transit_end_index(*args):
            self._transit_end = original_index(*args)
            return self._transit_end
        self._patch(execution_machine, "transit_end_index", transit_end_index)
        advance = execution_machine.ExecutionMachine.advance

        def timed_advance(machine, memory, t, *args):
            result = advance(machine, memory, t, *args)
            self._charge()
            phase = str(result.phase)
            if phase == "follow":
                segment = int(np.clip(np.searchsorted(result.path_t, t - result.phase_t0) - 1, 0,
                                      len(result.path_t) - 2))
                at_full_speed = result.path_free is not None and bool(result.path_free[segment])
                guarded = segment >= self._transit_end and not at_full_speed
                self._background = GUARDED if guarded else FREE
            else:
                self._background = PHASE_LABELS.get(phase, phase)
            return result
        self._patch(execution_machine.ExecutionMachine, "advance", timed_advance)

    def uninstall(self):
        for owner, name, original in reversed(self._originals):
            setattr(owner, name, original)
        self._originals.clear()

    def episode(self, function, *args):
        """Run ``function(*args)`` with the clock reading ``other`` outside the episode's own calls."""
        self._background, self._mark = OTHER, time.perf_counter()
        try:
            return function(*args)
        finally:
            self._charge()
            self._background = OTHER


def timed_runs(spec: tuple, robot: str, repeats: int, wam_base,
               motion_profile: str = BASELINE_MOTION) -> tuple[list[float], dict]:
    times, record = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        record = run(spec, robot, wam_base, motion_profile)
        times.append(time.perf_counter() - start)
    if record["status"] == "error":
        raise SystemExit(f"{spec} on the {robot} ({motion_profile} motions) failed: {record['failure_reason']}")
    return times, record


def print_split(robot: str, wam_base, episodes: tuple, motion_profile: str = BASELINE_MOTION):
    clock = PhaseClock()
    clock.install()
    try:
        start = time.perf_counter()
        actions = 0
        for spec in episodes:
            actions += int(clock.episode(run, spec, robot, wam_base, motion_profile)["actions"])
        wall = time.perf_counter() - start
    finally:
        clock.uninstall()
    print(f"\nwhere the wall time goes on the {robot}, {motion_profile} motions (one run of every episode, "
          f"{wall:.2f} s, {actions} actions):")
    labels = [label for label in SPLIT_ORDER if label in clock.seconds]
    labels += sorted(set(clock.seconds) - set(labels))
    for label in labels:
        seconds = clock.seconds[label]
        print(f"  {label:<26}{seconds:>7.2f} s {100 * seconds / wall:>4.0f}%{seconds / max(actions, 1):>8.3f} s/action")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--callbacks", action="store_true", help="also time the systems' Python callbacks")
    parser.add_argument("--robot", choices=("floating", "wam"), default="floating",
                        help="wam: run every episode on the floating hand and on the WAM, and print the ratio")
    parser.add_argument("--wam-base", type=float, nargs=3, metavar=("X", "Y", "Z"),
                        help="the WAM's base position (m; default: the scenario's)")
    parser.add_argument("--split", action="store_true", help="also attribute the wall time to phases")
    parser.add_argument("--baseline", action="store_true",
                        help="run every episode with the baseline's motions too, print the per-action ratio and the "
                             "split of both")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1, not {args.repeats}")
    if args.wam_base is not None and args.robot != "wam":
        parser.error("--wam-base needs --robot wam")
    robots = ("floating", "wam") if args.robot == "wam" else ("floating",)
    episodes = EPISODES + WAM_EPISODES if args.robot == "wam" else EPISODES
    if args.baseline:
        compare_profiles(robots, episodes, args)
        return
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    if args.wam_base is not None:
        print(f"WAM base at {tuple(args.wam_base)} m")
    for robot in robots:
        run(WARM_UP, robot, args.wam_base)
    robot_column = f"{'robot':<10}" if len(robots) > 1 else ""
    print(f"{'episode':<34}{robot_column}{'actions':>8}{'best s':>8}{'median s':>10}{'best s/action':>15}")
    best_total = defaultdict(float)
    actions_total = defaultdict(int)
    for spec in episodes:
        for robot in robots:
            times, record = timed_runs(spec, robot, args.repeats, args.wam_base)
            actions = max(int(record["actions"]), 1)
            best_total[robot] += min(times)
            actions_total[robot] += actions
            robot_cell = f"{robot:<10}" if len(robots) > 1 else ""
            print(f"{' '.join(map(str, spec[:3])):<34}{robot_cell}{record['actions']:>8}{min(times):>8.2f}"
                  f"{statistics.median(times):>10.2f}{min(times) / actions:>15.3f}")
    for robot in robots:
        label = f"total (best of each){'' if len(robots) == 1 else ', ' + robot}"
        width = 42 + len(robot_column)
        print(f"{label:<{width}}{best_total[robot]:>8.2f}"
              + ("" if len(robots) == 1 else f"{'':>10}{best_total[robot] / actions_total[robot]:>15.3f}"))
    if len(robots) > 1:
        per_episode = best_total["wam"] / best_total["floating"]
        per_action = (best_total["wam"] / actions_total["wam"]) / (best_total["floating"] / actions_total["floating"])
        print(f"WAM / floating: {per_episode:.2f}x per episode (total), {per_action:.2f}x per executed action "
              f"({actions_total['wam']} and {actions_total['floating']} actions)")
    if args.split:
        for robot in robots:
            print_split(robot, args.wam_base, episodes)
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


def compare_profiles(robots: tuple, episodes: tuple, args):
    """``--baseline``: every episode with the baseline's and the fast motions, the per-action ratio, both splits."""
    profiles = (BASELINE_MOTION, FAST_MOTION)
    for robot in robots:
        for profile in profiles:
            run(WARM_UP, robot, args.wam_base, profile)
    print(f"{'episode':<34}{'robot':<10}{'motions':<10}{'actions':>8}{'best s':>8}{'median s':>10}{'best s/action':>15}"
          f"{'best CPU s':>12}  outcome")
    best, best_cpu = defaultdict(float), defaultdict(float)
    actions = defaultdict(int)
    for spec in episodes:
        for robot in robots:
            # the profiles' repeats interleaved, so that a busy spell of the machine slows both alike
            runs = {profile: ([], [], None) for profile in profiles}
            for _ in range(args.repeats):
                for profile in profiles:
                    wall_start, cpu_start = time.perf_counter(), time.process_time()
                    record = run(spec, robot, args.wam_base, profile)
                    runs[profile][0].append(time.perf_counter() - wall_start)
                    runs[profile][1].append(time.process_time() - cpu_start)
                    if record["status"] == "error":
                        raise SystemExit(f"{spec} on the {robot} ({profile} motions) failed: {record['failure_reason']}")
                    runs[profile] = (runs[profile][0], runs[profile][1], record)
            for profile in profiles:
                times, cpu, record = runs[profile]
                n = max(int(record["actions"]), 1)
                best[robot, profile] += min(times)
                best_cpu[robot, profile] += min(cpu)
                actions[robot, profile] += n
                outcome = "success" if record["success"] else record["failure_reason"]
                print(f"{' '.join(map(str, spec[:3])):<34}{robot:<10}{profile:<10}{record['actions']:>8}"
                      f"{min(times):>8.2f}{statistics.median(times):>10.2f}{min(times) / n:>15.3f}{min(cpu):>12.2f}"
                      f"  {outcome}")
    for robot in robots:
        per_action = {profile: best[robot, profile] / actions[robot, profile] for profile in profiles}
        cpu_per_action = {profile: best_cpu[robot, profile] / actions[robot, profile] for profile in profiles}
        print(f"{robot}: {per_action[BASELINE_MOTION]:.3f} s/action baseline ({actions[robot, BASELINE_MOTION]} "
              f"actions), {per_action[FAST_MOTION]:.3f} s/action fast ({actions[robot, FAST_MOTION]} actions): "
              f"{per_action[BASELINE_MOTION] / per_action[FAST_MOTION]:.2f}x less wall time per action "
              f"({cpu_per_action[BASELINE_MOTION] / cpu_per_action[FAST_MOTION]:.2f}x less CPU time)")
    for robot in robots:
        for profile in profiles:
            print_split(robot, args.wam_base, episodes, profile)


if __name__ == "__main__":
    main()
