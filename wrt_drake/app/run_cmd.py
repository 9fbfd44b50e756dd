"""``wrt-drake run``: a full episode (estimator, decision procedure, executor) against the scenario's station.

* ``hardware: false``: the simulated station, as ``wrt-drake simulate --policy``.
* ``hardware: true``: the LCM hardware interface on ``lcm_url`` (a real robot's bridge, or
  ``wrt-drake sim-driver``), in real time. There is no ground truth on a real robot: the command reports
  the decisions and what the hand felt, and leaves judging the grasp to the lab.
* ``--dry-run``: the controller runs against the hardware interface, but the interface's LCM bus is a private
  in-process ``memq://`` bus with the simulated robot behind it (stepped in lockstep), so nothing is sent
  on ``lcm_url``; every command it publishes is printed (channel, robot time, values), one line per channel
  every ``--print-period`` seconds (0: every message), with a count and the largest change between two
  consecutive commands at the end.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from wrt_drake.planning.procedures import POLICIES

DRY_RUN_URL = "memq://wrt_drake_dry_run"


#: The longest --print-period (s of robot time).
MAX_PRINT_PERIOD_S = 3600.0


def add_parser(commands):
    from wrt_drake.app.option_types import MAX_SEARCH_DEPTH, PROBABILITY, SEARCH_DEPTH, Bounded
    from wrt_drake.app.scenario_options import add_scenario_options

    parser = commands.add_parser(
        "run", help="run a whole episode against the station the scenario selects (simulated or LCM hardware)",
        description="Run one episode of a decision procedure (estimator, decision procedure, WRT executor) against "
                    "the simulated station, or with `hardware: true` against the LCM hardware interface (a robot's "
                    "bridge or `wrt-drake sim-driver` on the scenario's lcm_url). --dry-run prints the commands it "
                    "would send instead of sending them (a simulated robot answers on a private in-process bus). "
                    "Exit status 0 on a successful grasp (or a hardware episode that ended in a grasp), 1 otherwise, "
                    "2 on bad input, 3 on a hardware fault (stale or silent stream, refused reading).")
    add_scenario_options(parser)
    parser.add_argument("--policy", choices=POLICIES, default="rrg-goal", help="the decision procedure (default rrg-goal)")
    parser.add_argument("--depth", type=SEARCH_DEPTH, default=1, metavar="D",
                        help=f"rrg-info search depth, 1 to {MAX_SEARCH_DEPTH} (default 1)")
    parser.add_argument("--uncertainty", choices=("low", "high", "none"), help="initial belief (default: the scenario's)")
    parser.add_argument("--target-success", type=PROBABILITY, default=0.9, metavar="P",
                        help="grasp once the risk is below 1 - P, P in (0, 1] (default 0.9)")
    parser.add_argument("--lcm-url", metavar="URL", help="LCM URL (default: the scenario's lcm_url)")
    parser.add_argument("--dry-run", action="store_true",
                        help="print the commands that would be sent, without sending them (a simulated robot answers)")
    parser.add_argument("--print-period", type=Bounded(float, 0.0, MAX_PRINT_PERIOD_S), default=0.1, metavar="S",
                        help="with --dry-run: one command line per channel every S seconds of robot time (0: all; "
                             f"at most {MAX_PRINT_PERIOD_S:g})")
    return parser


class CommandPrinter:
    """Prints the commands published on a bus (decimated) and keeps count and the largest joint speed."""

    def __init__(self, lcm, period_s: float, out=None):
        from wrt_drake.hardware import channels

        self.out = out or sys.stdout
        self.period_s = period_s
        self.count = {name: 0 for name in channels.COMMAND_CHANNELS}
        self.last_printed = {name: -np.inf for name in channels.COMMAND_CHANNELS}
        self.previous = {}
        self.max_step = {name: 0.0 for name in channels.COMMAND_CHANNELS}
        for name in channels.COMMAND_CHANNELS:
            lcm.Subscribe(name, lambda data, name=name: self._on(name, data))

    def _on(self, name, data):
        from drake import lcmt_iiwa_command

        message = lcmt_iiwa_command.decode(data)
        t, q = message.utime * 1e-6, np.asarray(message.joint_position)
        self.count[name] += 1
        if name in self.previous:
            self.max_step[name] = max(self.max_step[name], float(np.max(np.abs(q - self.previous[name][1]))))
        self.previous[name] = (t, q)
        if t - self.last_printed[name] >= self.period_s - 1e-9:
            self.last_printed[name] = t
            print(f"{name:<14} t={t:8.3f} s  [{', '.join(f'{v:+.4f}' for v in q)}]", file=self.out, flush=True)


def main(args) -> int:
    from wrt_drake.app.scenario_options import scenario_from_args
    from wrt_drake.app.simulate import episode_summary, print_human, print_steps
    from wrt_drake.hardware.channels import HardwareFault
    from wrt_drake.hardware.interface import build_hardware_station
    from wrt_drake.systems.closed_loop import run_episode
    from wrt_drake.systems.decision import GRASPED

    scenario = scenario_from_args(args)
    if args.lcm_url:
        scenario = scenario.with_changes(lcm_url=args.lcm_url)
    start = time.perf_counter()
    holder = {}
    kwargs = dict(target_success=args.target_success, depth=args.depth,
                  prepare=lambda runner: holder.update(runner=runner))
    try:
        if args.dry_run:
            from wrt_drake.hardware import loopback

            print(f"dry run: nothing is sent on {scenario.lcm_url}; the hardware interface's commands go to a simulated "
                  f"robot on the in-process bus {DRY_RUN_URL}")
            bus = loopback.Loopback(DRY_RUN_URL)
            printer = CommandPrinter(bus.lcm, args.print_period)
            episode = run_episode(scenario.with_changes(hardware=True, lcm_url=DRY_RUN_URL), args.policy,
                                  make_station=bus.station, **kwargs)
            print("commands that would have been sent: " + ", ".join(
                f"{name} {n} messages (largest change between two: {printer.max_step[name]:.4f})"
                for name, n in printer.count.items()))
        elif scenario.hardware:
            print(f"hardware: controller on {scenario.lcm_url}, waiting for the robot's status "
                  f"(up to {scenario.lcm_interface.first_message_timeout_s} s)", flush=True)
            kwargs["prepare"] = lambda runner: runner.simulator.set_target_realtime_rate(1.0)
            episode = run_episode(scenario, args.policy, make_station=build_hardware_station, **kwargs)
            summary = {"policy": episode.policy, "status": episode.status, "actions": episode.actions,
                       "steps": [step.to_record() for step in episode.steps]}
            print_steps(summary)
            print(ending(episode))
            return 0 if episode.status == GRASPED else 1
        else:
            episode = run_episode(scenario, args.policy, **kwargs)
    except HardwareFault as error:
        print(f"wrt-drake run: hardware fault: {error}", file=sys.stderr)
        return 3
    # The runner's scenario has the true pose drawn from the prior (the simulated robot's).
    summary = episode_summary(holder["runner"].scenario, episode, time.perf_counter() - start)
    print_steps(summary)
    print_human(summary)
    print(ending(episode))
    return 0 if summary["success"] else 1


def ending(episode) -> str:
    """The run's last line: how the episode ended and why. A grasp: what the hand felt, and where the station saw
    the object (a simulation) whether it failed and why; on a robot the lab judges it. Otherwise: why the episode
    ended (the last of its notes)."""
    from wrt_drake.experiments.trial import failure_reason
    from wrt_drake.systems.decision import GRASPED

    head = f"episode ended: {episode.status} after {episode.actions} action(s)"
    final = episode.final_run
    if episode.status == GRASPED:
        felt = sorted(final.observation.contacts_by_sensor()) if final is not None and final.observation else []
        line = f"{head}; the final grasp felt {', '.join(felt) or 'nothing'}"
        if final is None or not final.sees_object:
            return f"{line}. There is no ground truth on a robot: judge the grasp by eye."
        return f"{line}." if episode.success else f"{line}, but it failed: {failure_reason(episode)}."
    return f"{head}: {episode.notes[-1]}" if episode.notes else f"{head}."
