"""The observation model and SE(b, a, o) on synthetic observations (no physics simulation)."""


import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.belief.estimator import ModelMismatchWarning, StateEstimator
from wrt_drake.belief.grid import Belief, PoseGrid
from wrt_drake.belief.observation_model import InvalidObservation
from wrt_drake.geometry.hand_points import swept_points
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.robot import hand_layout
from wrt_drake.task.geometric_execution import GeometricExecutor
from wrt_drake.task.object_goal import goal_wrt
from wrt_drake.task.observation import ARM_ASPECT, FINGER_ASPECTS, Aspect, Contact, Observation
from wrt_drake.task.wrt import INFO, approach_wrt

pytestmark = pytest.mark.xdist_group("estimator")

CAN_RADIUS, CAN_HEIGHT = 0.033, 0.122
START = poses.transform(poses.rotation_rpy(np.pi, 0.0, 0.0), np.array([-0.3, 0.0, 0.4]))
OPEN = np.zeros(hand_layout.NUM_JOINTS)


@pytest.fixture(scope="module")
def can():
    geometry = object_geometry(load_object("can"))
    return geometry, StateEstimator.for_object(geometry)


@pytest.fixture(scope="module")
def box():
    spec = load_object("box")
    geometry = object_geometry(spec)
    return spec, geometry, StateEstimator.for_object(geometry)


def _can_sd(points_O):
    """Exact signed distance of the can (a cylinder standing on z = 0)."""
    r = np.hypot(points_O[..., 0], points_O[..., 1]) - CAN_RADIUS
    z = np.abs(points_O[..., 2] - CAN_HEIGHT / 2) - CAN_HEIGHT / 2
    outside = np.hypot(np.maximum(r, 0), np.maximum(z, 0))
    return outside + np.minimum(np.maximum(r, z), 0)


def _observation(arm_path, contacts=(), hand_q=OPEN):
    arm = Aspect(ARM_ASPECT, np.asarray(arm_path), np.repeat(hand_q[None], len(arm_path), axis=0),
                 tuple(contacts), stopped_by_contact=bool(contacts))
    fingers = [Aspect(f, arm.X_WH_path[-1:], hand_q[None], (), False) for f in FINGER_ASPECTS]
    return Observation("synthetic", np.eye(4), (arm, *fingers), np.zeros(0))


def _far_away():
    return [poses.transform(p=np.array([0.0, 0.0, 1.0]))]


@pytest.mark.slow
def test_probes_at_a_known_pose_drive_the_belief_to_its_cell(box):
    spec, geometry, estimator = box
    sigma = (0.02, 0.02, np.deg2rad(8.0))
    grid = PoseGrid.around((0.0, 0.0, 0.0), sigma)
    truth_index = (19, 12, 15)
    w_true = grid.pose(truth_index)
    lo, hi = geometry.bounds
    end_touch = approach_wrt("touch_end", INFO, poses.transform(poses.rotation_rpy(0, np.pi / 2, 0),
                                                                np.array([lo[0] - 0.06, 0.0, hi[2] / 2])),
                             approach_H=np.array([0.0, 0.0, 1.0]), distance=0.1)
    executor = GeometricExecutor(estimator.observation_model.sdf, START)
    belief = Belief.gaussian(grid, sigma)
    for wrt in (goal_wrt(spec), end_touch, goal_wrt(spec), end_touch):
        observation = executor.execute(wrt, belief.X_WO_map(), w_true)
        assert observation.any_contact
        belief, info = estimator.update(belief, observation)
        assert not info.tempered
    assert np.all(grid.cell_distance(belief.map_pose(), w_true) <= 1.0)
    i, j, k = truth_index
    near = (slice(i - 1, i + 2), slice(j - 1, j + 2), slice(k - 1, k + 2))
    prior = Belief.gaussian(grid, sigma)
    assert belief.p[near].sum() > 0.25 and belief.p[near].sum() > 20 * prior.p[near].sum()


@pytest.mark.slow
def test_a_no_contact_sweep_removes_the_swept_cells_and_nothing_else(can):
    geometry, estimator = can
    grid = PoseGrid.around((0.0, 0.0, 0.0), (0.03, 0.03, 0.3), shape=(15, 15, 3))
    prior = Belief.gaussian(grid, (0.03, 0.03, 0.3))
    # The open hand, palm down, sweeps along y at x = +2 cm, 2 cm above the table.
    R = poses.rotation_rpy(np.pi, 0.0, 0.0)
    path = [poses.transform(R, np.array([0.02, y, 0.02 + 0.08 + 0.02])) for y in np.linspace(-0.3, 0.3, 61)]
    observation = _observation(path)
    posterior, _ = estimator.update(prior, observation)
    ratio = posterior.p / prior.p
    ratio /= ratio.max()
    points = swept_points(np.asarray(path), np.zeros((len(path), 8)), max_step=0.003)
    W = grid.poses().reshape(-1, 3)
    depth = np.array([max(0.0, -_can_sd(points - [w[0], w[1], 0.0]).min()) for w in W]).reshape(grid.shape)
    clear = np.array([_can_sd(points - [w[0], w[1], 0.0]).min() for w in W]).reshape(grid.shape) > 0.003
    swept = depth > 0.03      # well past d_max = 4 sigma_p = 2 cm: the likelihood sits on its floor exp(-8)
    assert swept.any() and clear.any()
    assert ratio[swept] == pytest.approx(np.exp(-8.0), rel=1e-6)
    assert ratio[clear] == pytest.approx(1.0, abs=1e-9)


