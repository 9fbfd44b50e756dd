"""The WAM's fingertip probe of the toblerone's slanted face (models/wrts/toblerone.yaml, ``robots: [wam]``).

The toblerone had one information WRT the WAM reaches over the high prior (its top touch): the palm touch of
the -x slanted face (``slant_touch_minus_x``) reaches 81 % of it, and the fingers closing round the prism after
its palm contact turned the prism by 12-43 deg in five of its nine uses in a six-episode WAM sample (seed 9301,
high uncertainty). The probe ``wam_slant_fingertips`` moves the hand palm down (reachable at any turn), the
open fingertips of F1 and F2 leading, onto that face 9 cm above the table, as the pitcher's handle probes do.
Checked here: it is the WAM's alone, the sensed fingertip is what meets the face and the stop measures the
displacement along the face's normal, and in physics it neither tips, pushes nor turns the prism, and the
fingers curling down afterwards stay clear of the table. (Its reach over the high prior is
tests/test_reach.py's.)
"""

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.station import start_hand_pose
from wrt_drake.systems.station_runner import StationRunner
from wrt_drake.task.geometric_execution import GeometricExecutor
from wrt_drake.task.observation import ARM_ASPECT, FINGER_ASPECTS
from wrt_drake.task.wrt_library import wrt_set

TOBLERONE = "toblerone"
PROBE = "wam_slant_fingertips"
#: The -x slanted face's inward normal in the object frame O (its outward normal is (-0.866, -0.5)).
NORMAL_O = np.array([np.cos(np.deg2rad(30.0)), np.sin(np.deg2rad(30.0))])
#: The geometric check's signed-distance grid (coarser than the estimator's 2 mm, cheap for a fresh cache).
SDF_SPACING_M = 0.004
#: Physics limits for one probe: the prism's z axis stays within this of the vertical at every step (it tips
#: at 10 deg), and it moves at most this far and turns at most this much per run (measured at nine pose pairs,
#: twice each: <= 2.8 mm, <= 4.0 deg, <= 3.7 deg of tilt; the palm touch slant_touch_minus_x at the first pair
#: below moved it 6.4 mm and turned it 9.1 deg, the fingers closing round it).
MAX_TILT_RAD = np.deg2rad(6.0)
MAX_SHIFT_M = 0.005
MAX_TURN_RAD = np.deg2rad(6.0)
#: A sensed contact below this height is the table, not the prism (at a probe height of 7 cm, F3 curling down
#: touched the table).
TABLE_CONTACT_Z_M = 0.02


def _probe():
    return next(w for w in wrt_set(load_object(TOBLERONE), robot="wam") if w.name == PROBE)


def test_the_probe_is_the_wams_and_palm_down():
    assert PROBE not in [w.name for w in wrt_set(load_object(TOBLERONE), robot="floating")]
    probe = _probe()
    assert probe.kind == "info" and probe.preshape_inner == 0.0 and probe.spread == 0.0
    np.testing.assert_allclose(probe.X_OH[:, 2, 2], -1.0, atol=1e-9)
    # F1 and F2 point along -y_H at spread 0: the fingertips lead along the face's inward normal
    np.testing.assert_allclose(-probe.X_OH[-1, :2, 1], NORMAL_O, atol=1e-3)


def test_the_probe_meets_the_face_with_a_fingertip_and_its_stop_measures_the_displacement():
    """Noise-free execution against the prism's geometry at the nominal pose: the first contact is a fingertip's
    F/T sensor (an unsensed link leading would push the prism unfelt), and with the prism displaced by d along
    the face's inward normal the hand stops d further along it."""
    spec = load_object(TOBLERONE)
    executor = GeometricExecutor(signed_distance_grid(object_geometry(spec), spacing=SDF_SPACING_M),
                                 start_hand_pose(scenario_from_dict({"robot": "wam", "object": TOBLERONE})))
    probe = _probe()
    stops = {}
    for d in (-0.008, 0.0, 0.008):
        arm = executor.execute(probe, np.eye(4), (d * NORMAL_O[0], d * NORMAL_O[1], 0.0)).aspect(ARM_ASPECT)
        assert arm.stopped_by_contact, d
        assert arm.contacts and all(c.kind == "fingertip_ft" for c in arm.contacts), (d, arm.contacts)
        stops[d] = float(arm.X_WH_final[:2, 3] @ NORMAL_O)
    for d in (-0.008, 0.008):
        assert stops[d] - stops[0.0] == pytest.approx(d, abs=0.003), stops


@pytest.mark.slow
@pytest.mark.parametrize("true_pose", [(0.01, 0.01, 10.0), (-0.01, 0.02, -15.0)])
def test_the_probe_twice_in_a_row_leaves_the_prism_where_it_was(true_pose):
    """Physics on the WAM: the probe, instantiated at the nominal pose while the prism stands at ``true_pose``
    (x m, y m, theta deg; the first fingertip to meet the face meets it off its centre), twice in a row, feels
    the face with a fingertip each time, leaves the prism upright where it was, and no finger feels the
    table."""
    x, y, theta = true_pose
    runner = StationRunner(scenario_from_dict({"robot": "wam", "object": TOBLERONE,
                                               "true_pose": {"x_m": x, "y_m": y, "theta_deg": theta}}),
                           record_object_trace=True)
    probe = _probe()
    for attempt in (1, 2):
        run = runner.execute(probe, np.eye(4), lift=False)
        assert run.status == "done", (attempt, run.message)
        felt = [c.kind for c in run.observation.aspect(ARM_ASPECT).contacts]
        assert "fingertip_ft" in felt, (attempt, felt)
        heights = [float(c.p_W[2]) for aspect in (ARM_ASPECT,) + tuple(FINGER_ASPECTS)
                   for c in run.observation.aspect(aspect).contacts]
        assert min(heights) > TABLE_CONTACT_Z_M, (attempt, heights)
        before, after = (poses.planar_pose_from_matrix(X) for X in (run.X_WO_before, run.X_WO_after))
        assert np.hypot(*(after[:2] - before[:2])) < MAX_SHIFT_M, (attempt, before, after)
        assert abs(float(poses.wrap_angle(after[2] - before[2]))) < MAX_TURN_RAD, (attempt, before, after)
    worst = max(float(np.arccos(np.clip(X[2, 2], -1.0, 1.0))) for _, X in runner.object_trace)
    assert worst < MAX_TILT_RAD, f"tilted {np.rad2deg(worst):.1f} deg"
