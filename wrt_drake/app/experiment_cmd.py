"""``wrt-drake experiment``: run (or resume) a campaign of closed-loop episodes into a results folder."""

from __future__ import annotations

import argparse
import dataclasses
import shlex
import signal
import sys
import time

DESCRIPTION = """\
Run a campaign: every combination of object, initial uncertainty, strategy and target success, --trials
times each, the true pose drawn from the initial belief. Each finished trial is appended at once to
DIR/results.jsonl (one JSON object per line); DIR/campaign.json records the campaign. Interrupted (Ctrl-C, a
crash, a killed worker), it loses at most the trials in flight: run the same command with --resume to go on.

Each trial is simulated directly (one Drake diagram), or with --through-lcm through the hardware interface: the
controller on the LCM hardware station, the simulated robot (the sim-driver) on the far side of an in-process
memq:// bus, advanced in lockstep. --world lab then makes the robot's world differ from the one the controller
assumes, as a stand-in for a lab: hydroelastic contact, the object's friction and mass each scaled by a factor
drawn in [0.7, 1.3] from the trial's seed, fingertip noise doubled, 10 ms of status latency (docs/design.md,
"A lab-like world behind the bus"). The nominal world through the bus reproduces the direct episodes exactly.
A folder holds one path and world: --resume refuses to mix them.

Options not given come from --preset (default fig45), or with --resume from the campaign recorded in DIR.
Exit status: 0 when every trial is recorded, 1 when some trial raised an error (recorded as
"error: ..."), 2 on bad input, 130 when interrupted."""

EPILOG = """\
examples:
  wrt-drake experiment --quick --out runs/quick --figures      a few trials on two objects, then the figures
  wrt-drake experiment --preset fig45 --out runs/fig45          the paper's Fig. 4/5 (10 objects, 2 levels)
  wrt-drake experiment --out runs/fig45 --resume                go on after Ctrl-C or a crash
  wrt-drake experiment --preset fig6 --out runs/fig6 --trials 150
  wrt-drake experiment --objects box power_drill --uncertainty high --strategies rrg-goal rrg-info:1 \\
      rrg-info:2 --trials 20 --target-success 0.5 0.9 --robot wam --seed 7 --out runs/mine
  wrt-drake experiment --preset fig6 --out runs/fig6 --scheduler tcp://10.0.0.5:8786   on a Dask cluster
  wrt-drake experiment --preset fig45 --out runs/fig45 --dry-run                       count the trials only
  wrt-drake experiment --objects brita_pitcher power_drill --uncertainty high --strategies rrg-info:2 \
      --trials 30 --robot wam --seed 9003 --through-lcm --world lab --out runs/wam_lab   the lab-like world

strategies: open-loop, rrg-goal, rrg-info:D, rrg-info-entropy:D (D = lookahead depth; rrg-info alone means D=2).
presets: quick (can, box; low; open-loop rrg-goal rrg-info:1; 2 trials), fig45 (all objects; low high;
  open-loop rrg-goal rrg-info:2; 100 trials; target 0.9), fig6 (power_drill; high; rrg-goal rrg-info:1,2,3
  rrg-info-entropy:1; 100 trials; targets 0.1 ... 0.9).
worlds (with --through-lcm): nominal (the controller's model), lab (see above)."""


#: Most trials per cell, and most local workers, a campaign accepts.
MAX_TRIALS = 1_000_000
MAX_WORKERS = 512


def add_parser(commands) -> argparse.ArgumentParser:
    from wrt_drake.app.option_types import PROBABILITY, SEED, Bounded
    from wrt_drake.experiments.campaign import PRESETS
    from wrt_drake.hardware.world import WORLDS
    from wrt_drake.scenario import MOTION_PROFILES, ROBOTS, UNCERTAINTY_LEVELS

    parser = commands.add_parser("experiment", help="run a campaign of episodes (the paper's Fig. 4-6) into a folder",
                                 description=DESCRIPTION, epilog=EPILOG,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", metavar="DIR", required=True, help="the campaign folder (created if needed)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the campaign recorded in DIR: skip the trials already recorded")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--preset", choices=tuple(PRESETS), help="a ready-made campaign (default fig45)")
    which.add_argument("--quick", action="store_true", help="the quick campaign (= --preset quick), what CI runs")
    parser.add_argument("--objects", nargs="+", metavar="NAME", help="bundled objects (see `wrt-drake objects`)")
    parser.add_argument("--uncertainty", nargs="+", choices=tuple(UNCERTAINTY_LEVELS), metavar="LEVEL",
                        help="initial uncertainty levels: low (1 cm, 1 cm, 3 deg), high (5 cm, 5 cm, 30 deg), none")
    parser.add_argument("--strategies", nargs="+", metavar="S",
                        help="open-loop, rrg-goal, rrg-info:D, rrg-info-entropy:D")
    parser.add_argument("--trials", type=Bounded(int, 1, MAX_TRIALS), metavar="N",
                        help=f"trials per cell, 1 to {MAX_TRIALS:,} (the paper: at least 100)")
    parser.add_argument("--target-success", nargs="+", type=PROBABILITY, metavar="P",
                        help="target success rates in (0, 1]; the risk threshold is 1 - P (several for Fig. 6)")
    parser.add_argument("--robot", choices=ROBOTS, help="floating (hand on a gantry, fast) or wam")
    parser.add_argument("--seed", type=SEED, metavar="S", help="campaign seed; every trial's seeds derive from it")
    parser.add_argument("--through-lcm", action="store_true",
                        help="run each trial through the hardware interface: the simulated robot behind an "
                             "in-process LCM bus (default: the direct simulation)")
    parser.add_argument("--world", choices=tuple(WORLDS), metavar="WORLD",
                        help="the simulated robot's world behind the bus (needs --through-lcm): nominal (default, "
                             "the controller's model) or lab (hydroelastic, friction and mass off by up to 30 %%, "
                             "sensor noise x2, 10 ms status latency)")
    parser.add_argument("--motion-profile", choices=MOTION_PROFILES,
                        help="baseline (default: every motion timed as the recorded campaigns were) or fast (full "
                             "speed where the belief says nothing can be touched; design.md, 'Fast free motion')")
    parser.add_argument("--workers", type=Bounded(int, 1, MAX_WORKERS), metavar="N",
                        help=f"local worker processes, 1 to {MAX_WORKERS} (default: all cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on the Dask cluster at ADDRESS (e.g. tcp://host:8786) instead of locally")
    parser.add_argument("--figures", action="store_true", help="draw the figures (DIR/figures) when done")
    parser.add_argument("--dry-run", action="store_true", help="print what would run, then exit")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (it shows only on a terminal)")
    return parser


