"""The WRT sets: goal first, hand-written info/reorient WRTs that find the object, a strict file schema,
and execution on the Drake station (floating hand and WAM)."""

import numpy as np
import pytest

from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import list_objects, load_object, object_dir
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.station_runner import StationRunner
from wrt_drake.systems.station import start_hand_pose
from wrt_drake.task.geometric_execution import GeometricExecutor
from wrt_drake.task.observation import ARM_ASPECT
from wrt_drake.task.wrt import GOAL, INFO, REORIENT
from wrt_drake.task.wrt_library import PALM_RADIUS_M, WrtFileError, load_wrt_file, wrt_dir, wrt_set

OBJECTS = list_objects()
#: A coarser grid than the estimator's (4 mm instead of 2 mm) keeps the session's fresh cache cheap to fill;
#: contact detection only needs the sign of the distance.
SDF_SPACING_M = 0.004
OFFSETS = [(0.0, 0.0, 0.0), (0.03, 0.0, 0.0), (-0.03, 0.0, 0.0), (0.0, 0.03, 0.0), (0.0, -0.03, 0.0)]

_EXECUTORS = {}


def _executor(name_or_path):
    if name_or_path not in _EXECUTORS:
        spec = load_object(name_or_path)
        grid = signed_distance_grid(object_geometry(spec), spacing=SDF_SPACING_M)
        _EXECUTORS[name_or_path] = GeometricExecutor(grid, start_hand_pose(scenario_from_dict({})),
                                                     step=0.005, spacing=0.005)
    return _EXECUTORS[name_or_path]


def _info(name):
    return [w for w in wrt_set(load_object(name)) if w.kind == INFO]


def _palm_heights_ok(wrt):
    """Every waypoint keeps the palm disc (centre at z_H = 0.08) above the table."""
    palm_centres = wrt.X_OH[:, :3, 3] + 0.080 * wrt.X_OH[:, :3, 2]
    tilt_sin = np.linalg.norm(wrt.X_OH[:, :2, 2], axis=1)  # the disc reaches PALM_RADIUS_M * sin(tilt) down
    return np.all(palm_centres[:, 2] - PALM_RADIUS_M * tilt_sin > 0.005)


@pytest.mark.parametrize("name", OBJECTS)
def test_every_set_starts_with_the_goal_and_has_info_wrts(name):
    wrts = wrt_set(load_object(name))
    assert wrts[0].kind == GOAL and wrts[0].name == "goal"
    assert all(w.kind != GOAL for w in wrts[1:])
    assert len(_info(name)) >= 2
    assert len({w.name for w in wrts}) == len(wrts)
    for w in wrts[1:]:
        assert w.description and len(w.X_OH) >= 2
        assert _palm_heights_ok(w), f"{w.name}: the palm would meet the table"


def test_drill_has_the_fig3_set_and_reorientations_exist_where_needed():
    drill = wrt_set(load_object("power_drill"))
    assert len(drill) == 5
    names = [w.name for w in drill]
    assert names[1].startswith("info_1") and names[2].startswith("info_2")
    for name in ("power_drill", "brita_pitcher"):
        reorient = [w for w in wrt_set(load_object(name)) if w.kind == REORIENT]
        assert reorient and all(abs(w.reorientation_angle) > np.deg2rad(10) for w in reorient)
        # grasp from above: palm down, ending over the centre of mass
        com = object_geometry(load_object(name)).mesh.center_mass
        for w in reorient:
            assert w.X_OH[-1][2, 2] == pytest.approx(-1.0, abs=1e-6)
            assert np.linalg.norm(w.X_OH[-1][:2, 3] - com[:2]) < 0.01


@pytest.mark.slow
@pytest.mark.parametrize("name", OBJECTS)
def test_info_wrts_find_the_object_when_it_is_off(name):
    """Noise-free execution against the geometry: every info WRT makes a contact at the nominal pose and with
    the object 3 cm off in x or y (the sweeps find it), and the first contact is made on the final approach,
    not during the transit."""
    for wrt in _info(name):
        _assert_finds_the_object(_executor(name), wrt, OFFSETS)


def _assert_finds_the_object(executor, wrt, offsets):
    last_segment_start = wrt.X_OH[-2][:3, 3]
    end = wrt.X_OH[-1][:3, 3]
    for offset in offsets:
        observation = executor.execute(wrt, np.eye(4), offset)
        assert observation.any_contact, f"{wrt.name} at {offset}: no contact"
        arm = observation.aspect(ARM_ASPECT)
        if arm.stopped_by_contact:
            along = (arm.X_WH_final[:3, 3] - last_segment_start) @ (end - last_segment_start)
            assert along >= -1e-6, f"{wrt.name} at {offset}: first contact before the final approach"


