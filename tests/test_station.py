"""The simulated station end to end: Drake physics, tactile sensing from contact results, WRT execution."""

import base64
import json
import re

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.cli import main as cli_main
from wrt_drake.objects.spec import list_objects, load_object
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.station_runner import StationRunner, execute_wrt
from wrt_drake.task.observation import ARM_ASPECT
from wrt_drake.task.wrt import INFO, WorldRelativeTrajectory

#: The fingertip sensor's stated location sigma in the observation model (paper, section IV-A): 0.5 cm.
FINGERTIP_SIGMA_M = 0.005


def _scenario(robot="floating", obj="can", offset=(0.0, 0.0, 0.0), **extra):
    return scenario_from_dict({"robot": robot, "object": obj,
                               "true_pose": {"x_m": offset[0], "y_m": offset[1], "theta_deg": offset[2]},
                               **extra})


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["floating", "wam"])
@pytest.mark.parametrize("obj", list_objects())
def test_goal_wrt_at_the_true_pose_succeeds(robot, obj):
    run = execute_wrt(_scenario(robot, obj))
    assert run.status == "done", run.message
    assert run.in_goal_region, f"grasp error {run.grasp_error}"
    assert run.lifted, "the object did not stay in the hand when lifted"


@pytest.mark.slow
@pytest.mark.parametrize("obj, offset, contact_model", [
    ("box", (0.03, 0.0, 0.0), "point"), ("box", (0.0, 0.03, 0.0), "point"),
    ("can", (0.03, 0.0, 0.0), "point"), ("can", (0.0, 0.03, 0.0), "point"),
    ("can", (0.03, 0.0, 0.0), "hydroelastic_with_fallback")])
def test_offset_contacts_lie_on_the_true_surface(obj, offset, contact_model):
    """With the object 3 cm off its estimate, every fingertip reading lies on the object's surface at its
    true pose, within the fingertip sensor's stated sigma (point and hydroelastic contact alike)."""
    runner = StationRunner(_scenario("floating", obj, offset, plant={"contact_model": contact_model}),
                           record_object_trace=True)
    run = runner.execute(runner.station.goal_wrt(), runner.station.X_WO_nominal, lift=False)
    assert run.status == "done", run.message
    readings = [c for c in run.observation.contacts if c.kind == "fingertip_ft"]
    assert readings, "no fingertip felt the object"
    points_O = []
    for contact in readings:   # the object may move while the fingers close: use its pose at the reading
        X_OW = poses.invert(runner.X_WO_at(contact.time))
        points_O.append(X_OW[:3, :3] @ contact.p_W + X_OW[:3, 3])
    distance = runner.station.object_geometry.signed_distance(np.stack(points_O))
    assert np.all(np.abs(distance) < FINGERTIP_SIGMA_M), dict(zip([c.sensor for c in readings], distance))


def test_contact_on_an_unsensed_surface_does_not_stop_the_guarded_move():
    """The back of the palm (no sensor) pushes the can: the arm keeps going and the can moves."""
    runner = StationRunner(_scenario("floating", "can"))
    X_side = poses.rotation_rpy(0.0, np.pi / 2, 0.0)          # H z along +x, fingers pointing away from -x
    waypoints = np.stack([poses.transform(X_side, p) for p in
                          ([0.20, 0.0, 0.35], [0.20, 0.0, 0.06], [-0.04, 0.0, 0.06])])
    backwards = WorldRelativeTrajectory(name="back_of_palm_push", kind=INFO, X_OH=waypoints)
    run = runner.execute(backwards, runner.station.X_WO_nominal, lift=False)
    arm = run.observation.aspect(ARM_ASPECT)
    assert not arm.stopped_by_contact and arm.contacts == ()
    assert arm.X_WH_final[:3, 3] == pytest.approx(waypoints[-1][:3, 3], abs=0.01)
    pushed = run.X_WO_after[:3, 3] - run.X_WO_before[:3, 3]
    assert pushed[0] < -0.05, f"the can should have been pushed toward -x, moved {pushed}"


