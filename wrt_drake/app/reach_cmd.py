"""``wrt-drake reach``: which of an object's WRTs can the arm execute, over how much of the initial belief.

For every WRT of the object (or of every bundled object), the fraction of the initial belief's probability
mass, at each uncertainty level, for which the arm has joint solutions for the whole WRT: its every waypoint
and, for the goal WRT, the lift (:mod:`wrt_drake.systems.reachability`). The robot, its mount (``wam_base``)
and the nominal pose come from the scenario. With ``--executable`` each row also gives the executable fraction:
the whole path planned as the executor plans it, its transit clear of the table and the object. Exit status 0 when every goal WRT is reachable over at least
``--goal-mass`` of the last level's mass, 1 otherwise, 2 on bad input.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

from wrt_drake.app.option_types import PROBABILITY, Bounded
from wrt_drake.scenario import UNCERTAINTY_LEVELS

LEVELS = ("low", "high")


def add_parser(commands) -> None:
    reach = commands.add_parser(
        "reach", help="report, per WRT, the fraction of the initial belief the arm can reach",
        description="For every WRT of the object, the fraction of the initial belief's probability mass (at each "
                    "uncertainty level) for which the arm has an inverse-kinematics solution for the whole WRT: "
                    "every waypoint, and the lift after the goal grasp. The belief is integrated on a product "
                    "quadrature of the initial Gaussian (--points cells per axis over +-3 sigma). Without "
                    "--object or --object-file, all bundled objects. Exit status 0 when every goal WRT reaches "
                    "--goal-mass of the highest level's mass.",
        epilog="examples:\n  wrt-drake reach --object brita_pitcher\n"
               "  wrt-drake reach --robot wam --wam-base -0.8 0 0 --json > reach.json",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    which = reach.add_mutually_exclusive_group()
    which.add_argument("--object", metavar="NAME", help="a bundled object (default: all of them)")
    which.add_argument("--object-file", metavar="FILE", help="your own object YAML")
    reach.add_argument("--scenario", metavar="FILE", help="scenario YAML for the robot and its mount")
    reach.add_argument("--robot", choices=("wam", "floating"), default=None,
                       help="the robot (default: the scenario's, else wam)")
    reach.add_argument("--wam-base", nargs=3, type=Bounded(float, -3.0, 3.0), metavar=("X_M", "Y_M", "Z_M"),
                       help="the WAM base position in world (default: the scenario's)")
    reach.add_argument("--levels", nargs="+", choices=LEVELS, default=list(LEVELS),
                       help="uncertainty levels to integrate over (default: low high)")
    reach.add_argument("--points", nargs=3, type=Bounded(int, 1, 15), default=(5, 5, 9),
                       metavar=("NX", "NY", "NT"), help="quadrature cells per axis, 1 to 15 (default 5 5 9)")
    reach.add_argument("--goal-mass", type=PROBABILITY, default=0.99, metavar="P",
                       help="the goal WRT must be reachable over this fraction of the mass (default 0.99)")
    reach.add_argument("--executable", action="store_true",
                       help="also the fraction the executor can run: the whole path planned from the start "
                            "configuration and its transit clear of the table and the object by the transit "
                            "margin (slower)")
    reach.add_argument("--json", action="store_true", help="print JSON instead of a table")
    reach.add_argument("--no-progress", action="store_true", help="no progress bar")


def _scenario(args):
    from wrt_drake.app.common import load_cli_scenario
    loaded = load_cli_scenario(args.scenario)
    changes = {"robot": args.robot or ("wam" if args.scenario is None else loaded.robot)}
    if args.wam_base is not None:
        changes["wam_base"] = tuple(args.wam_base)
    return loaded.with_changes(**changes)


def object_report(scenario, points, levels, progress=None, check_execution: bool = False) -> dict:
    """The reach report of the scenario's object as a JSON-ready dict (with ``check_execution``, each row's
    ``executable_mass`` too; else that key is None)."""
    from wrt_drake.systems.reachability import reach_report
    from wrt_drake.systems.station import load_scenario_object, make_kinematics
    from wrt_drake.task.wrt_library import wrt_set

    spec = load_scenario_object(scenario)
    kinematics = make_kinematics(scenario, spec if check_execution else None)
    sigmas = {level: scenario.belief.sigma(level) for level in levels}
    rows = reach_report(kinematics, wrt_set(spec, robot=scenario.robot), scenario.nominal_pose.as_vector(),
                        sigmas, scenario.belief.num_sigma, scenario.execution.lift_height_m,
                        points=tuple(points), progress=progress, check_execution=check_execution)
    return {"object": spec.name, "robot": scenario.robot, "wam_base": list(scenario.wam_base),
            "wrts": [dataclasses.asdict(row) for row in rows]}


def main(args) -> int:
    from wrt_drake.objects.spec import list_objects

    base = _scenario(args)
    if args.object_file:
        from pathlib import Path
        scenarios = [base.with_changes(object_file=Path(args.object_file).resolve())]
    else:
        names = [args.object] if args.object else list_objects()
        scenarios = [base.with_changes(object=name, object_file=None) for name in names]
    bar = None
    if not args.no_progress and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=len(scenarios), desc="objects", unit="object", file=sys.stderr)
    from wrt_drake.systems.kinematics import Unreachable

    reports = []
    for scenario in scenarios:
        try:
            reports.append(object_report(scenario, args.points, args.levels, check_execution=args.executable))
        except Unreachable as error:    # the mount cannot even reach the common start pose
            if bar is not None:
                bar.close()
            print(f"wrt-drake reach: error: {error}; choose another --wam-base", file=sys.stderr)
            return 2
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    level = args.levels[-1]
    short = [r["object"] for r in reports for w in r["wrts"] if w["kind"] == "goal" and w["mass"][level] < args.goal_mass]
    if args.json:
        print(json.dumps({"levels": args.levels, "points": list(args.points), "reports": reports,
                          "goal_short": short}, indent=2))
    else:
        print(f"robot {base.robot}, base {list(base.wam_base)} m; reachable fraction of the initial belief's mass "
              f"({', '.join(f'{lv}: {UNCERTAINTY_LEVELS[lv][0] * 100:g} cm / {UNCERTAINTY_LEVELS[lv][2]:g} deg' for lv in args.levels)})")
        columns = [(lv, "mass", lv) for lv in args.levels]
        if args.executable:
            columns += [(lv, "executable_mass", f"{lv} run") for lv in args.levels]
        print(f"{'object':<16}{'WRT':<28}{'kind':<10}" + "".join(f"{title:>10}" for _, _, title in columns))
        for report in reports:
            for row in report["wrts"]:
                cells = "".join(f"{100 * row[key][lv]:9.1f}%" for lv, key, _ in columns)
                print(f"{report['object']:<16}{row['name']:<28}{row['kind']:<10}{cells}")
        if short:
            print(f"goal WRT reachable over less than {100 * args.goal_mass:g} % of the {level} mass: "
                  f"{', '.join(short)}")
    return 1 if short else 0
