"""``wrt-drake sim-driver``: the simulated station on the far side of the hardware LCM channels.

It publishes what a robot-side bridge publishes (``WAM_STATUS``, ``BHAND_STATUS``, ``BHAND_FT_F1..3``,
``BHAND_CONTACTS``, every plant step) and follows ``WAM_COMMAND`` / ``BHAND_COMMAND``, in real time, so that
``wrt-drake run`` with ``hardware: true`` exercises the whole hardware path without a robot. The object's
true pose is the scenario's ``true_pose``, else drawn from the initial belief with the seed (as
``wrt-drake simulate --policy`` and ``wrt-drake run`` draw it). ``--world lab`` simulates a world that differs
from the one the controller assumes (:mod:`wrt_drake.hardware.world`), drawn from the scenario's seed.
"""

from __future__ import annotations

import sys


#: The longest --duration (s of robot time: a week) and the highest --realtime-rate.
MAX_DURATION_S = 7 * 24 * 3600.0
MAX_REALTIME_RATE = 1000.0


def add_parser(commands):
    from wrt_drake.app.option_types import Bounded
    from wrt_drake.app.scenario_options import add_scenario_options
    from wrt_drake.hardware.world import NOMINAL, WORLDS

    parser = commands.add_parser(
        "sim-driver", help="run the simulated robot behind the hardware LCM channels (no robot needed)",
        description="Run the Drake station as the robot on the far side of the hardware interface's LCM channels "
                    "(see README, 'Hardware station mode'), in real time. Start it first, then `wrt-drake run` with "
                    "the same scenario in another terminal. Exit status 0 after --duration, 2 on bad input.")
    add_scenario_options(parser)
    parser.add_argument("--lcm-url", metavar="URL",
                        help="LCM URL (default: the scenario's lcm_url), e.g. udpm://239.255.76.67:7667?ttl=0")
    parser.add_argument("--duration", type=Bounded(float, 0.0, MAX_DURATION_S, low_open=True), metavar="S",
                        help=f"seconds of robot time to run, at most {MAX_DURATION_S:g} (default: until Ctrl-C)")
    parser.add_argument("--realtime-rate", type=Bounded(float, 0.0, MAX_REALTIME_RATE), default=1.0, metavar="R",
                        help=f"target real-time rate, 0 to {MAX_REALTIME_RATE:g} (default 1; 0 = as fast as possible)")
    parser.add_argument("--world", choices=tuple(WORLDS), default=NOMINAL, metavar="WORLD",
                        help="the world this robot simulates: nominal (default, the scenario's own) or lab "
                             "(hydroelastic contact, the object's friction and mass each scaled by a factor in "
                             "[0.7, 1.3] drawn from the seed, fingertip noise x2, 10 ms status latency); the "
                             "controller on the other side keeps the nominal model")
    parser.add_argument("--quiet", action="store_true", help="no status line every second")
    return parser


def main(args) -> int:
    from wrt_drake.app.scenario_options import scenario_from_args
    from wrt_drake.belief.grid import initial_belief
    from wrt_drake.hardware import channels
    from wrt_drake.hardware.interface import shared_lcm
    from wrt_drake.hardware.sim_driver import SimDriver
    from wrt_drake.hardware.world import world
    from wrt_drake.systems.closed_loop import sample_true_pose

    scenario = scenario_from_args(args)
    url = args.lcm_url or scenario.lcm_url
    prior = initial_belief(scenario.nominal_pose.as_vector(), scenario.belief.sigma(), scenario.belief.shape,
                           scenario.belief.num_sigma)
    scenario = sample_true_pose(scenario, prior).with_changes(hardware=False, lcm_url=url)
    if url.startswith("memq://"):
        print(f"wrt-drake sim-driver: note: {url} is an in-process bus; no other process can reach it "
              f"(use a udpm:// URL to talk to `wrt-drake run`)", file=sys.stderr)
    draw = world(args.world).draw(scenario.seed)
    driver = SimDriver(scenario, shared_lcm(url), world=draw)
    x, y, theta = scenario.true_planar_pose()
    print(f"sim-driver: {scenario.robot} robot, {driver.station.object_spec.name} at x={x:+.3f} m y={y:+.3f} m "
          f"theta={theta * 57.29577951308232:+.1f} deg, on {url}")
    print(f"  {draw.describe(scenario.plant.time_step)}")
    print(f"  publishing {', '.join(channels.STATUS_CHANNELS)} every {scenario.plant.time_step} s; "
          f"following {', '.join(channels.COMMAND_CHANNELS)}")
    sys.stdout.flush()

    def report(d):
        if not args.quiet:
            arm = d.station.diagram.GetOutputPort("arm.state_measured").Eval(
                d.station.diagram.GetMyContextFromRoot(d.context))[: d.station.kinematics.num_positions]
            print(f"  t={d.context.get_time():7.2f} s  arm q=[{', '.join(f'{v:+.3f}' for v in arm)}]", flush=True)

    try:
        driver.run(args.duration, realtime_rate=args.realtime_rate, report=report)
    except KeyboardInterrupt:
        print("sim-driver: stopped")
    return 0
