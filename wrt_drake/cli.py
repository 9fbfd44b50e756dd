"""wrt-drake: a robot hand that feels its way to a reliable grasp.

Task-driven tactile exploration (Hsiao, Kaelbling, Lozano-Perez) on Drake: a Barrett WAM + BarrettHand
grasps an object whose planar pose (x, y, theta) on a table is uncertain, by executing world relative
trajectories (WRTs) and feeling the contacts.

Examples:
  wrt-drake objects                                  list the bundled objects
  wrt-drake simulate                                 goal grasp of the can, floating hand, at the true pose
  wrt-drake simulate --object power_drill --robot wam --offset 0.03 0 0
  wrt-drake simulate --object-file my_mug.yaml --json
  wrt-drake simulate --object box --html replay.html    save a Meshcat replay to open in a browser
  wrt-drake simulate --object power_drill --policy rrg-goal --uncertainty high --seed 3
  wrt-drake diagnose --object box --goal-only             which poses the goal WRT alone cannot tell apart
  wrt-drake reach --object brita_pitcher                 which WRTs the WAM can reach, over how much of the belief
  wrt-drake diagram --scenario floating_can.yaml --out diagram.svg   the system diagram as a picture
  wrt-drake experiment --quick --out runs/quick --figures   a small campaign of episodes, then its charts
  wrt-drake figures runs/quick                              the Fig. 4-6 charts of a campaign folder
  wrt-drake fit-motion runs/quick --write-objects           fit each object's bump model to its records
  wrt-drake calibrate-goal --object box                     check the goal tolerance box at its corners
  wrt-drake sim-driver --scenario hardware_wam.yaml         a simulated robot behind the LCM channels
  wrt-drake run --scenario hardware_wam.yaml --dry-run      the episode against the hardware interface, sending nothing
"""

from __future__ import annotations

import argparse
import importlib
import sys

from wrt_drake.app.option_types import FINITE, MAX_SEARCH_DEPTH, PROBABILITY, SEARCH_DEPTH, Bounded
from wrt_drake.app.scenario_options import POLICIES, add_scenario_options
from wrt_drake.typed_yaml import ConfigError

