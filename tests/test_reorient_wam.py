"""Re-orientation on the WAM, in physics: the paper's second case (the goal WRT out of reach, so the robot grasps
the object from above, turns it about its centre of mass, lets go, and can then grasp it with the goal WRT).

Each case puts the object at a turn where the WAM (default mount) cannot execute the goal WRT, or where the old
re-orientation WRT knocked the object over, runs the WAM's re-orientation WRT at the true pose through the station
runner, and checks the object was turned by the WRT's angle, stayed upright the whole time, stayed in place,
and that the goal WRT is feasible where it now stands.
"""

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.objects.spec import load_object
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.closed_loop import goal_feasibility, object_lost
from wrt_drake.systems.station_runner import StationRunner
from wrt_drake.task.object_goal import goal_wrt
from wrt_drake.task.wrt import REORIENT
from wrt_drake.task.wrt_library import wrt_set

#: The turn achieved may differ from the WRT's angle by this much (the object is held by the fingertips).
TURN_TOLERANCE_RAD = np.deg2rad(5.0)
#: The object must stay upright throughout: its z axis within this of the vertical at every simulator step.
UPRIGHT_TILT_RAD = np.deg2rad(10.0)
#: Its centre of mass may move this far across the table (the belief's turn model spreads its successful
#: outcome over sigma = 2 cm).
COM_SHIFT_M = 0.03


def _scenario(obj, theta_deg, x_m=0.0, y_m=0.0):
    return scenario_from_dict({"robot": "wam", "object": obj,
                               "true_pose": {"x_m": x_m, "y_m": y_m, "theta_deg": theta_deg}})


def _tilt(X_WO) -> float:
    return float(np.arccos(np.clip(X_WO[2, 2], -1.0, 1.0)))


def _reorient(obj, theta_deg, wrt_name, assumed=None):
    """Run the WAM's ``wrt_name`` on ``obj`` standing at (0, 0, theta_deg), instantiated at ``assumed`` (x m,
    y m, theta deg; default the true pose); returns the run, the runner and the WRT."""
    runner = StationRunner(_scenario(obj, theta_deg), record_object_trace=True)
    wrt = {w.name: w for w in wrt_set(runner.station.object_spec, runner.station.object_geometry, "wam")}[wrt_name]
    x, y, th = (0.0, 0.0, theta_deg) if assumed is None else assumed
    return runner.execute(wrt, poses.planar_pose_matrix(x, y, np.deg2rad(th)), lift=False), runner, wrt


def test_the_wams_reorientation_wrts_grasp_as_the_floating_hands_from_higher_up():
    """The floating hand's WRT sets keep their re-orientations; the WAM has its own, the same top grasp and
    turn reached from a first waypoint far higher above the object."""
    for obj, pairs in (("brita_pitcher", {"wam_reorient_plus_45": "reorient_plus_45",
                                          "wam_reorient_minus_45": "reorient_minus_45"}),
                       ("power_drill", {"wam_reorient_plus_30": "reorient_plus_30"})):
        spec = load_object(obj)
        floating = {w.name: w for w in wrt_set(spec, robot="floating")}
        wam = {w.name: w for w in wrt_set(spec, robot="wam")}
        assert {n for n, w in wam.items() if w.kind == REORIENT} == set(pairs)
        assert {n for n, w in floating.items() if w.kind == REORIENT} == set(pairs.values())
        for wam_name, floating_name in pairs.items():
            ours, theirs = wam[wam_name], floating[floating_name]
            assert ours.reorientation_angle == theirs.reorientation_angle
            assert (ours.spread, ours.preshape_inner) == (theirs.spread, theirs.preshape_inner)
            np.testing.assert_allclose(ours.X_OH[-1], theirs.X_OH[-1], atol=1e-12)      # the same grasp
            np.testing.assert_allclose(ours.X_OH[0][:3, :3], theirs.X_OH[0][:3, :3], atol=1e-12)
            np.testing.assert_allclose(ours.X_OH[0][:2, 3], theirs.X_OH[0][:2, 3], atol=1e-12)
            assert ours.X_OH[0][2, 3] >= theirs.X_OH[0][2, 3] + 0.15                      # from higher up


@pytest.mark.slow
@pytest.mark.parametrize("obj, theta_deg, wrt_name, goal_out_of_reach", [
    ("brita_pitcher", -50.0, "wam_reorient_plus_45", True),    # handle turned away from the arm
    ("brita_pitcher", 45.0, "wam_reorient_minus_45", True),    # ... the other way
    ("power_drill", 15.0, "wam_reorient_plus_30", True),       # the drill's unreachable band, 15-20 deg
    ("power_drill", -40.0, "wam_reorient_plus_30", False),     # where reorient_plus_30 knocked it over
])
def test_the_wam_reorients_the_object_upright_to_where_its_goal_grasp_is_feasible(obj, theta_deg, wrt_name,
                                                                                  goal_out_of_reach):
    scenario = _scenario(obj, theta_deg)
    feasible = goal_feasibility(scenario, goal_wrt(load_object(obj)))
    assert feasible((0.0, 0.0, np.deg2rad(theta_deg))) is not goal_out_of_reach

    run, runner, wrt = _reorient(obj, theta_deg, wrt_name)
    assert run.status == "done" and run.message == "", run.message
    before, after = (poses.planar_pose_from_matrix(X) for X in (run.X_WO_before, run.X_WO_after))
    turned = float(poses.wrap_angle(after[2] - before[2]))
    assert turned == pytest.approx(wrt.reorientation_angle, abs=TURN_TOLERANCE_RAD)
    worst = max(_tilt(X) for _, X in runner.object_trace)
    assert worst < UPRIGHT_TILT_RAD, f"tilted {np.rad2deg(worst):.1f} deg on the way"
    com_O = np.append(runner.station.object_geometry.center_of_mass, 1.0)
    shift = np.linalg.norm((run.X_WO_after @ com_O)[:2] - (run.X_WO_before @ com_O)[:2])
    assert shift < COM_SHIFT_M, f"the centre of mass moved {100 * shift:.1f} cm"
    assert feasible(tuple(after)), f"the goal WRT is out of reach at the new pose {after}"


