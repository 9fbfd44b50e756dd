"""The scenario options the commands share, and the scenario they describe.

``add_scenario_options(parser)`` adds ``--scenario``, ``--object``/``--object-file``, ``--robot`` and
``--seed`` (used by ``simulate``, ``diagram``, ``run`` and ``sim-driver``); ``scenario_from_args(args)``
loads the scenario file and applies the options that were given (``--object``, ``--object-file``,
``--robot``, ``--seed``, ``--uncertainty``, ``--offset``; command-line options win over the file), then
checks the poses of the result: an ``--offset`` that puts the object off the table, or outside the initial
belief's grid, is a :class:`~wrt_drake.typed_yaml.ConfigError` naming ``--offset`` (the command line turns
it into exit status 2), before anything is built.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from wrt_drake.app.option_types import SEED
from wrt_drake.scenario import (PlanarPose, Scenario, check_poses, offset_problems, table_problems)
from wrt_drake.typed_yaml import ConfigError

from wrt_drake.planning.procedures import POLICIES  # noqa: F401  (re-exported: the procedures a command runs)


def add_scenario_options(parser: argparse.ArgumentParser):
    """``--scenario FILE``, ``--object NAME`` or ``--object-file FILE``, ``--robot``, ``--seed``."""
    parser.add_argument("--scenario", metavar="FILE",
                        help="scenario YAML (a path, or a file name in diagrams/; default diagrams/floating_can.yaml)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--object", metavar="NAME", help="a bundled object (see `wrt-drake objects`)")
    which.add_argument("--object-file", metavar="FILE", help="your own object YAML (primitives or an OBJ/STL mesh)")
    parser.add_argument("--robot", choices=("wam", "floating"),
                        help="the WAM arm with the hand, or the hand alone on six gantry joints (faster)")
    parser.add_argument("--seed", type=SEED, help="seed for every random draw (sensor noise, sampled poses)")


def apply_overrides(scenario: Scenario, args) -> Scenario:
    """Command-line options win over the scenario file (the options a command does not have are skipped)."""
    changes = {}
    if getattr(args, "object", None):
        changes.update(object=args.object, object_file=None)
    if getattr(args, "object_file", None):
        changes.update(object_file=Path(args.object_file).resolve())
    if getattr(args, "robot", None):
        changes["robot"] = args.robot
    if getattr(args, "seed", None) is not None:
        changes["seed"] = args.seed
    if getattr(args, "offset", None) is not None:
        dx, dy, dtheta_deg = args.offset
        nominal = scenario.nominal_pose.as_vector()
        true = nominal + np.array([dx, dy, np.deg2rad(dtheta_deg)])
        changes["true_pose"] = PlanarPose.from_vector(true)
    if getattr(args, "uncertainty", None):
        changes["belief"] = dataclasses.replace(scenario.belief, uncertainty=args.uncertainty)
    return scenario.with_changes(**changes)


def check_offset(scenario: Scenario, offset) -> None:
    """Raise a :class:`ConfigError` naming ``--offset`` if ``offset = (dx m, dy m, dtheta deg)`` from the
    scenario's nominal pose is outside the initial belief's grid or puts the object off the table."""
    dx, dy, dtheta_deg = offset
    problems = [text for _, text in offset_problems((dx, dy, np.deg2rad(dtheta_deg)), scenario.belief)]
    x, y, _ = scenario.nominal_pose.as_vector()
    problems += [text for _, text in table_problems(x + dx, y + dy)]
    if problems:
        raise ConfigError(f"argument --offset: {problems[0]}")


def scenario_from_args(args) -> Scenario:
    """The scenario file named by ``--scenario`` with the command-line options applied, its poses checked."""
    from wrt_drake.app.common import load_cli_scenario

    loaded = load_cli_scenario(getattr(args, "scenario", None))
    scenario = apply_overrides(loaded, args)
    if getattr(args, "offset", None) is not None:
        check_offset(scenario, args.offset)
    where = Path(loaded.source).name
    if getattr(args, "uncertainty", None):
        where += f" with --uncertainty {args.uncertainty}"
    return check_poses(scenario, where)
