"""Bad numbers are refused where they enter: on the command line (exit status 2, a message naming the option,
no traceback, no file written) and in scenario files (a ConfigError naming the file and the key).

The command-line sweep is generated from the argparse parsers themselves, so an option added later is swept
too: every option of every command whose value is a number gets NaN, infinities, a negative and a huge value.
"""

import argparse
import dataclasses
import subprocess
import sys
import typing
from argparse import Namespace
from pathlib import Path

import pytest
import yaml

from wrt_drake.app.option_types import Bounded
from wrt_drake.app.scenario_options import scenario_from_args
from wrt_drake.cli import build_parser
from wrt_drake.cli import main as cli_main
from wrt_drake.scenario import Scenario, load_scenario
from wrt_drake.typed_yaml import ConfigError

#: Options whose values may be negative (their negative bad value is a huge one).
SIGNED_OPTIONS = {("simulate", "--offset"), ("reach", "--wam-base")}
#: What each command needs besides the swept option to get as far as reading it ({tmp}: the test's folder).
REQUIRED = {"calibrate-goal": ["--object", "box"], "diagnose": ["--object", "box"],
            "diagram": ["--out", "{tmp}/diagram.svg"], "experiment": ["--out", "{tmp}/campaign"],
            "fit-motion": ["{tmp}/run"]}
BAD_FLOATS = ["nan", "inf", "-inf", "-1e12", "1e12"]
BAD_INTS = ["nan", "inf", "1.5", "-1000000000000", "1" + "0" * 20]


def _commands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(subparsers.choices)


def _is_number(kind) -> bool:
    return kind in (int, float) or isinstance(kind, Bounded)


def _kind(action) -> type:
    return action.type.kind if isinstance(action.type, Bounded) else action.type


def numeric_options():
    """``(command, option, action)`` for every option of every command (and of ``wrt-drake`` itself) that
    takes a number."""
    parser = build_parser()
    found = [("", a.option_strings[-1], a) for a in parser._actions if a.option_strings and _is_number(a.type)]
    for name, sub in _commands(parser).items():
        found += [(name, a.option_strings[-1], a) for a in sub._actions if a.option_strings and _is_number(a.type)]
    return found


def sweep():
    cases = []
    for command, option, action in numeric_options():
        values = list(BAD_INTS if _kind(action) is int else BAD_FLOATS)
        if (command, option) not in SIGNED_OPTIONS:
            values.append("-1")
        width = action.nargs if isinstance(action.nargs, int) else 1
        valid = [str(v) for v in action.default] if isinstance(action.default, (tuple, list)) else ["0"] * width
        for position in range(width):
            for value in values:
                given = valid[:position] + [value] + valid[position + 1:]
                cases.append(pytest.param(command, option, given, id=f"{command}{option}[{position}]={value}"))
    return cases


def test_the_sweep_covers_every_command_and_every_numeric_option_is_range_checked():
    options = numeric_options()
    assert {c for c, _, _ in options} >= {"simulate", "calibrate-goal", "diagnose", "diagram", "experiment", "run",
                                          "sim-driver"}
    assert ("simulate", "--offset") in {(c, o) for c, o, _ in options}
    unchecked = [(c, o) for c, o, a in options if not isinstance(a.type, Bounded)]
    assert unchecked == [], f"numeric options without a domain (plain int/float): {unchecked}"


@pytest.mark.parametrize("command, option, values", sweep())
def test_a_bad_number_exits_2_naming_the_option_and_writes_nothing(tmp_path, monkeypatch, capsys, command,
                                                                   option, values):
    monkeypatch.chdir(tmp_path)
    argv = [command] + [a.replace("{tmp}", str(tmp_path)) for a in REQUIRED.get(command, [])] + [option, *values]
    try:
        code = cli_main(argv)
    except SystemExit as exit_:    # argparse's parser.error
        code = exit_.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert option in err and "error" in err, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == [], "a refused command wrote a file"


@pytest.mark.parametrize("values, words", [(["nan", "0", "0"], "must be a finite number"),
                                           (["5", "0", "0"], "x offset 5 m is outside the initial belief's grid")])