@pytest.mark.slow
def test_default_set_of_a_user_mesh_object_makes_contacts():
    path = object_dir() / "examples" / "l_block.yaml"
    spec = load_object(path)
    assert not (wrt_dir() / f"{spec.name}.yaml").exists()
    wrts = wrt_set(spec, object_geometry(spec))
    info = [w for w in wrts if w.kind == INFO]
    assert wrts[0].kind == GOAL and len(info) >= 2
    for wrt in info:
        assert _palm_heights_ok(wrt)
        _assert_finds_the_object(_executor(path), wrt, OFFSETS)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["power_drill", "cooler"])
def test_default_sets_of_tall_objects_do_not_touch_them_in_transit(name):
    """The generated set (as for an object without a WRT file) turns the hand high above tall objects."""
    from wrt_drake.task.wrt_library import default_info_wrts

    spec = load_object(name)
    for wrt in default_info_wrts(spec, object_geometry(spec)):
        _assert_finds_the_object(_executor(name), wrt, OFFSETS[:1])


@pytest.mark.parametrize("text, key", [
    ("wrts:\n  - {name: a, kind: info, description: d, colour: red, waypoints: []}\n", "colour"),
    ("wrts:\n  - {name: a, kind: grasp, description: d, waypoints: []}\n", "kind"),
    ("wrts:\n  - {name: a, kind: info, description: d, spread_deg: 400,\n"
     "     waypoints: [{xyz_m: [0, 0, 0.3], rpy_deg: [180, 0, 0]}, {xyz_m: [0, 0, 0.2], rpy_deg: [180, 0, 0]}]}\n",
     "spread_deg"),
    ("wrts:\n  - {name: a, kind: info, description: d,\n"
     "     waypoints: [{xyz_m: [0, 0, 0.3], rpy: [180, 0, 0]}, {xyz_m: [0, 0, 0.2], rpy_deg: [180, 0, 0]}]}\n",
     "rpy"),
    ("wrts:\n  - {name: a, kind: reorient, description: d,\n"
     "     waypoints: [{xyz_m: [0, 0, 0.3], rpy_deg: [180, 0, 0]}, {xyz_m: [0, 0, 0.2], rpy_deg: [180, 0, 0]}]}\n",
     "reorientation_angle_deg"),
    ("wrt:\n  - {}\n", "wrt"),
])
def test_a_bad_wrt_file_names_the_file_and_the_key(tmp_path, text, key):
    path = tmp_path / "broken_thing.yaml"
    path.write_text(text)
    with pytest.raises(WrtFileError) as error:
        load_wrt_file(path)
    assert "broken_thing.yaml" in str(error.value) and key in str(error.value)


def test_every_bundled_wrt_file_belongs_to_an_object():
    for path in sorted(wrt_dir().glob("*.yaml")):
        assert path.stem in OBJECTS
        assert load_wrt_file(path, path.stem)


def _tilt_deg(X_WO):
    return float(np.degrees(np.arccos(np.clip(X_WO[2, 2], -1.0, 1.0))))


@pytest.mark.slow
@pytest.mark.parametrize("name", OBJECTS)
def test_info_wrts_run_on_the_floating_hand_without_upsetting_the_object(name):
    """Drake station, floating hand, object at its nominal pose: every info WRT runs to the end with a
    contact, without knocking the object over (tilt < 10 deg) or moving it more than 1 cm."""
    for wrt in _info(name):
        runner = StationRunner(scenario_from_dict({"robot": "floating", "object": name}))
        run = runner.execute(wrt, runner.station.X_WO_nominal, lift=False)
        assert run.status == "done", f"{wrt.name}: {run.message}"
        assert run.observation.any_contact, f"{wrt.name}: no contact"
        moved = np.linalg.norm(run.X_WO_after[:2, 3] - run.X_WO_before[:2, 3])
        assert moved < 0.01, f"{wrt.name} moved the {name} by {moved * 1000:.1f} mm"
        assert _tilt_deg(run.X_WO_after) < 10.0, f"{wrt.name} tipped the {name}"


@pytest.mark.slow
@pytest.mark.parametrize("name", OBJECTS)
def test_info_wrts_on_the_wam_run_or_are_reported_unreachable(name):
    """WAM: every info WRT either runs or is reported unreachable (never fails otherwise), and each object
    has at least one info WRT the WAM can execute."""
    runner = StationRunner(scenario_from_dict({"robot": "wam", "object": name}))
    executed = []
    for wrt in _info(name):
        run = runner.execute(wrt, runner.station.X_WO_nominal, lift=False)
        assert run.status in ("done", "unreachable"), f"{wrt.name}: {run.status} {run.message}"
        if run.status == "unreachable":
            assert wrt.name in run.message and run.observation is None
        else:
            assert run.observation.any_contact, f"{wrt.name}: no contact"
            executed.append(wrt.name)
    assert executed, f"no info WRT of the {name} is executable on the WAM"
