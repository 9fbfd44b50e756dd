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
from wrt_drake.systems.station_runner import StationRunner
from wrt_drake.task.wrt_library import wrt_set

pytestmark = pytest.mark.xdist_group("pad_contacts")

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


def test_pad_surface_points_lie_on_the_pads_drake_places():
    """Placed by the hand pose and joint angles, every pad sample lies on that pad's collision face as
    Drake's SceneGraph poses it: 1 mm out along the pad normal, the pad is 1 mm away, straight back."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from wrt_drake.robot import drake_helpers as H
    from wrt_drake.robot.hand_layout import JOINT_NAMES

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    hand = H.add_bhand(plant)
    H.weld_hand(plant, hand, plant.world_frame())     # the world frame is the hand frame H
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    q = np.array([0.4, 0.4, 0.9, 0.3, 1.3, 0.5, 0.6, 0.2])   # JOINT_NAMES order
    for name, angle in zip(JOINT_NAMES, q):
        plant.GetJointByName(name, hand).set_angle(plant_context, angle)
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    pad_of_geometry = H.sensor_geometry_map(plant, scene_graph, hand)
    pads = [s for s in B.SENSORS if s.kind == "pad"]
    assert pads
    for sensor in pads:
        p_W = pad_surface_points_W(sensor.name, np.eye(4), q)
        n_W = plant.GetBodyByName(sensor.body, hand).EvalPoseInWorld(plant_context).rotation().multiply(sensor.n_B)
        assert len(p_W) >= 3
        for p in p_W:
            (to_pad,) = [d for d in query.ComputeSignedDistanceToPoint(p + 0.001 * n_W, threshold=0.01)
                         if pad_of_geometry.get(d.id_G) == sensor]
            assert to_pad.distance == pytest.approx(0.001, abs=1e-6), sensor.name
            np.testing.assert_allclose(to_pad.grad_W, n_W, atol=1e-6)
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
    # nearest_face, the same search on one-point patches (its own reshaping), agrees with the brute force
    d1, n1 = nearest_face(patches[0], xs, ys, thetas, box_sdf)
    assert np.allclose(d1[..., 0], dist[..., 0]) and np.allclose(n1[..., 0, :], normal[..., 0, :])


def test_the_pad_location_sets_the_pads_sigma_l_and_an_unknown_one_is_refused():
    assert ObservationModelConfig().pad_sigma_location == 0.004                     # the surface model
    assert ObservationModelConfig(pad_location="centre").pad_sigma_location == 0.01   # the paper's
    assert ObservationModelConfig(pad_location="centre", pad_sigma_location=0.02).pad_sigma_location == 0.02
    with pytest.raises(ValueError, match="pad_location"):
        ObservationModelConfig(pad_location="corner")
    with pytest.raises(ValueError, match="pad_sigma_location"):
        ObservationModelConfig(pad_sigma_location=0.0)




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


def _contact_normal(run) -> np.ndarray:
    """The mean horizontal direction of the touch's sensed normals (unit, world frame)."""
    n = np.mean([c.n_W for _, c in unique_contacts(run.observation)], axis=0)[:2]
    return n / np.linalg.norm(n)


def _likelihood_mean(geometry, run, pad_location: str, shift_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The mean of Pr(o | w) over a fine grid about the true pose moved ``shift_m`` along the touched
    surface (so that the window's own centre cannot be what the test finds), and the true pose."""
    model = StateEstimator.for_object(geometry, ObservationModelConfig(pad_location=pad_location)).observation_model
    w_true = poses.planar_pose_from_matrix(run.X_WO_after)
    n = _contact_normal(run)
    centre = w_true + shift_m * np.array([-n[1], n[0], 0.0])
    grid = PoseGrid.around(centre, (0.004, 0.004, np.deg2rad(2.0)), shape=(33, 33, 21), num_sigma=2.0)
    log_l = model.log_likelihood(run.observation, grid)
    weights = np.exp(log_l - log_l.max()).ravel()
    mean = weights @ grid.poses().reshape(-1, 3) / weights.sum()
    return mean, w_true


def test_the_pitcher_touch_is_felt_on_its_pads(pitcher_body_touch):
    _, run = pitcher_body_touch
    contacts = unique_contacts(run.observation)
    assert contacts and all(c.kind == "pad" for _, c in contacts)


def test_pad_surface_model_is_centred_on_the_true_pose_and_the_centre_model_is_not(pitcher_body_touch):
    """A side touch fixes the pose along the contact normal (along the surface it says little): there the
    surface model's likelihood is centred on the true pose and the paper's centre model's is not."""
    geometry, run = pitcher_body_touch
    n = _contact_normal(run)
    for shift_m in (-0.004, 0.004):
        surface, w_true = _likelihood_mean(geometry, run, "surface", shift_m)
        centre, _ = _likelihood_mean(geometry, run, "centre", shift_m)
        # measured: surface -0.01 / 0.03 mm along the normal, centre -1.9 / -1.7 mm
        assert abs(1e3 * (surface - w_true)[:2] @ n) < 0.5
        assert abs(1e3 * (centre - w_true)[:2] @ n) > 1.0