def test_the_reported_offsets_end_in_a_message_not_a_drake_traceback(tmp_path, values, words):
    done = subprocess.run([sys.executable, "-m", "wrt_drake.cli", "simulate", "--offset", *values, "--html",
                           str(tmp_path / "replay.html")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "argument --offset" in done.stderr and words in done.stderr
    assert "Traceback" not in done.stderr and done.stdout == ""
    assert list(tmp_path.iterdir()) == []


def _args(**given):
    base = dict(scenario=None, object=None, object_file=None, robot=None, seed=None, uncertainty=None, offset=None)
    return Namespace(**(base | given))


def test_an_offset_on_the_edge_of_the_grid_is_accepted_and_one_beyond_it_refused():
    # Low uncertainty: sigma 1 cm, 1 cm, 3 deg; the grid spans 3 sigma each way.
    scenario = scenario_from_args(_args(offset=[0.03, -0.03, -9.0]))
    assert scenario.true_pose.x_m == pytest.approx(0.03) and scenario.true_pose.theta_deg == pytest.approx(-9.0)
    for offset, words in [([0.031, 0, 0], "x offset 0.031 m"), ([0, -0.031, 0], "y offset -0.031 m"),
                          ([0, 0, 9.5], "theta offset 9.5 deg")]:
        with pytest.raises(ConfigError, match=f"argument --offset: {words} is outside the initial belief's grid"):
            scenario_from_args(_args(offset=offset))
    # High uncertainty: 5 cm, 5 cm, 30 deg.
    assert scenario_from_args(_args(offset=[0.15, 0.0, 90.0], uncertainty="high")).true_pose.y_m == 0.0
    with pytest.raises(ConfigError, match="theta offset 91 deg"):
        scenario_from_args(_args(offset=[0.0, 0.0, 91.0], uncertainty="high"))


def test_an_offset_off_the_table_is_refused(tmp_path):
    # The table top spans x in [-0.55, 0.65] m; a nominal pose at its edge, the grid reaching past it.
    path = tmp_path / "edge.yaml"
    path.write_text("nominal_pose: {x_m: 0.64}\nbelief: {uncertainty: high}\n")
    assert scenario_from_args(_args(scenario=str(path), offset=[0.01, 0, 0])).true_pose.x_m == pytest.approx(0.65)
    with pytest.raises(ConfigError, match=r"argument --offset: x = 0.69 m is off the table top \(-0.55 to 0.65 m\)"):
        scenario_from_args(_args(scenario=str(path), offset=[0.05, 0, 0]))


def test_a_scenario_true_pose_outside_the_grid_of_a_command_line_uncertainty_names_both():
    with pytest.raises(ConfigError, match=r"floating_box_hydroelastic.yaml with --uncertainty none: true_pose.y_m: "
                                          r"y offset 0.01 m is outside"):
        scenario_from_args(_args(scenario="floating_box_hydroelastic.yaml", uncertainty="none"))


# ---- scenario files ------------------------------------------------------------------------------------------

#: Scenario keys whose values may be negative.
SIGNED_KEYS = {"nominal_pose.x_m", "nominal_pose.y_m", "nominal_pose.theta_deg", "true_pose.x_m", "true_pose.y_m",
               "true_pose.theta_deg", "wam_base[0]", "wam_base[1]", "wam_base[2]"}
#: Keys whose huge values must be refused too (poses: off the table, or more than a turn; seeds: past int64).
HUGE = {"nominal_pose.x_m": 1e12, "nominal_pose.y_m": 1e12, "nominal_pose.theta_deg": 1e12, "true_pose.x_m": 1e12,
        "true_pose.y_m": 1e12, "true_pose.theta_deg": 1e12, "seed": 10 ** 20}


def _strip(tp):
    while typing.get_origin(tp) is typing.Annotated:
        tp = typing.get_args(tp)[0]
    if typing.get_origin(tp) in (typing.Union, getattr(__import__("types"), "UnionType")):
        options = [a for a in typing.get_args(tp) if a is not type(None)]
        tp = options[0] if len(options) == 1 else tp
    while typing.get_origin(tp) is typing.Annotated:
        tp = typing.get_args(tp)[0]
    return tp


def numeric_keys(schema=Scenario, prefix=""):
    """``(key path, [keys...], kind)`` of every number a scenario file can hold."""
    hints = typing.get_type_hints(schema, include_extras=True)
    for f in dataclasses.fields(schema):
        if not f.init or not f.metadata.get("yaml", True):
            continue
        tp, path = _strip(hints[f.name]), f"{prefix}{f.name}"
        if dataclasses.is_dataclass(tp):
            yield from numeric_keys(tp, path + ".")
        elif tp in (int, float):
            yield path, tp
        elif typing.get_origin(tp) is tuple:
            for i, item in enumerate(typing.get_args(tp)):
                if _strip(item) in (int, float):
                    yield f"{path}[{i}]", _strip(item)


def _document(key: str, value) -> dict:
    """A scenario mapping with ``value`` at ``key`` (``a.b`` or ``a[i]``; other items of a list valid)."""
    head, _, index = key.partition("[")
    parts = head.split(".")
    if index:
        default = getattr(Scenario(), parts[0]) if len(parts) == 1 else getattr(getattr(Scenario(), parts[0]),
                                                                                  parts[1])
        items = list(default)
        items[int(index.rstrip("]"))] = value
        value = items
    data: dict = {}
    node = data
    for part in parts[:-1]:
        node = node.setdefault(part, {})
    node[parts[-1]] = value
    return data


def yaml_sweep():
    cases = []
    for key, kind in numeric_keys():
        values = [float("nan"), float("inf"), float("-inf")]
        if key not in SIGNED_KEYS:
            values.append(-1 if kind is int else -0.01)
        if key in HUGE:
            values.append(HUGE[key])
        cases += [pytest.param(key, v, id=f"{key}={v}") for v in values]
    return cases


def test_the_yaml_sweep_reaches_every_section():
    keys = {key for key, _ in numeric_keys()}
    for expected in ("plant.time_step", "sensors.period_s", "execution.timeout_s", "belief.num_sigma",
                     "belief.shape[2]", "lcm_interface.hand_velocity_limit_rad_s", "true_pose.x_m", "seed"):
        assert expected in keys


@pytest.mark.parametrize("key, value", yaml_sweep())
def test_a_bad_number_in_a_scenario_file_is_refused_naming_the_key(tmp_path, key, value):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(_document(key, value)))
    with pytest.raises(ConfigError) as error:
        load_scenario(path)
    assert str(error.value).startswith(f"bad.yaml: {key}: "), str(error.value)


@pytest.mark.parametrize("text, message", [
    ("plant: {time_step: .nan}", "bad.yaml: plant.time_step: must be finite, got nan"),
    ("execution: {timeout_s: .inf}", "bad.yaml: execution.timeout_s: must be finite, got inf"),
    ("belief: {shape: [31, 0, 25]}", "bad.yaml: belief.shape[1]: must be > 0, got 0"),
    ("seed: -3", "bad.yaml: seed: must be within [0, 2^63 - 1], got -3"),
    ("true_pose: {theta_deg: 400}", "bad.yaml: true_pose.theta_deg: must be within [-360, 360], got 400.0"),
    ("nominal_pose: {y_m: 0.7}", "bad.yaml: nominal_pose.y_m: y = 0.7 m is off the table top (-0.6 to 0.6 m)"),
    ("true_pose: {x_m: 0.05}", "bad.yaml: true_pose.x_m: x offset 0.05 m is outside the initial belief's grid"),
])
def test_scenario_messages_say_what_is_wrong(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text + "\n")
    with pytest.raises(ConfigError) as error:
        load_scenario(path)
    assert str(error.value).startswith(message), str(error.value)


def test_a_true_pose_a_turn_away_is_the_same_pose_and_inside_the_grid(tmp_path):
    path = tmp_path / "turned.yaml"
    path.write_text("true_pose: {x_m: 0.01, theta_deg: 355}\n")      # -5 deg from the nominal pose
    assert load_scenario(path).true_pose.theta_deg == 355.0


def test_every_bundled_scenario_still_loads_unchanged():
    for path in sorted((Path(__file__).resolve().parents[1] / "diagrams").glob("*.yaml")):
        assert load_scenario(path).plant.time_step > 0
