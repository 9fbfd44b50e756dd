"""Scenario files: typed loading, and errors that name the problem."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wrt_drake.cli import main as cli_main
from wrt_drake.scenario import load_scenario, scenario_from_dict
from wrt_drake.typed_yaml import ConfigError

DIAGRAMS = Path(__file__).resolve().parents[1] / "diagrams"


def test_every_bundled_scenario_loads():
    files = sorted(DIAGRAMS.glob("*.yaml"))
    assert files, "diagrams/ holds no scenario"
    for path in files:
        scenario = load_scenario(path)
        assert scenario.robot in ("floating", "wam")


def test_values_are_typed_and_defaults_fill_in():
    scenario = scenario_from_dict({"robot": "wam", "plant": {"time_step": 0.001},
                                   "true_pose": {"x_m": 0.03, "theta_deg": 90}})
    assert scenario.plant.time_step == 0.001
    assert scenario.plant.contact_model == "point"
    assert scenario.true_planar_pose() == pytest.approx([0.03, 0.0, 1.5707963])


@pytest.mark.parametrize("data, fragment", [
    ({"robt": "wam"}, "robt: unknown key (did you mean 'robot'?"),
    ({"plant": {"time_stpe": 0.01}}, "plant.time_stpe: unknown key"),
    ({"plant": {"time_step": "fast"}}, "plant.time_step: expected a number"),
    ({"plant": {"time_step": -0.01}}, "plant.time_step: must be > 0"),
    ({"robot": "ur5"}, "robot: must be one of floating, wam"),
    ({"sensors": {"pad_threshold_n": True}}, "sensors.pad_threshold_n: expected a number"),
    ({"nominal_pose": [0, 0, 0]}, "nominal_pose: expected a mapping"),
])
def test_bad_scenarios_name_the_key(data, fragment):
    with pytest.raises(ConfigError) as error:
        scenario_from_dict(data, where="bad.yaml")
    assert str(error.value).startswith("bad.yaml: ")
    assert fragment in str(error.value)


def test_misspelled_key_in_a_file_fails_on_the_command_line(tmp_path, capsys):
    path = tmp_path / "typo.yaml"
    path.write_text("robot: floating\nobjcet: can\n")
    assert cli_main(["simulate", "--scenario", str(path)]) == 2
    err = capsys.readouterr().err
    assert "typo.yaml: objcet: unknown key (did you mean 'object'?" in err


def test_unknown_object_name_fails_with_the_list(capsys):
    assert cli_main(["simulate", "--object", "teapot"]) == 2
    err = capsys.readouterr().err
    assert "teapot" in err and "can" in err and "power_drill" in err


def test_broken_mesh_fails_naming_the_file(tmp_path, capsys):
    # A cube with one face missing: not watertight.
    vertices = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
    faces = [(1, 3, 2), (1, 4, 3), (5, 6, 7), (5, 7, 8), (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6),
             (3, 4, 8), (3, 8, 7)]  # the x=0 side (4, 1, 5, 8) is missing
    mesh = tmp_path / "open_box.obj"
    mesh.write_text("".join(f"v {x * 0.05} {y * 0.05} {z * 0.05}\n" for x, y, z in vertices)
                    + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))
    spec = tmp_path / "open_box.yaml"
    spec.write_text("name: open_box\ndescription: a box with a hole\nmass_kg: 0.2\n"
                    "pieces:\n  - kind: mesh\n    file: open_box.obj\n"
                    "goal_grasp:\n  xyz_m: [-0.1, 0.0, 0.03]\n  rpy_deg: [0, 90, 0]\n"
                    "  tolerance: {x_m: 0.02, y_m: 0.02, theta_deg: 10}\n")
    assert cli_main(["simulate", "--object-file", str(spec)]) == 2
    err = capsys.readouterr().err
    assert "open_box.obj" in err and "watertight" in err


def test_help_teaches_the_commands():
    out = subprocess.run([sys.executable, "-m", "wrt_drake.cli", "simulate", "--help"],
                         capture_output=True, text=True, check=True).stdout
    for option in ("--offset", "--object-file", "--robot", "--json", "--html", "--meshcat"):
        assert option in out


def test_objects_command_lists_the_ten_objects(capsys):
    assert cli_main(["objects", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    names = {row["name"] for row in rows}
    assert {"can", "cup", "tea_box", "box", "cooler", "giant_tea_cup", "brita_pitcher", "power_drill"} <= names
    assert len(names) == 10
    can = next(row for row in rows if row["name"] == "can")
    assert can["symmetric"] is True and can["goal_tolerance"]["theta_deg"] is None
    assert {row["name"]: row["symmetry_order"] for row in rows if row["symmetry_order"] > 1} == {"toblerone": 3}
    assert can["size_m"][2] == pytest.approx(0.122, abs=0.002)


def test_the_belief_section_builds_the_papers_initial_belief():
    from wrt_drake.belief.grid import initial_belief

    scenario = scenario_from_dict({"nominal_pose": {"x_m": 0.1, "y_m": -0.05, "theta_deg": 30.0},
                                   "belief": {"uncertainty": "high", "shape": [21, 19, 15]}})
    belief = initial_belief(scenario.nominal_pose.as_vector(), scenario.belief.sigma(), scenario.belief.shape,
                            scenario.belief.num_sigma)
    assert belief.grid.shape == (21, 19, 15)
    assert belief.map_pose() == pytest.approx([0.1, -0.05, np.deg2rad(30.0)], abs=1e-9)
    assert belief.grid.half_extent == pytest.approx((0.15, 0.15, np.deg2rad(90.0)))
    with pytest.raises(ConfigError, match="belief.uncertainty: must be one of low, high"):
        scenario_from_dict({"belief": {"uncertainty": "medium"}})
