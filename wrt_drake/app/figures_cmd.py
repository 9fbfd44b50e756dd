"""``wrt-drake figures DIR``: the paper's Fig. 4-6 and the action-selection timing from a campaign folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DESCRIPTION = """\
Draw the charts of a campaign from DIR/results.jsonl into DIR/figures (or --into), as PNG files:
  success_<level>.png          Fig. 4 (low) / Fig. 5 (high): success rate per object and strategy
  tradeoff_<object>_<level>.png  Fig. 6: average number of actions against actual success per target
  selection_time.png           time to choose the first action against search depth
  reliability.png              reliability diagram: measured against predicted success (1 - risk) of the
                               final grasps per bin, 90% intervals and n, a panel per robot
  bumps.png                    how often probes moved each object, against the transition model
  summary.json                 the tables plotted
  summary.md                   the tables in Markdown, and the paper's claims judged on them (met: on the
                               claimed side of the bar; short: not, but the 90% interval reaches it;
                               missed: the whole interval is on the wrong side); the calibration table
                               (every bin with >= 50 grasps within 5 points?), the episodes ending at the
                               action cap, and Fig. 6's claims by a permutation test on mean actions
It also prints the planner's prediction error: over every step a lookahead search chose, the risk the estimator
reported after the action minus the risk the search predicted for it (bias and mean absolute error, overall
and per object; records made before steps carried predicted_risk have none).
Success rates carry two-sided 90% Clopper-Pearson (exact binomial) confidence intervals. The figures can be
drawn at any time, also while the campaign is still running. A folder with no results.jsonl but a
trials.csv.gz (a committed campaign) is drawn from that table: all but selection_time.png and bumps.png."""

EPILOG = """\
examples:
  wrt-drake figures runs/quick
  wrt-drake figures runs/fig6 --into paper/figures"""


def add_parser(commands) -> argparse.ArgumentParser:
    parser = commands.add_parser("figures", help="draw the Fig. 4-6 charts of a campaign folder as PNG files",
                                 description=DESCRIPTION, epilog=EPILOG,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dir", metavar="DIR", help="a campaign folder (holding results.jsonl)")
    parser.add_argument("--into", metavar="FOLDER", help="where to write the figures (default DIR/figures)")
    return parser


def draw_and_report(out_dir, into=None, out=None) -> dict:
    """Draw the figures and print the success table and the files written."""
    from wrt_drake.experiments.calibration import calibration_verdict
    from wrt_drake.experiments.figures import make_figures
    from wrt_drake.experiments.paper_bar import check_success_claims
    from wrt_drake.experiments.prediction import prediction_error_of, prediction_lines
    from wrt_drake.experiments.results import results_path

    out = out or sys.stdout
    made = make_figures(out_dir, into)
    for problem in made["problems"]:
        print(f"results.jsonl: {problem}", file=sys.stderr)
    tables = made["tables"]
    print(f"success rates ({tables['interval']} interval):", file=out)
    for row in tables["success"]:
        print(f"  {row['uncertainty']:<5} {row['object']:<14} {row['strategy']:<20} {row['successes']:>4}/"
              f"{row['trials']:<4} {100 * row['success_rate']:5.1f}%  [{100 * row['lower']:5.1f}, "
              f"{100 * row['upper']:5.1f}]  {row['mean_actions']:.2f} actions", file=out)
    for row in tables["selection_time"]:
        print(f"  first-action selection: {row['policy']} D={row['depth']}: median {row['first_median_s']:.3f} s "
              f"over {row['episodes']} episode(s)", file=out)
    if results_path(Path(out_dir)).exists():  # a committed folder's trial table has no per-step predictions
        for line in prediction_lines(prediction_error_of([out_dir])):
            print(f"  {line}", file=out)
    for check in check_success_claims(tables["success"]):
        claim, counts = check["claim"], check["counts"]
        off = [f"{e['object']} ({e['verdict']}, {100 * e['success_rate']:.1f}%)" for e in check["objects"]
               if e["verdict"] != "met"]
        print(f"  paper: {claim.level} {claim.strategy} {'>=' if claim.above else '<='} {100 * claim.bar:.0f}%: "
              f"{counts['met']} of {len(check['objects'])} objects met" + (f"; not: {', '.join(off)}" if off else ""),
              file=out)
    for robot, v in calibration_verdict(tables["reliability"]).items():
        worst = "" if v["max_difference"] is None else f", largest difference {100 * v['max_difference']:.1f} points"
        print(f"  calibration ({robot}, {v['grasps']} final grasps): {v['passed']} of {v['judged']} bins with "
              f">= 50 grasps within 5 points{worst}", file=out)
    for check in tables["fig6_tests"]:
        print(f"  Fig. 6: {check['a']} against {check['b']}: {check['difference']:+.2f} actions, "
              f"p = {check['p_value']:.4f}: {check['verdict']}", file=out)
    for path in made["files"]:
        print(f"wrote {path}", file=out)
    return made


def main(args) -> int:
    try:
        draw_and_report(args.dir, args.into)
    except (FileNotFoundError, ValueError) as error:
        print(f"wrt-drake figures: error: {error}", file=sys.stderr)
        return 2
    return 0