def test_a_contact_concentrates_mass_on_poses_whose_surface_passes_through_it(can):
    geometry, estimator = can
    grid = PoseGrid.around((0.0, 0.0, 0.0), (0.03, 0.03, 0.3), shape=(25, 25, 5))
    prior = Belief.gaussian(grid, (0.03, 0.03, 0.3))
    contact = Contact("f1_tip_ft", "fingertip_ft", p_W=np.array([-0.04, 0.01, 0.06]), n_W=np.array([-1.0, 0.0, 0.0]))
    posterior, _ = estimator.update(prior, _observation(_far_away(), [contact]))
    W = grid.poses()
    distance = np.abs(_can_sd(contact.p_W - np.stack([W[..., 0], W[..., 1], np.zeros(W.shape[:3])], axis=-1)))
    through = distance < 0.01    # two fingertip sigmas
    assert prior.mass_where(through) < 0.35
    assert posterior.mass_where(through) > 0.9
    # The normal says the surface faces -x: the can's centre is on the +x side of the contact.
    mean = posterior.mean()
    assert mean[0] > contact.p_W[0] + 0.02


@pytest.mark.slow
def test_a_symmetric_object_keeps_a_symmetric_belief(can):
    geometry, estimator = can
    grid = PoseGrid((0.0, 0.0, 0.0), (0.04, 0.04, np.pi), shape=(15, 15, 12))
    prior = Belief(grid, Belief.gaussian(PoseGrid((0.0, 0.0, 0.0), (0.04, 0.04, 0.1), shape=(15, 15, 1)),
                                         (0.02, 0.02, 1.0)).p.repeat(12, axis=2))
    executor = GeometricExecutor(estimator.observation_model.sdf, START)
    wrt = goal_wrt(load_object("can"))
    observation = executor.execute(wrt, prior.X_WO_map(), (0.012, -0.008, 0.7))
    posterior, _ = estimator.update(prior, observation)
    symmetrised = np.repeat(posterior.p.mean(axis=2, keepdims=True), grid.shape[2], axis=2)
    # Equal along theta up to the signed-distance grid's own anisotropy: total variation distance from the
    # theta-averaged belief below 2 % (the update itself moved the belief by far more than that).
    assert 0.5 * np.abs(posterior.p - symmetrised).sum() < 0.02
    assert 0.5 * np.abs(posterior.p - prior.p).sum() > 0.3
    assert posterior.entropy() < prior.entropy() - 0.5


def test_an_impossible_observation_leaves_a_valid_belief_and_warns(can):
    geometry, estimator = can
    grid = PoseGrid.around((0.0, 0.0, 0.0), (0.01, 0.01, 0.05))
    prior = Belief.gaussian(grid, (0.01, 0.01, 0.05))
    nowhere = Contact("f2_tip_ft", "fingertip_ft", p_W=np.array([0.6, 0.6, 0.06]), n_W=np.array([0.0, 1.0, 0.0]))
    with pytest.warns(ModelMismatchWarning, match="not explained by any pose"):
        posterior, info = estimator.update(prior, _observation(_far_away(), [nowhere]))
    assert info.tempered and 0 < info.temper_power < 1
    assert np.all(np.isfinite(posterior.p)) and posterior.p.sum() == pytest.approx(1.0)
    assert posterior.p.max() < 0.5       # not collapsed onto one cell


def test_a_nan_reading_is_refused_naming_the_sensor(can):
    geometry, estimator = can
    grid = PoseGrid.around((0.0, 0.0, 0.0), (0.01, 0.01, 0.05))
    bad = Contact("f3_tip_ft", "fingertip_ft", p_W=np.array([np.nan, 0.0, 0.06]), n_W=np.array([0.0, 1.0, 0.0]))
    with pytest.raises(InvalidObservation, match="f3_tip_ft"):
        estimator.update(Belief.gaussian(grid, (0.01, 0.01, 0.05)), _observation(_far_away(), [bad]))


def test_the_update_is_bayes_rule_on_every_cell(can):
    """SE(b, a, o)(w) ∝ Pr(o | w) b(w) when nothing was touched (no transition): check against the model."""
    geometry, estimator = can
    grid = PoseGrid.around((0.0, 0.0, 0.0), (0.03, 0.03, 0.3), shape=(9, 9, 3))
    prior = Belief.gaussian(grid, (0.03, 0.03, 0.3))
    R = poses.rotation_rpy(np.pi, 0.0, 0.0)
    observation = _observation([poses.transform(R, np.array([0.0, y, 0.16])) for y in np.linspace(-0.2, 0.2, 41)])
    posterior, _ = estimator.update(prior, observation)
    log_l = estimator.observation_model.log_likelihood(observation, grid)
    expected = prior.p * np.exp(log_l - log_l.max())
    assert posterior.p == pytest.approx(expected / expected.sum(), abs=1e-12)


