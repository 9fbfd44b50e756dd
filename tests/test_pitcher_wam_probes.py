"""The WAM's fingertip probes of the pitcher's handle (models/wrts/brita_pitcher.yaml, ``robots: [wam]``).

On the WAM the pitcher had only touches of its body's near side and of its top, which say little about the
position along the handle's axis (the goal grasp's tightest tolerance, 9 mm) or the turn; the floating hand's
spout_end_touch, which measures the former, is on the far side, out of the WAM's reach. The two probes move
the hand palm down (reachable at any turn), the open fingertips of F1 and F2 leading, onto the back and the -v side
of the handle's grip. Checked here: they are the WAM's alone, the arm reaches them over the high prior, the
sensed fingertip is what meets the handle and the stop measures the displacement along the probe, and in
physics they neither tip nor push the pitcher.
"""

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.scenario import Scenario, scenario_from_dict
from wrt_drake.systems.closed_loop import wrt_feasibility
from wrt_drake.systems.reachability import prior_quadrature, reach_report
from wrt_drake.systems.station import make_kinematics, start_hand_pose
from wrt_drake.systems.station_runner import StationRunner
from wrt_drake.task.geometric_execution import GeometricExecutor
from wrt_drake.task.observation import ARM_ASPECT
from wrt_drake.task.wrt_library import wrt_set

PITCHER = "brita_pitcher"
#: The probes and the direction each moves along, in the object frame O (the pitcher stands turned by -30 deg:
#: its handle's axis is u = (cos -30, sin -30), its side v = (-sin -30, cos -30)).
U_O = np.array([np.cos(np.deg2rad(-30.0)), np.sin(np.deg2rad(-30.0))])
V_O = np.array([-U_O[1], U_O[0]])
PROBES = {"wam_handle_back_fingertips": U_O, "wam_handle_side_fingertips": V_O}
#: Each probe's least reachable (and executable) fraction of the high prior's mass at the default mount. The back
#: probe reached 95.8 % on the mount's old height; the 2 cm riser that brought the cooler's lift within reach
#: leaves it 91.5 % (89.8 % executable; measured with `wrt-drake reach --executable`).
PROBE_MASS = {"wam_handle_back_fingertips": 0.88, "wam_handle_side_fingertips": 0.95}
#: ... and executable by the decision procedure's own check (closed_loop.wrt_feasibility): the back probe 79.4 %
#: at the riser (its transit from the start, kept 5 cm clear of the pitcher, is what the riser costs; 95.8 % on
#: the mount's old height, the pitcher branch before the riser was merged, which is where the ">= 88 % when the
#: file ran alone" came from). The same 79.4 % in a fresh process and after other work (the reach of other
#: objects, other episodes): the answer does not depend on what the process solved before
#: (tests/test_wam_ik_order.py), so the bound stays 0.75, 4.4 points under the measure.
PROBE_EXECUTABLE_MASS = {"wam_handle_back_fingertips": 0.75, "wam_handle_side_fingertips": 0.95}
#: The floating hand's set as it was before the probes (its campaign records must stay reproducible).
FLOATING_SET = ["goal", "body_touch_minus_v", "top_touch", "spout_end_touch", "reorient_plus_45",
                "reorient_minus_45"]
#: The quadrature of the high-uncertainty prior the reach goals are judged on (as in tests/test_reach.py).
POINTS = (3, 3, 5)
#: Physics limits for one probe: the pitcher's z axis stays within this of the vertical at every step, and it
#: moves at most this far and turns at most this much per run (measured: <= 0.6 mm, <= 0.8 deg, <= 0.2 deg of
#: tilt).
MAX_TILT_RAD = np.deg2rad(2.0)
MAX_SHIFT_M = 0.003
MAX_TURN_RAD = np.deg2rad(2.0)
#: The geometric check's signed-distance grid (coarser than the estimator's 2 mm, cheap for a fresh cache).
SDF_SPACING_M = 0.004


def _wam_wrts():
    return {w.name: w for w in wrt_set(load_object(PITCHER), robot="wam")}


def test_the_probes_are_the_wams_and_the_floating_set_is_unchanged():
    assert [w.name for w in wrt_set(load_object(PITCHER), robot="floating")] == FLOATING_SET
    wam = _wam_wrts()
    assert set(PROBES) <= set(wam)
    for name in PROBES:
        assert wam[name].kind == "info"
        # palm down throughout (the WAM's wrist follows any turn of the pitcher that way)
        np.testing.assert_allclose(wam[name].X_OH[:, 2, 2], -1.0, atol=1e-9)


def test_the_arm_reaches_the_probes_over_the_high_prior():
    """`wrt-drake reach`'s measure: IK for every waypoint over :data:`PROBE_MASS` of the high prior's mass."""
    scenario = Scenario(robot="wam", object=PITCHER)
    wam = _wam_wrts()
    rows = reach_report(make_kinematics(scenario), [wam[name] for name in PROBES], np.zeros(3),
                        {"high": scenario.belief.sigma("high")}, 3.0, scenario.execution.lift_height_m,
                        points=POINTS)
    assert {row.name: row.mass["high"] >= PROBE_MASS[row.name] for row in rows} == {name: True for name in PROBES}, \
        {row.name: row.mass["high"] for row in rows}