def campaign_from_args(args):
    """The campaign the options describe (see the command's description for the defaults)."""
    from wrt_drake.experiments.campaign import Campaign
    from wrt_drake.experiments.results import read_manifest

    overrides = {
        "objects": tuple(args.objects) if args.objects else None,
        "uncertainties": tuple(args.uncertainty) if args.uncertainty else None,
        "strategies": tuple(args.strategies) if args.strategies else None,
        "trials": args.trials,
        "target_successes": tuple(args.target_success) if args.target_success else None,
        "robot": args.robot,
        "seed": args.seed,
        "through_lcm": True if args.through_lcm else None,
        "world": args.world,
        "motion_profile": args.motion_profile,
    }
    preset = "quick" if args.quick else args.preset
    if args.resume and preset is None:
        recorded = read_manifest(args.out)
        if recorded is not None:
            return dataclasses.replace(recorded, **{k: v for k, v in overrides.items() if v is not None})
    return Campaign.from_preset(preset or "fig45", **overrides)


def describe(campaign, trials: int) -> str:
    return (f"{trials} trials = {len(campaign.objects)} object(s) x {len(campaign.uncertainties)} level(s) x "
            f"{len(campaign.strategies)} strategy(ies) x {len(campaign.target_successes)} target(s) x "
            f"{campaign.trials}; robot {campaign.robot}, seed {campaign.seed}; {campaign.path}, "
            f"motion profile {campaign.motion_profile}\n"
            f"  objects: {' '.join(campaign.objects)}\n  uncertainty: {' '.join(campaign.uncertainties)}\n"
            f"  strategies: {' '.join(campaign.strategies)}\n"
            f"  target success: {' '.join(f'{t:g}' for t in campaign.target_successes)}")


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def main(args) -> int:
    from wrt_drake.experiments.campaign import CampaignError
    from wrt_drake.experiments.executors import make_executor
    from wrt_drake.experiments.results import ResultsError, read_results, results_path
    from wrt_drake.experiments.runner import run_campaign

    try:
        campaign = campaign_from_args(args).validated()
        trials = len(campaign.expand())
    except CampaignError as error:
        print(f"wrt-drake experiment: error: {error}", file=sys.stderr)
        return 2
    executor = make_executor(workers=args.workers, scheduler=args.scheduler)
    print(f"campaign: {describe(campaign, trials)}", file=sys.stderr)
    if args.dry_run:
        recorded = len(read_results(results_path(args.out)).records)
        print(f"{recorded} recorded in {args.out}, {trials - recorded} to run on {executor.describe()}")
        return 0
    print(f"running on {executor.describe()}; results: {results_path(args.out)}", file=sys.stderr)
    resume_command = f"wrt-drake experiment --out {shlex.quote(str(args.out))} --resume"
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)   # `kill PID` stops as cleanly as Ctrl-C
    start = time.perf_counter()
    try:
        outcome = run_campaign(campaign, args.out, resume=args.resume, executor=executor,
                               progress=False if args.no_progress else None)
    except (CampaignError, ResultsError) as error:
        print(f"wrt-drake experiment: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:   # before any trial was submitted
        print(f"\ninterrupted; resume with: {resume_command}", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    elapsed = time.perf_counter() - start
    rate = 100.0 * outcome.successes / outcome.recorded if outcome.recorded else 0.0
    summary = (f"{outcome.recorded}/{outcome.total} trials recorded ({outcome.recorded_now} now, in {elapsed:.0f} s); "
               f"success {outcome.successes}/{outcome.recorded} = {rate:.1f}%"
               + (f"; {outcome.errors} trial(s) raised errors (failure_reason 'error: ...')" if outcome.errors else ""))
    if outcome.interrupted:
        print(f"\ninterrupted: {summary}. The trials in flight were not recorded; nothing recorded is lost.\n"
              f"resume with: {resume_command}", file=sys.stderr)
        return 130
    print(summary)
    if args.figures:
        from wrt_drake.app.figures_cmd import draw_and_report
        draw_and_report(args.out)
    return 1 if outcome.errors else 0
