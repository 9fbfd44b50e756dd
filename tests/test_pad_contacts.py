"""Binary pads in the observation model: a pad contact is measured from the pad's sensing surface.

A pad only says "the object touches me somewhere". The paper measures its distance from the pad's centre;
with a 70 mm finger pad the centre can be centimetres from the touch, which biases the belief towards the
hand. These tests check the sensing-surface samples, the patch distance against brute force, and, on a real
pad touch in the Drake station (the pitcher's body touch, whose pads touch the body near a corner), that
the surface model is centred on the true pose where the centre model is not.
"""

import dataclasses

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.belief.estimator import StateEstimator
from wrt_drake.belief.grid import PoseGrid
from wrt_drake.belief.observation_model import ObservationModelConfig, unique_contacts
from wrt_drake.geometry.hand_points import hand_link_poses, pad_surface_points, pad_surface_points_W
from wrt_drake.geometry.penetration import nearest_face, nearest_surface
from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.robot import barrett as B
from wrt_drake.scenario import PlanarPose, Scenario
from wrt_drake.systems.episode import StationRunner
from wrt_drake.task.wrt_library import wrt_set

PADS = [s for s in B.SENSORS if s.kind == "pad"]


@pytest.mark.parametrize("sensor", PADS, ids=[s.name for s in PADS])
def test_pad_surface_samples_cover_the_sensing_face(sensor):
    points = pad_surface_points(sensor.name)
    # every sample lies in the sensing plane, the samples are centred on the reported pad centre ...
    assert np.allclose((points - sensor.p_BC) @ sensor.n_B, 0.0, atol=1e-9)
    assert np.allclose(points.mean(axis=0), sensor.p_BC, atol=1e-3)
    # ... and reach the edges of the pad: 70 mm along a finger pad, the palm's full radius
    (prim,) = [p for p in B.HAND_PRIMITIVES if p.name == sensor.geometry[0]]
    spread = np.ptp(points, axis=0)
    if prim.shape == "box":
        face = sorted(np.asarray(prim.size))[1:]
        assert sorted(spread)[1:] == pytest.approx(face, abs=1e-9)
    else:
        radius = prim.size[0]
        assert np.max(np.linalg.norm((points - sensor.p_BC)[:, :2], axis=1)) == pytest.approx(radius, abs=1e-3)


def test_pad_surface_points_follow_the_finger():
    q = np.zeros(8)
    q[2] = 0.9    # f1's inner joint, in JOINT_NAMES order
    X_WH = poses.transform(poses.rotation_rpy(0.3, -0.2, 1.1), (0.1, -0.2, 0.3))
    X_WB = X_WH @ hand_link_poses(q)[B.inner_body(1)][0]
    expected = pad_surface_points("f1_inner_pad") @ X_WB[:3, :3].T + X_WB[:3, 3]
    assert np.allclose(pad_surface_points_W("f1_inner_pad", X_WH, q), expected)
    with pytest.raises(ValueError, match="not a pad"):
        pad_surface_points("f1_tip_ft")


@pytest.fixture(scope="module")
def box_sdf():
    return signed_distance_grid(object_geometry(load_object("box")))


def test_nearest_surface_is_the_least_signed_distance_over_each_patch(box_sdf):
    rng = np.random.default_rng(4)
    patches = [rng.uniform([-0.15, -0.08, 0.0], [0.15, 0.08, 0.12], (k, 3)) for k in (1, 7, 30)]
    xs, ys, thetas = np.array([-0.01, 0.02]), np.array([0.005]), np.radians([0.0, 35.0, -120.0])
    dist, normal = nearest_surface(patches, xs, ys, thetas, box_sdf)
    for i, j, k in np.ndindex(len(xs), len(ys), len(thetas)):
        c, s = np.cos(thetas[k]), np.sin(thetas[k])
        R_WO = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        for q, patch in enumerate(patches):
            phi, n_O = box_sdf.distance_and_normal((patch - [xs[i], ys[j], 0.0]) @ R_WO)
            best = int(np.argmin(phi))
            assert dist[i, j, k, q] == pytest.approx(abs(phi[best]), abs=1e-9)
            assert np.allclose(normal[i, j, k, q], R_WO @ n_O[best], atol=1e-9)
    # cells left out by an active mask are skipped, the others unchanged
    active = np.zeros(dist.shape[:3], dtype=bool)
    active[1, 0, 2] = True
    masked, _ = nearest_surface(patches, xs, ys, thetas, box_sdf, active)
    assert np.array_equal(masked[active], dist[active]) and np.all(np.isinf(masked[~active]))
    # a one-point patch is the old point distance
    d1, n1 = nearest_face(patches[0], xs, ys, thetas, box_sdf)
    assert np.allclose(d1[..., 0], dist[..., 0]) and np.allclose(n1[..., 0, :], normal[..., 0, :])


def test_an_unknown_pad_location_is_refused():
    with pytest.raises(ValueError, match="pad_location"):
        ObservationModelConfig(pad_location="corner")


@pytest.fixture(scope="module")
def pitcher_body_touch():
    """The pitcher's body touch executed in Drake with the pitcher 5 mm / -5 mm / 2 deg off nominal: the
    pads of the three fingers touch the body's side near its corner (their centres lie beyond the corner)."""
    spec = load_object("brita_pitcher")
    geometry = object_geometry(spec)
    (wrt,) = [w for w in wrt_set(spec, geometry) if w.name == "body_touch_minus_v"]
    scenario = dataclasses.replace(Scenario(robot="floating", object="brita_pitcher", seed=3),
                                   true_pose=PlanarPose(0.005, -0.005, 2.0))
    runner = StationRunner(scenario)
    run = runner.execute(wrt, runner.station.X_WO_nominal, lift=False)
    assert run.status == "done", run.message
    return geometry, run


def _likelihood_mean(geometry, run, pad_location: str) -> tuple[np.ndarray, np.ndarray]:
    """The mean of Pr(o | w) over a fine grid about the true pose after the touch, and that pose."""
    model = StateEstimator.for_object(geometry, ObservationModelConfig(pad_location=pad_location)).observation_model
    w_true = poses.planar_pose_from_matrix(run.X_WO_after)
    grid = PoseGrid.around(w_true, (0.004, 0.004, np.deg2rad(2.0)), shape=(33, 33, 21), num_sigma=2.0)
    log_l = model.log_likelihood(run.observation, grid)
    weights = np.exp(log_l - log_l.max()).ravel()
    mean = weights @ grid.poses().reshape(-1, 3) / weights.sum()
    return mean, w_true


def test_the_pitcher_touch_is_felt_on_its_pads(pitcher_body_touch):
    _, run = pitcher_body_touch
    contacts = unique_contacts(run.observation)
    assert contacts and all(c.kind == "pad" for _, c in contacts)


def test_pad_surface_model_is_centred_on_the_true_pose_and_the_centre_model_is_not(pitcher_body_touch):
    geometry, run = pitcher_body_touch
    surface, w_true = _likelihood_mean(geometry, run, "surface")
    centre, _ = _likelihood_mean(geometry, run, "centre")
    error_mm = lambda w: 1e3 * np.hypot(*(w - w_true)[:2])  # noqa: E731
    # measured: surface 0.3 mm, 0.1 deg off; centre 7.9 mm, 1.6 deg off (towards the hand)
    assert error_mm(surface) < 2.5 and abs(np.rad2deg(surface[2] - w_true[2])) < 0.5
    assert error_mm(centre) > 4.0