def test_sensor_noise_is_reproducible_from_the_seed():
    def tip_readings(seed):
        run = execute_wrt(_scenario("floating", "can", seed=seed), lift=False)
        return np.concatenate([c.p_W for c in run.observation.contacts if c.kind == "fingertip_ft"])

    first, again, other = tip_readings(3), tip_readings(3), tip_readings(4)
    assert np.array_equal(first, again)
    assert not np.allclose(first, other)


def test_a_far_offset_goal_wrt_misses_and_reports_no_contact():
    run = execute_wrt(_scenario("floating", "can", offset=(0.0, 0.25, 0.0)), lift=False)
    assert not run.observation.any_contact
    assert not run.observation.aspect(ARM_ASPECT).stopped_by_contact
    assert poses.planar_pose_from_matrix(run.X_WO_after) == pytest.approx(
        poses.planar_pose_from_matrix(run.X_WO_before), abs=1e-3)


def test_simulate_json_reports_the_episode(capsys):
    assert cli_main(["simulate", "--object", "cup", "--offset", "0.0", "0.01", "0", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    for key in ("success", "actions", "contacts", "true_pose", "wall_time_s"):
        assert key in summary
    assert summary["success"] is True and summary["actions"] == 1
    assert summary["true_pose"]["y_m"] == pytest.approx(0.01)
    assert any(name.endswith("_tip_ft") for name in summary["contacts"])


def _meshcat_commands(html: str) -> list[bytes]:
    """The Meshcat commands embedded in a StaticHtml replay (base64 msgpack)."""
    return [base64.b64decode(b) for b in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)]


def test_html_replay_is_self_contained_and_holds_the_scene(tmp_path):
    path = tmp_path / "replay.html"
    assert cli_main(["simulate", "--object", "cup", "--html", str(path)]) == 0
    html = path.read_text()
    assert "<script src=\"http" not in html            # nothing fetched from the network
    blob = b"".join(_meshcat_commands(html))
    assert b"/drake/visualizer/cup" in blob             # the object
    assert b"bhand" in blob                             # the hand
    assert b"animation" in blob                         # a replay, not a single frame


def test_an_unreachable_wrt_is_reported_not_skipped():
    runner = StationRunner(_scenario("wam", "can"))
    far = WorldRelativeTrajectory(name="far_side", kind=INFO, X_OH=np.stack([
        poses.transform(poses.rotation_rpy(0.0, -np.pi / 2, 0.0), np.array([1.0, 0.0, 0.06]))]))
    run = runner.execute(far, runner.station.X_WO_nominal, lift=False)
    assert run.status == "unreachable"
    assert "far_side" in run.message and "out of reach" in run.message
    assert run.observation is None


def _reorientation_cases():
    from wrt_drake.task.wrt import REORIENT
    from wrt_drake.task.wrt_library import wrt_set

    for robot in ("floating", "wam"):
        for obj in ("power_drill", "brita_pitcher"):
            for wrt in wrt_set(load_object(obj), robot=robot):
                if wrt.kind == REORIENT:
                    yield robot, obj, wrt.name


@pytest.mark.slow
@pytest.mark.parametrize("robot, obj, wrt_name", list(_reorientation_cases()))
def test_a_reorientation_wrt_turns_the_object_by_its_angle(robot, obj, wrt_name):
    """Each robot's own re-orientation WRTs (the WAM's reach their grasp from higher up)."""
    from wrt_drake.task.wrt_library import wrt_set

    runner = StationRunner(_scenario(robot, obj))
    wrt = next(w for w in wrt_set(runner.station.object_spec, runner.station.object_geometry, robot)
               if w.name == wrt_name)
    run = runner.execute(wrt, runner.station.X_WO_nominal, lift=False)
    assert run.status == "done", run.message
    before, after = (poses.planar_pose_from_matrix(X) for X in (run.X_WO_before, run.X_WO_after))
    turned = (after[2] - before[2] + np.pi) % (2 * np.pi) - np.pi
    assert turned == pytest.approx(wrt.reorientation_angle, abs=np.deg2rad(5.0))
    assert run.X_WO_after[2, 2] > np.cos(np.deg2rad(5.0))            # still standing
    assert np.linalg.norm(after[:2] - before[:2]) < 0.02              # turned about its centre of mass, in place


def test_opening_fingers_that_closed_past_the_object_do_not_bat_it_away():
    # The can 7 cm off to +y: the goal probe's F1 and F2 close fully past it while F3 stops on it. Opening them
    # at the motors' speed before the retreat leaves the can standing where it was (a step command swung
    # their backs into it and threw it off the table).
    from wrt_drake.task.wrt_library import wrt_set

    runner = StationRunner(_scenario("floating", "can", offset=(0.042, 0.068, 34.4)))
    wrts = {w.name: w for w in wrt_set(runner.station.object_spec, runner.station.object_geometry)}
    probe = runner.execute(wrts["goal"], runner.station.X_WO_nominal)
    felt = {c.sensor for aspect in probe.observation.aspects for c in aspect.contacts}
    assert felt == {"f3_tip_ft"}                                      # F1 and F2 closed past the can
    after_probe = runner.X_WO()
    runner.execute(wrts["side_touch_minus_y"], poses.planar_pose_matrix(0.039, 0.068, 0.0))
    X_WO = runner.X_WO()
    assert X_WO[2, 2] > np.cos(np.deg2rad(5.0))                       # still standing
    assert np.linalg.norm(X_WO[:2, 3] - after_probe[:2, 3]) < 0.01


def test_the_simulated_station_implements_the_station_protocol_with_its_plant_as_the_truth():
    from pydrake.systems.analysis import Simulator

    from wrt_drake.systems.station import build_station
    from wrt_drake.systems.station_interface import Station

    station = build_station(_scenario("floating", "can", offset=(0.02, -0.01, 30.0)))
    assert isinstance(station, Station) and station.has_scene_graph
    assert station.diagram.HasOutputPort("query_object")          # what has_scene_graph promises the visualiser
    simulator = Simulator(station.diagram)
    assert station.wrap_simulator(simulator) is simulator           # nothing else to advance
    context = simulator.get_context()
    np.testing.assert_allclose(station.X_WO(context), poses.planar_pose_matrix(0.02, -0.01, np.deg2rad(30.0)),
                               atol=1e-12)
    np.testing.assert_allclose(station.X_WH(context), station.kinematics.hand_pose(station.kinematics.q_start),
                               atol=1e-9)
    np.testing.assert_array_equal(station.X_WO_nominal, np.eye(4))
    assert station.goal_wrt().name == "goal"


def test_a_runner_on_a_hardware_scenario_without_a_station_is_refused():
    with pytest.raises(ValueError, match=r"hardware scenario \(hardware: true\) runs on the station the caller"):
        StationRunner(_scenario(hardware=True, lcm_url="memq://test_refused"))


def test_simulate_refuses_a_hardware_scenario_naming_the_command_to_use(capsys):
    assert cli_main(["simulate", "--scenario", "hardware_floating_can"]) == 2
    err = capsys.readouterr().err
    assert "the scenario says hardware: true" in err and "use `wrt-drake run`" in err


def test_a_runner_no_longer_used_is_freed_with_its_station():
    """The simulator holds the runner's monitor; a monitor holding the runner strongly made a cycle through
    C++ that Python's collector cannot see, so every station built in a process stayed alive (about 10 MB
    each: a success map of 729 grasps grew to 7 GB)."""
    import gc
    import weakref

    runner = StationRunner(_scenario("floating", "can"))
    result = runner.execute(runner.station.goal_wrt(), runner.station.X_WO_nominal, lift=False)
    assert result.observation is not None and result.observation.contacts, "the goal WRT touches the can"
    runner_ref, station_ref = weakref.ref(runner), weakref.ref(runner.station)
    del runner, result
    gc.collect()
    assert runner_ref() is None
    assert station_ref() is None