def test_a_finger_touching_when_the_arm_stops_pushes_the_object_once(can):
    """The arm aspect reports every sensor touching when the arm stopped, and the finger already touching
    reports the same reading again in its own aspect: one physical contact, one unit force. The bump model
    moves the object ``metres_per_unit_force`` (1 cm) along ``-n`` per contact, so one push through the centre
    of mass moves it 1 cm (counted twice it moved 2 cm)."""
    from dataclasses import replace

    from wrt_drake.belief.transition import BumpModel

    geometry, estimator = can
    bumped_only = replace(estimator, bump=BumpModel(p_bump=1.0, sigma_bump=0.002))
    com = np.asarray(geometry.center_of_mass, dtype=float)
    touch = Contact("f1_inner_pad", "pad", p_W=np.array([-CAN_RADIUS, 0.0, com[2]]), n_W=np.array([-1.0, 0.0, 0.0]))
    arm_path = [poses.transform(poses.rotation_rpy(np.pi, 0.0, 0.0), np.array([-0.1, 0.0, 0.1]))]
    arm = Aspect(ARM_ASPECT, np.asarray(arm_path), OPEN[None], (touch,), stopped_by_contact=True)
    fingers = [Aspect(f, arm.X_WH_path[-1:], OPEN[None], (touch,) if f == "f1" else (), f == "f1")
               for f in FINGER_ASPECTS]
    observation = Observation("synthetic", np.eye(4), (arm, *fingers), np.zeros(0))
    assert len(observation.contacts) == 2
    grid = PoseGrid(center=(0.0, 0.0, 0.0), half_extent=(0.04, 0.04, 0.2), shape=(41, 41, 21))
    at_origin = np.zeros(grid.shape)
    at_origin[grid.index_of((0.0, 0.0, 0.0))] = 1.0
    moved = bumped_only.predict(Belief(grid, at_origin), observation)
    assert moved.mean()[0] == pytest.approx(0.01, abs=1e-3)
    assert moved.mean()[1] == pytest.approx(0.0, abs=1e-6) and moved.mean()[2] == pytest.approx(0.0, abs=1e-6)
    from wrt_drake.belief.transition import transition_contacts

    assert transition_contacts(observation) == (touch,)


def test_every_sensor_pushes_once_in_an_executed_touch(box):
    """A real execution (the geometric executor) in which fingers already touch when the arm stops: the
    transition sees each sensor once, the readings the likelihood uses."""
    from wrt_drake.belief.observation_model import unique_contacts
    from wrt_drake.belief.transition import transition_contacts
    from wrt_drake.task.wrt_library import wrt_set

    spec, geometry, estimator = box
    executor = GeometricExecutor(estimator.observation_model.sdf, START)
    wrt = next(w for w in wrt_set(spec, geometry) if w.name == "end_touch_minus_x")
    observation = executor.execute(wrt, np.eye(4), np.array([0.01, -0.01, 0.1]))
    sensors = [c.sensor for c in observation.contacts]
    assert len(sensors) > len(set(sensors))          # some sensor reported in two aspects
    pushed = [c.sensor for c in transition_contacts(observation)]
    assert sorted(pushed) == sorted(set(sensors))
    assert [c for _, c in unique_contacts(observation)] == list(transition_contacts(observation))


def test_a_bump_far_narrower_than_a_cell_keeps_the_belief_finite_and_normalised():
    """A fitted spread of 0.4-0.7 mm (the cooler's) on the high level's 1 cm / 7.2 deg cells, with a contact
    whose torque turns the cells near the grid's theta edge 0.5 rad beyond it: every theta centre is then
    more than 38 sigma from the turned pose, each Gaussian weight underflows, and an unguarded normalisation
    is 0/0 (the cooler's first update failed with NaN). The mass must stay finite, normalised, and each
    cell's stay part on the cell itself."""
    from wrt_drake.belief.transition import BumpModel, predict_contact

    grid = PoseGrid(center=(0.0, 0.0, 0.0), half_extent=(0.15, 0.15, np.deg2rad(90.0)), shape=(31, 31, 25))
    rng = np.random.default_rng(0)
    belief = Belief(grid, rng.random(grid.shape))
    model = BumpModel(p_bump=0.12, sigma_stay=0.00038, sigma_bump=0.00072, metres_per_unit_force=0.0,
                      radians_per_unit_torque=1.05)
    points = np.array([[0.2, 0.5, 0.1]])       # 0.5 m off the centre of mass: a torque of ~0.5 about it
    normals = np.array([[1.0, 0.0, 0.0]])
    moved = predict_contact(belief, np.array([0.0, 0.0, 0.05]), points, normals, model)
    assert np.all(np.isfinite(moved.p)) and moved.p.min() >= 0.0
    assert moved.p.sum() == pytest.approx(1.0, abs=1e-12)
    # the stay part is 88 % of each cell's mass on the cell itself (its neighbours are 26 sigma away)
    assert np.all(moved.p >= 0.87 * belief.p - 1e-15)
