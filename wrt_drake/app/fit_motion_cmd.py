"""``wrt-drake fit-motion RUN_DIR...``: fit each object's stay/bump transition model to campaign records.

The fit and its rules are :mod:`wrt_drake.belief.motion_fit`'s; this command reads the campaign folders, splits
each object's trials into a fit and a held-out set, fits, prints a table, and writes the parameters
(``--write-objects``: ``models/motion/NAME.yaml`` beside the object, see :mod:`wrt_drake.objects.motion`;
``--out FILE``: one YAML file with every object's, to look at first).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from pathlib import Path

import yaml

from wrt_drake.app.option_types import SEED, Bounded

DESCRIPTION = """\
Fit the transition model Pr(w' | w, a) of the belief, the mixture of staying put and being bumped that the
estimator applies after every information or goal action that felt a contact, to what the objects really did
in the campaign folders RUN_DIR... (each holding results.jsonl): for every such step, the object's true pose
before and after and the contacts the estimator was given.

Per object, by maximum likelihood (EM): p_bump, sigma_stay, sigma_bump (d_p metres: 1 cm ~ 0.1 rad), and the
bump's force and torque gains when a likelihood-ratio test says the data support them. With --by wrt or
--by contact, a WRT (or contact type: arm / fingers) with at least 30 contact steps gets its own model; smaller
groups use the object's; an object with fewer than 30 keeps the fixed model.

Each object's trials are split (seeded, by trial) into a fit set and a held-out set (--held-out); the table
gives the held-out mean log-likelihood per contact step of the true poses, fitted model against the fixed
BumpModel() of today, and how often steps without contact (where the model says the object stays) moved it.

--poses map fits from the estimator's own MAP poses instead (the pose each action was instantiated at, and the
next decision's): what a real robot, which records no true pose, can do. It is still judged on true poses.

--write-objects writes models/motion/NAME.yaml for each object whose fitted model beats the fixed one on the
held-out steps (all fitted objects with --held-out 0); the object's estimator uses it from then on. Delete the
file to go back to the fixed model. Files are written atomically, and only once every object has been fitted.
Exit status 0 on success, 2 on bad input (no records, an object without records, a folder without results)."""

EPILOG = """\
examples:
  wrt-drake fit-motion runs/s23_motion                      the table only
  wrt-drake fit-motion runs/a runs/b --by wrt --write-objects   fit per WRT and write models/motion/*.yaml
  wrt-drake fit-motion runs/a --objects box --out box_motion.yaml   one object, to a file to look at
  wrt-drake fit-motion runs/a --poses map                   the fit a real robot could make (MAP poses)

a new object: add models/objects/NAME.yaml (and models/wrts/NAME.yaml), run a campaign with it, e.g.
  wrt-drake experiment --objects NAME --uncertainty low high --strategies rrg-goal rrg-info:2 --trials 10 \\
      --out runs/NAME_motion
then `wrt-drake fit-motion runs/NAME_motion --objects NAME --write-objects`."""


class FitMotionUsageError(ValueError):
    """Bad input to the command (exit status 2)."""


def add_parser(commands) -> argparse.ArgumentParser:
    parser = commands.add_parser("fit-motion", help="fit each object's bump model to campaign records",
                                 description=DESCRIPTION, epilog=EPILOG,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="campaign folders (each with results.jsonl)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--out", metavar="FILE", help="write every object's fitted parameters to this YAML file")
    where.add_argument("--write-objects", action="store_true",
                       help="write models/motion/NAME.yaml for every object whose fit beats the fixed model")
    parser.add_argument("--by", choices=("wrt", "contact", "object"), default="wrt",
                        help="groups with a model of their own: per WRT (default), per contact type, or none")
    parser.add_argument("--held-out", type=Bounded(float, 0.0, 1.0, high_open=True), default=0.3, metavar="F",
                        help="fraction of each object's trials held out to judge the fit, in [0, 1) (default 0.3)")
    parser.add_argument("--seed", type=SEED, default=0, metavar="S", help="seed of the fit / held-out split (default 0)")
    parser.add_argument("--poses", choices=("true", "map"), default="true",
                        help="fit from the true poses (default) or from the estimator's MAP poses")
    parser.add_argument("--objects", nargs="+", metavar="NAME", help="fit only these objects")
    parser.add_argument("--json", action="store_true", help="print the results as JSON instead of a table")
    return parser


def read_run_dirs(run_dirs) -> list[dict]:
    """Every usable record of the folders (errors skipped); bad folders raise :class:`FitMotionUsageError`."""
    from wrt_drake.experiments.results import read_results, results_path

    records = []
    for run_dir in run_dirs:
        path = results_path(run_dir)
        if not Path(run_dir).is_dir():
            raise FitMotionUsageError(f"{run_dir}: no such folder")
        if not path.is_file():
            raise FitMotionUsageError(f"{run_dir}: not a campaign folder (no {path.name})")
        found = read_results(path)
        for problem in found.problems():
            print(f"wrt-drake fit-motion: {path}: {problem}", file=sys.stderr)
        if not found.records:
            raise FitMotionUsageError(f"{path}: holds no trial records")
        records.extend(r for r in found.records if r.get("status") != "error")
    return records


def object_metric(spec):
    """The object's centre of mass (O) and pose metric (its symmetry)."""
    from wrt_drake.belief.motion_fit import PoseMetric
    from wrt_drake.objects.geometry import object_geometry

    return (object_geometry(spec).center_of_mass,
            PoseMetric.for_symmetry(spec.rotational_symmetry, spec.symmetry_order))


def fit_all(records: list[dict], by: str, held_out: float, seed: int, source: str, objects=None) -> list:
    """The :class:`~wrt_drake.belief.motion_fit.ObjectFit` of every object of ``records`` (or of ``objects``)
    and the re-orientation report, with the bundled specs: ``[(spec, fit, reorientations)]``."""
    from wrt_drake.belief.motion_fit import (fit_object, pose_changes, record_steps, reorientation_motion,
                                             split_trials)
    from wrt_drake.objects.spec import load_object

    by_object = defaultdict(list)
    for record in records:
        by_object[record["object"]].append(record)
    names = sorted(by_object) if objects is None else list(dict.fromkeys(objects))
    missing = [name for name in names if name not in by_object]
    if missing:
        raise FitMotionUsageError(f"no records of {', '.join(missing)} in the folders "
                                  f"(they hold {', '.join(sorted(by_object))})")
    results = []
    for name in names:
        spec = load_object(name)
        found = [record_steps(r) for r in by_object[name]]
        steps = [s for f in found for s in f.steps]
        if not steps:
            old = sum(f.without_contacts_record for f in found)
            why = (f"its {old} steps were recorded without their contacts (records older than the contact record;"
                   " run a new campaign)") if old else "no information or goal step with true poses"
            raise FitMotionUsageError(f"{name}: nothing to fit: {why}")
        fit_ids, held_ids = split_trials([r["trial_id"] for r in by_object[name]], held_out, seed, name)
        com_O, metric = object_metric(spec)
        fit = fit_object(name, [s for s in steps if s.trial_id in fit_ids], [s for s in steps if s.trial_id in held_ids],
                         com_O, metric, by=by, source=source)
        reorient = reorientation_motion([pair for f in found for pair in f.reorientations])
        reorient["between_actions"] = pose_changes([pair for f in found for pair in f.between], metric)
        results.append((spec, fit, reorient))
    return results


def _parameters(model) -> dict:
    return {"p_bump": round(model.p_bump, 6), "sigma_stay": round(model.sigma_stay, 7),
            "sigma_bump": round(model.sigma_bump, 7), "metres_per_unit_force": round(model.metres_per_unit_force, 7),
            "radians_per_unit_torque": round(model.radians_per_unit_torque, 6)}


def _number(value):
    return None if value is None or not math.isfinite(value) else round(float(value), 4)


def motion_document(fit, run_dirs, held_out: float, seed: int) -> dict:
    """The motion file's document of one fitted object (schema: :mod:`wrt_drake.objects.motion`)."""
    from wrt_drake.experiments.trial import code_version

    document = {"object": fit.object, "by": fit.by, "default": _parameters(fit.object_fit.model)}
    if fit.group_fits:
        document["groups"] = {key: _parameters(g.model) for key, g in fit.group_fits.items()}
    document["fit"] = {
        "command": "wrt-drake fit-motion", "runs": [str(d) for d in run_dirs], "poses": fit.source,
        "held_out": held_out, "seed": seed, "fit_trials": fit.fit_trials, "held_out_trials": fit.held_out_trials,
        "fit_steps": fit.fit_steps, "held_out_steps": fit.held_out_steps,
        "held_out_mean_log_likelihood": {"fitted": _number(fit.held_out_fitted), "fixed": _number(fit.held_out_fixed)},
        "gains_fitted": fit.object_fit.gains_fitted, "code": code_version()}
    return document


def _changes(changes) -> dict:
    return {"steps": changes.steps, "moved_over_1mm": changes.moved, "median_dp_m": _number(changes.median_m),
            "p90_dp_m": _number(changes.p90_m), "max_dp_m": _number(changes.max_m)}


def summary(spec, fit, reorient) -> dict:
    """One object's row of the report (JSON-ready)."""
    row = {"object": fit.object, "fit_trials": fit.fit_trials, "held_out_trials": fit.held_out_trials,
           "fit_steps": fit.fit_steps, "held_out_steps": fit.held_out_steps, "groups": fit.group_sizes,
           "model": None if fit.object_fit is None else _parameters(fit.object_fit.model),
           "gains_fitted": None if fit.object_fit is None else fit.object_fit.gains_fitted,
           "group_models": {key: _parameters(g.model) for key, g in fit.group_fits.items()},
           "held_out_mean_log_likelihood": {"fitted": _number(fit.held_out_fitted),
                                            "object_model": _number(fit.held_out_object),
                                            "fixed": _number(fit.held_out_fixed)},
           "beats_fixed": fit.beats_fixed,
           "steps_without_contact": _changes(fit.free),
           "reorientation_steps": reorient["steps"],
           "between_actions": _changes(reorient["between_actions"])}
    return row


def print_table(rows: list[dict], source: str, by: str) -> None:
    print(f"fit-motion: poses {source}, groups by {by}; held-out mean log-likelihood per contact step (nats)")
    header = (f"{'object':<14} {'trials':>7} {'steps':>7} {'p_bump':>6} {'s_stay':>7} {'s_bump':>7} {'g_F':>7} "
              f"{'g_tau':>6} {'own':>4} {'fitted':>7} {'fixed':>7} {'gain':>6}  no-contact moved")
    print(header)
    print("-" * len(header))
    for row in rows:
        model, ll = row["model"], row["held_out_mean_log_likelihood"]
        free = row["steps_without_contact"]
        trials = f"{row['fit_trials']}/{row['held_out_trials']}"
        steps = f"{row['fit_steps']}/{row['held_out_steps']}"
        moved = f"{free['moved_over_1mm']}/{free['steps']}" + (
            f" (p90 {1000 * free['p90_dp_m']:.1f} mm)" if free["steps"] else "")
        between = row["between_actions"]
        moved += f"; between {between['moved_over_1mm']}/{between['steps']}" + (
            f" (p90 {1000 * between['p90_dp_m']:.1f} mm)" if between["steps"] else "")
        if model is None:
            print(f"{row['object']:<14} {trials:>7} {steps:>7} {'(too few steps: fixed model)':>46} "
                  f"{'':>7} {ll['fixed'] if ll['fixed'] is not None else float('nan'):>7.2f} {'':>6}  {moved}")
            continue
        fitted = ll["fitted"] if ll["fitted"] is not None else float("nan")
        fixed = ll["fixed"] if ll["fixed"] is not None else float("nan")
        gains = "" if row["gains_fitted"] else "*"
        print(f"{row['object']:<14} {trials:>7} {steps:>7} {model['p_bump']:>6.3f} "
              f"{1000 * model['sigma_stay']:>5.2f}mm {1000 * model['sigma_bump']:>5.2f}mm "
              f"{1000 * model['metres_per_unit_force']:>5.1f}mm {model['radians_per_unit_torque']:>5.2f}{gains} "
              f"{len(row['group_models']):>4} {fitted:>7.2f} {fixed:>7.2f} {fitted - fixed:>+6.2f}  {moved}")
    print("trials and steps: fit/held-out; own: groups with their own model; * gains kept at today's "
          "(not supported by the data); no-contact moved: steps without contact that moved the object > 1 mm; "
          "between: how often it moved > 1 mm between two actions (no model covers that)")


def main(args) -> int:
    from wrt_drake.belief.motion_fit import MotionFitError
    from wrt_drake.cache import atomic_write_text
    from wrt_drake.objects.motion import motion_path

    try:
        records = read_run_dirs(args.run_dirs)
        results = fit_all(records, args.by, args.held_out, args.seed, args.poses, args.objects)
    except (FitMotionUsageError, MotionFitError) as error:
        print(f"wrt-drake fit-motion: error: {error}", file=sys.stderr)
        return 2
    rows = [summary(spec, fit, reorient) for spec, fit, reorient in results]
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print_table(rows, args.poses, args.by)
    documents = {fit.object: motion_document(fit, args.run_dirs, args.held_out, args.seed)
                 for _, fit, _ in results if fit.object_fit is not None}
    if args.out:
        atomic_write_text(Path(args.out), yaml.safe_dump(documents, sort_keys=False))
        print(f"wrote {args.out} ({len(documents)} objects)", file=sys.stderr)
    if args.write_objects:
        judged = args.held_out > 0
        for spec, fit, _ in results:
            if fit.object not in documents:
                continue
            if judged and not fit.beats_fixed:
                print(f"{fit.object}: the fit does not beat the fixed model on held-out steps; not written",
                      file=sys.stderr)
                continue
            path = motion_path(spec.source, spec.name)
            text = (f"# {spec.name}'s stay/bump transition model, fitted by `wrt-drake fit-motion` "
                    "(see wrt_drake/objects/motion.py)\n" + yaml.safe_dump(documents[fit.object], sort_keys=False))
            atomic_write_text(path, text)
            print(f"wrote {path}", file=sys.stderr)
    return 0