@pytest.mark.slow
def test_the_decision_procedure_can_execute_the_probes_over_the_high_prior():
    """What RRG-Info checks before choosing a WRT (closed_loop.wrt_feasibility: IK along the whole path and a
    transit clear of the table and the pitcher by 5 cm) holds over :data:`PROBE_EXECUTABLE_MASS` of the high prior's mass. (With the
    spread at 180 deg and the hand turned the other way, the side probe passed the IK check everywhere and no
    collision-free transit to it existed anywhere.)"""
    scenario = Scenario(robot="wam", object=PITCHER)
    spec = load_object(PITCHER)
    feasible = wrt_feasibility(scenario, spec)
    xyt, weights = prior_quadrature(np.zeros(3), scenario.belief.sigma("high"), 3.0, POINTS)
    wam = _wam_wrts()
    for name in PROBES:
        mass = sum(weight for w, weight in zip(xyt, weights) if feasible(wam[name], w))
        assert mass >= PROBE_EXECUTABLE_MASS[name], (name, mass)


@pytest.mark.parametrize("name", sorted(PROBES))
def test_a_probe_meets_the_handle_with_a_fingertip_and_its_stop_measures_the_displacement(name):
    """Noise-free execution against the pitcher's geometry, instantiated at the nominal pose: the first contact
    is a fingertip's F/T sensor (the leading surface; an unsensed link leading would push the pitcher unfelt),
    and with the pitcher displaced by d along the probe's direction the hand stops d further along it."""
    spec = load_object(PITCHER)
    executor = GeometricExecutor(signed_distance_grid(object_geometry(spec), spacing=SDF_SPACING_M),
                                 start_hand_pose(scenario_from_dict({"robot": "wam", "object": PITCHER})))
    wrt = _wam_wrts()[name]
    direction = PROBES[name]
    stops = {}
    for d in (-0.008, 0.0, 0.008):
        offset = (d * direction[0], d * direction[1], 0.0)
        arm = executor.execute(wrt, np.eye(4), offset).aspect(ARM_ASPECT)
        assert arm.stopped_by_contact, (name, d)
        assert arm.contacts and all(c.kind == "fingertip_ft" for c in arm.contacts), (name, d, arm.contacts)
        stops[d] = float(arm.X_WH_final[:2, 3] @ direction)
    for d in (-0.008, 0.008):
        assert stops[d] - stops[0.0] == pytest.approx(d, abs=0.003), stops


@pytest.mark.slow
@pytest.mark.parametrize("name, true_pose, assumed", [
    ("wam_handle_back_fingertips", (0.02, -0.02, 10.0), (0.0, 0.0, 0.0)),      # 2.8 cm and 10 deg off the aim
    ("wam_handle_side_fingertips", (-0.0012, -0.0057, 17.27), (0.0, -0.0097, 14.4)),
])
def test_a_probe_twice_in_a_row_does_not_tip_or_push_the_pitcher(name, true_pose, assumed):
    """Physics on the WAM: the probe, instantiated at ``assumed`` while the pitcher stands at ``true_pose`` (x m,
    y m, theta deg), twice in a row, feels the handle with a fingertip each time and leaves the pitcher upright
    where it was. The second run starts where the first ended, with a fingertip on the handle: the executor
    opens the fingers before the arm moves, and with the fingers at preshape 20 deg that swung the fingertip
    into the handle (the second of these two runs pushed the pitcher 6 mm and 8 deg; in an episode 33 mm and
    22 deg, with the belief 4 mm and 2 deg off)."""
    x, y, theta = true_pose
    runner = StationRunner(scenario_from_dict({"robot": "wam", "object": PITCHER,
                                               "true_pose": {"x_m": x, "y_m": y, "theta_deg": theta}}),
                           record_object_trace=True)
    wrt = _wam_wrts()[name]
    X_WO_assumed = poses.planar_pose_matrix(assumed[0], assumed[1], np.deg2rad(assumed[2]))
    for attempt in (1, 2):
        run = runner.execute(wrt, X_WO_assumed, lift=False)
        assert run.status == "done", (attempt, run.message)
        felt = [c.kind for c in run.observation.aspect(ARM_ASPECT).contacts]
        assert "fingertip_ft" in felt, (attempt, felt)
        before, after = (poses.planar_pose_from_matrix(X) for X in (run.X_WO_before, run.X_WO_after))
        assert np.hypot(*(after[:2] - before[:2])) < MAX_SHIFT_M, attempt
        assert abs(float(poses.wrap_angle(after[2] - before[2]))) < MAX_TURN_RAD, attempt
    worst = max(float(np.arccos(np.clip(X[2, 2], -1.0, 1.0))) for _, X in runner.object_trace)
    assert worst < MAX_TILT_RAD, f"tilted {np.rad2deg(worst):.1f} deg"