@pytest.mark.slow
@pytest.mark.parametrize("assumed", [(0.0, 0.0, 0.0), (0.02, -0.02, -35.0), (-0.03, 0.02, -60.0)])
def test_a_reorientation_at_a_wrong_belief_does_not_knock_the_pitcher_over(assumed):
    """The pitcher at -50 deg, the re-orientation instantiated where the belief wrongly puts it (the first of
    these is an RRG-Info episode's first action from the high-uncertainty prior, which knocked it over): the
    turn may fall short, but the pitcher stays upright and on the table, and it is turned forward, not back."""
    run, runner, wrt = _reorient("brita_pitcher", -50.0, "wam_reorient_plus_45", assumed=assumed)
    assert run.status == "done", run.message
    worst = max(_tilt(X) for _, X in runner.object_trace)
    assert worst < UPRIGHT_TILT_RAD, f"tilted {np.rad2deg(worst):.1f} deg on the way"
    assert object_lost(run.X_WO_after) is None
    before, after = (poses.planar_pose_from_matrix(X) for X in (run.X_WO_before, run.X_WO_after))
    turned = float(poses.wrap_angle(after[2] - before[2]))
    assert -TURN_TOLERANCE_RAD < turned < wrt.reorientation_angle + TURN_TOLERANCE_RAD


# ------------------------------------------------------------------------------ the belief after a turn
def test_the_belief_is_conditioned_on_the_contacts_felt_before_the_turn_then_turned():
    """A re-orientation's contacts are felt before it turns the object: the estimator explains them by the
    pose the object had then and turns the result. Explaining them by the turned poses instead left the
    belief where the object was before the turn (only the model's 'failed' outcome fits them there)."""
    from wrt_drake.belief.estimator import StateEstimator
    from wrt_drake.belief.grid import Belief, PoseGrid
    from wrt_drake.belief.transition import ReorientationModel
    from wrt_drake.objects.geometry import object_geometry
    from wrt_drake.task.geometric_execution import GeometricExecutor

    spec = load_object("power_drill")
    geometry = object_geometry(spec)
    estimator = StateEstimator.for_object(geometry)
    sigma = (0.02, 0.02, np.deg2rad(10.0))
    grid = PoseGrid.around((0.0, 0.0, 0.0), sigma, shape=(21, 21, 31))
    w_true = grid.pose((12, 9, 16))
    start = poses.transform(poses.rotation_rpy(np.pi, 0.0, 0.0), np.array([-0.3, 0.0, 0.4]))
    executor = GeometricExecutor(estimator.observation_model.sdf, start)
    prior = Belief.gaussian(grid, sigma)
    wrt = next(w for w in wrt_set(spec, geometry, "wam") if w.name == "wam_top_touch_fingers_x")
    observation = executor.execute(wrt, prior.X_WO_map(), w_true)
    assert observation.any_contact
    delta = np.deg2rad(30.0)
    posterior, _ = estimator.update(prior, observation, ReorientationModel(delta_theta=delta))
    com = (poses.planar_pose_matrix(*w_true) @ np.append(geometry.center_of_mass, 1.0))[:2]
    turned_com = (poses.planar_pose_matrix(*posterior.map_pose()) @ np.append(geometry.center_of_mass, 1.0))[:2]
    turned = float(poses.wrap_angle(posterior.map_pose()[2] - w_true[2]))
    assert turned == pytest.approx(delta, abs=2 * grid.spacing[2])   # within two cells (4 deg)
    assert np.linalg.norm(turned_com - com) < 0.015                  # turned about the centre of mass


# ------------------------------------------------------------------------------------- an episode
@pytest.mark.slow
def test_an_rrg_info_episode_on_the_pitcher_turned_away_reorients_it_without_losing_it():
    """diagrams/wam_brita_pitcher.yaml (the pitcher at -50 deg, handle away from the WAM, high uncertainty):
    RRG-Info chooses re-orientations from the first action. The pitcher is never knocked over (it was, by the
    first one, before the WAM's re-orientation WRTs), and at least one re-orientation turns it forward by most
    of its angle.

    Not asserted: that the episode then grasps the handle. Measured with seed 1 it does not (10 actions, forced
    goal grasp): the top touches leave the pitcher's turn ambiguous by about 90 deg, and the depth-2 search keeps
    choosing re-orientations after the pitcher has been turned to where the goal WRT is feasible."""
    from wrt_drake.resources import diagrams_dir
    from wrt_drake.scenario import load_scenario
    from wrt_drake.systems.closed_loop import run_episode

    episode = run_episode(load_scenario(diagrams_dir() / "wam_brita_pitcher.yaml"), "rrg-info")
    assert episode.status != "object_lost", episode.notes     # the monitor judges the tilt at every step
    reorientations = [s for s in episode.steps if s.kind == REORIENT and s.true_pose_before is not None]
    assert reorientations and all(s.wrt.startswith("wam_reorient_") for s in reorientations)
    angle = {w.name: w.reorientation_angle for w in wrt_set(load_object("brita_pitcher"), robot="wam")}
    fractions = [float(poses.wrap_angle(s.true_pose_after[2] - s.true_pose_before[2])) / angle[s.wrt]
                 for s in reorientations]
    assert max(fractions) > 0.8, fractions
    assert min(fractions) > -0.1, fractions                     # never turned backwards