#: Most cells per axis of the ``diagnose`` grid (its nominal observations grow with the cube of it).
MAX_DIAGNOSE_CELLS = 201


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="wrt-drake", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")

    objects = commands.add_parser("objects", help="list the bundled objects and their goal grasps")
    objects.add_argument("--json", action="store_true", help="print JSON instead of a table")

    simulate = commands.add_parser(
        "simulate", help="execute the object's goal WRT once in simulation and report what the hand felt",
        description="Execute the object's goal WRT once, instantiated at the nominal pose, while the object "
                    "really sits at the nominal pose plus --offset. Prints whether the grasp succeeded (inside "
                    "the goal region and held when lifted) and every contact the sensors reported. "
                    "Exit status 0 on success, 1 on a failed grasp, 2 on bad input.")
    add_scenario_options(simulate)
    simulate.add_argument("--offset", nargs=3, type=FINITE, metavar=("DX_M", "DY_M", "DTHETA_DEG"),
                          help="true pose minus nominal pose: metres, metres, degrees (default 0 0 0); it must lie "
                               "inside the initial belief's grid (num_sigma sigma each way) and on the table")
    simulate.add_argument("--policy", choices=POLICIES,
                          help="run a whole episode with this decision procedure instead of one goal WRT: the true "
                               "pose is drawn from the initial belief with the seed (unless --offset gives it)")
    simulate.add_argument("--depth", type=SEARCH_DEPTH, default=2, metavar="D",
                          help=f"with --policy rrg-info[-entropy]: lookahead search depth, 1 to {MAX_SEARCH_DEPTH} "
                               "(default 2)")
    simulate.add_argument("--uncertainty", choices=("low", "high", "none"),
                          help="initial belief: low = 1 cm, 1 cm, 3 deg; high = 5 cm, 5 cm, 30 deg; none = the pose "
                               "is known (default: the scenario's, low)")
    simulate.add_argument("--target-success", type=PROBABILITY, default=0.9, metavar="P",
                          help="with --policy rrg-goal: grasp once the risk is below 1 - P, P in (0, 1] (default 0.9)")
    simulate.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    simulate.add_argument("--meshcat", action="store_true", help="serve the simulation live in Meshcat (localhost)")
    simulate.add_argument("--html", metavar="FILE", help="save a self-contained Meshcat replay of the episode")

    calib = commands.add_parser(
        "calibrate-goal", help="find the goal set W_G: the displacements at which the goal grasp still succeeds",
        description="The risk counts as a success every displacement of the object (from the pose the goal WRT is "
                    "instantiated at) inside the goal grasp's offset_tolerance region, so that region must really "
                    "give a goal grasp, also where offsets combine. Starting from --grow times the goal tolerance, "
                    "this runs the goal WRT with the object displaced to both ends of each axis (each end found on "
                    "its own: the region may be lopsided), then picks the largest box, ellipsoid or diamond through "
                    "those ends whose check points (vertices, edge and diagonal points; x, y only for a symmetric "
                    "object) all succeed, else shrinks a diamond until they do. Prints the offset_tolerance to put "
                    "in the object's YAML goal_grasp. Exit status 0 when every check point of the result succeeds.",
        epilog="example: wrt-drake calibrate-goal --object box --robot floating")
    which = calib.add_mutually_exclusive_group(required=True)
    which.add_argument("--object", metavar="NAME")
    which.add_argument("--object-file", metavar="FILE")
    calib.add_argument("--scenario", metavar="FILE", help="scenario YAML for the robot and physics settings")
    calib.add_argument("--robot", choices=("wam", "floating"))
    calib.add_argument("--shrink", type=Bounded(float, 0.0, 1.0, low_open=True, high_open=True), default=0.8,
                       help="factor per shrinking step, in (0, 1) (default 0.8)")
    calib.add_argument("--max-rounds", type=Bounded(int, 0, 100), default=8,
                       help="most shrinking steps, 0 to 100 (default 8)")
    calib.add_argument("--grow", type=Bounded(float, 1.0, 10.0), default=2.0,
                       help="start each end at this multiple of the goal tolerance, 1 to 10 (default 2: a guarded "
                            "approach forgives more than the tolerance along its direction)")
    calib.add_argument("--map", action="store_true",
                       help="measure the success map P_s instead: the goal WRT at every point of a lattice of "
                            "displacements, smoothed, written beside the object file's folder to the robot's map: "
                            "goal_maps/NAME.npz (floating) or goal_maps/NAME.wam.npz (wam); resumes an "
                            "interrupted run")
    calib.add_argument("--points", type=Bounded(int, 3, 41), metavar="N",
                       help="with --map: lattice points per axis, 3 to 41 (default 11)")
    calib.add_argument("--extent", type=Bounded(float, 0.0, None, low_open=True), nargs=3,
                       metavar=("X_M", "Y_M", "THETA_DEG"),
                       help="with --map: the lattice's half-extent about the inscribed set's centre (default 3 "
                            "times its half-widths)")
    calib.add_argument("--out", metavar="FILE.npz", help="with --map: write the map here instead")
    calib.add_argument("--json", action="store_true")

    diag = commands.add_parser(
        "diagnose", help="check that the object's WRTs can tell every non-goal pose from the goal pose",
        description="The informativeness diagnostic of the paper's section III-D: for every non-goal pose w_j of "
                    "the grid and the goal pose w_k (the nominal pose), some WRT must make the observation "
                    "distributions differ (Bhattacharyya coefficient I_jk < 1) both when instantiated at w_j "
                    "and at w_k. Lists the poses no WRT tells apart. Exit status 0 when the condition holds.")
    which = diag.add_mutually_exclusive_group(required=True)
    which.add_argument("--object", metavar="NAME")
    which.add_argument("--object-file", metavar="FILE")
    diag.add_argument("--goal-only", action="store_true", help="check the goal WRT alone")
    diag.add_argument("--uncertainty", choices=("low", "high"), default="high",
                      help="the grid spans +-3 sigma of this initial uncertainty (default high)")
    diag.add_argument("--shape", nargs=3, type=Bounded(int, 1, MAX_DIAGNOSE_CELLS), default=(21, 21, 13),
                      metavar=("NX", "NY", "NT"), help=f"grid cells, 1 to {MAX_DIAGNOSE_CELLS} each (default 21 21 13)")
    diag.add_argument("--json", action="store_true")

    picture = commands.add_parser(
        "diagram", help="draw the closed-loop system diagram (Drake's Graphviz output) as SVG, PNG or DOT",
        description="Build the closed-loop diagram that `simulate --policy` runs (station, WRT executor, belief "
                    "estimator, decision procedure) without simulating it, and write Drake's Graphviz picture of "
                    "it: FILE.dot/.gv as text, FILE.svg/.png rendered by graphviz-pure (or Graphviz's dot).")
    add_scenario_options(picture)
    picture.add_argument("--out", metavar="FILE", required=True, help="FILE.svg, FILE.png, FILE.dot or FILE.gv")
    picture.add_argument("--max-depth", type=Bounded(int, 0, 20), default=1, metavar="N",
                         help="levels of sub-diagrams to draw inside, 0 to 20 (default 1: the station as one box)")
    picture.add_argument("--policy", choices=POLICIES,
                         default="rrg-goal", help="the decision procedure in the loop (the wiring is the same)")
    picture.add_argument("--depth", type=SEARCH_DEPTH, default=1, metavar="D",
                         help=f"with --policy rrg-info: search depth, 1 to {MAX_SEARCH_DEPTH}")
    picture.add_argument("--visualizers", action="store_true",
                         help="include the Meshcat visualisers (robot and object, belief); starts a local Meshcat")

    from wrt_drake.app import experiment_cmd, figures_cmd, fit_motion_cmd, reach_cmd
    reach_cmd.add_parser(commands)
    experiment_cmd.add_parser(commands)
    figures_cmd.add_parser(commands)
    fit_motion_cmd.add_parser(commands)
    from wrt_drake.app import run_cmd, sim_driver_cmd
    run_cmd.add_parser(commands)
    sim_driver_cmd.add_parser(commands)
    return parser


#: The module of ``wrt_drake.app`` whose ``main(args)`` runs each command (imported only when it runs).
COMMAND_MODULES = {
    "objects": "objects_cmd",
    "simulate": "simulate",
    "calibrate-goal": "calibrate_cmd",
    "diagnose": "diagnose",
    "reach": "reach_cmd",
    "diagram": "diagram_cmd",
    "experiment": "experiment_cmd",
    "figures": "figures_cmd",
    "fit-motion": "fit_motion_cmd",
    "run": "run_cmd",
    "sim-driver": "sim_driver_cmd",
}


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    from wrt_drake.objects.geometry import BrokenMeshError
    from wrt_drake.objects.spec import ObjectSpecError, UnknownObjectError
    try:
        module = COMMAND_MODULES.get(args.command)
        if module is not None:
            return importlib.import_module(f"wrt_drake.app.{module}").main(args)
    except (ConfigError, ObjectSpecError, UnknownObjectError, BrokenMeshError, FileNotFoundError) as error:
        print(f"wrt-drake {args.command}: error: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. piped into `head`: stop quietly
        sys.stderr.close()
        return 0
    parser.error(f"unknown command {args.command}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
