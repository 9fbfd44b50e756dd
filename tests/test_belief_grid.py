"""The pose grid, belief statistics and the transition model (no simulation, no geometry)."""

import numpy as np
import pytest

from wrt_drake.belief.grid import HIGH_UNCERTAINTY, LOW_UNCERTAINTY, Belief, PoseGrid
from wrt_drake.belief.transition import (POSE_METRIC_M_PER_RAD, BumpModel, ReorientationModel, predict_contact,
                                         predict_reorientation, separable_blur)

GRID = PoseGrid.around((0.0, 0.0, 0.0), HIGH_UNCERTAINTY)


def test_default_grid_is_the_papers_and_centres_are_canonical_poses():
    assert GRID.shape == (31, 31, 25)
    assert GRID.pose((15, 15, 12)) == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)
    assert np.diff(GRID.xs) == pytest.approx(np.full(30, GRID.spacing[0]))
    assert GRID.xs[0] - GRID.spacing[0] / 2 == pytest.approx(-0.15)
    assert GRID.index_of(GRID.pose((3, 20, 7))) == (3, 20, 7)


def test_theta_wraps_when_the_grid_covers_the_circle():
    full = PoseGrid((0.0, 0.0, 0.0), (0.1, 0.1, np.pi), shape=(5, 5, 24))
    assert full.wraps and not GRID.wraps
    assert full.index_of((0.0, 0.0, np.pi - 1e-6)) == (2, 2, 23)
    assert full.index_of((0.0, 0.0, -np.pi + 1e-6)) == (2, 2, 0)
    # A blur on a wrapping grid leaks mass across +-pi; on an interval it cannot.
    p = np.zeros(full.shape)
    p[2, 2, 0] = 1.0
    blurred = separable_blur(p, full, sigma=0.03)
    assert blurred[2, 2, 23] == pytest.approx(blurred[2, 2, 1])


def test_gaussian_prior_has_the_requested_moments():
    belief = Belief.gaussian(PoseGrid.around((0.1, -0.2, 0.3), LOW_UNCERTAINTY, num_sigma=5), LOW_UNCERTAINTY)
    assert belief.p.sum() == pytest.approx(1.0)
    assert belief.mean() == pytest.approx([0.1, -0.2, 0.3], abs=1e-9)
    assert np.sqrt(belief.variance()) == pytest.approx(LOW_UNCERTAINTY, rel=0.03)
    assert belief.map_pose() == pytest.approx([0.1, -0.2, 0.3], abs=1e-9)


def test_circular_mean_and_variance_straddle_pi():
    grid = PoseGrid((0.0, 0.0, 0.0), (0.05, 0.05, np.pi), shape=(3, 3, 36))
    belief = Belief.gaussian(grid, (0.01, 0.01, 0.2), mean=(0.0, 0.0, np.pi))
    assert abs(abs(belief.mean()[2]) - np.pi) < 1e-6
    assert np.sqrt(belief.variance()[2]) == pytest.approx(0.2, rel=0.05)


def test_entropy_of_uniform_and_point_beliefs():
    assert Belief.uniform(GRID).entropy() == pytest.approx(np.log(GRID.num_cells))
    p = np.zeros(GRID.shape)
    p[1, 2, 3] = 1.0
    point = Belief(GRID, p)
    assert point.entropy() == 0.0 and point.map_index() == (1, 2, 3)


def test_sampling_follows_the_belief():
    rng = np.random.default_rng(0)
    belief = Belief.gaussian(GRID, HIGH_UNCERTAINTY)
    samples = belief.sample(rng, 20000)
    assert samples.mean(axis=0) == pytest.approx([0.0, 0.0, 0.0], abs=0.003)
    assert samples.std(axis=0) == pytest.approx(np.sqrt(belief.variance()), rel=0.05)
    again = belief.sample(np.random.default_rng(0), 20000)
    assert np.array_equal(samples, again)


def test_invalid_beliefs_are_refused():
    with pytest.raises(ValueError, match="no mass"):
        Belief(GRID, np.zeros(GRID.shape))
    with pytest.raises(ValueError, match="non-finite"):
        Belief(GRID, np.full(GRID.shape, np.nan))


def test_blur_is_the_pose_metric_gaussian():
    """Brute force: the separable blur equals prod_axis exp(-d_p^2 / 2 sigma^2), normalised per source."""
    grid = PoseGrid((0.0, 0.0, 0.0), (0.03, 0.03, 0.3), shape=(7, 6, 5))
    W = grid.poses().reshape(-1, 3)
    for source in (0, 17, 100, len(W) - 1):
        d2 = ((W - W[source])[:, :2] ** 2).sum(axis=1) + (POSE_METRIC_M_PER_RAD * (W[:, 2] - W[source, 2])) ** 2
        expected = np.exp(-0.5 * d2 / 0.01 ** 2)
        expected /= expected.sum()
        p = np.zeros(grid.num_cells)
        p[source] = 1.0
        assert separable_blur(p.reshape(grid.shape), grid, 0.01).ravel() == pytest.approx(expected, abs=1e-12)


def test_transitions_conserve_probability():
    belief = Belief.gaussian(GRID, LOW_UNCERTAINTY, mean=(0.14, -0.1, 1.4))   # near the grid's edge
    contact = predict_contact(belief, np.array([0.0, 0.0, 0.05]), np.array([[0.1, -0.1, 0.05]]),
                              np.array([[-1.0, 0.0, 0.0]]))
    turned = predict_reorientation(belief, np.array([0.02, 0.0, 0.05]), ReorientationModel(delta_theta=1.0))
    for predicted in (contact, turned):
        assert predicted.p.sum() == pytest.approx(1.0, abs=1e-12)
        assert np.all(predicted.p >= 0)


def test_a_push_from_minus_x_bumps_the_object_toward_plus_x():
    belief = Belief.gaussian(GRID, LOW_UNCERTAINTY)
    model = BumpModel(p_bump=0.5, metres_per_unit_force=0.02)
    pushed = predict_contact(belief, np.zeros(3), np.array([[-0.03, 0.0, 0.05]]), np.array([[-1.0, 0.0, 0.0]]),
                             model)
    # Half the mass moves by 2 cm along +x: the mean moves by 1 cm, y and theta do not.
    assert pushed.mean() == pytest.approx([0.01, 0.0, 0.0], abs=5e-4)
    # An off-centre push along +x at y > 0 turns the object clockwise (negative theta).
    turned = predict_contact(belief, np.zeros(3), np.array([[-0.03, 0.02, 0.05]]), np.array([[-1.0, 0.0, 0.0]]),
                             model)
    assert turned.mean()[2] < -0.005


def test_no_contact_leaves_the_belief_unchanged():
    belief = Belief.gaussian(GRID, HIGH_UNCERTAINTY)
    same = predict_contact(belief, np.zeros(3), np.zeros((0, 3)), np.zeros((0, 3)))
    assert np.array_equal(same.p, belief.p)


def test_reorientation_mixes_fail_success_and_halfway():
    grid = PoseGrid((0.0, 0.0, 0.0), (0.1, 0.1, np.pi), shape=(11, 11, 36))
    belief = Belief.gaussian(grid, (0.005, 0.005, 0.05))
    model = ReorientationModel(delta_theta=np.pi / 2, p_fail=0.2, p_success=0.5, p_between=0.3,
                               sigma_fail=0.005, sigma_success=0.005, sigma_between=0.005)
    turned = predict_reorientation(belief, np.zeros(3), model)
    _, _, pt = turned.marginals()
    near = lambda angle: pt[np.abs(np.angle(np.exp(1j * (grid.thetas - angle)))) < 0.3].sum()
    assert near(0.0) == pytest.approx(0.2, abs=0.05)
    assert near(np.pi / 2) == pytest.approx(0.5, abs=0.05)
    assert near(np.pi / 4) == pytest.approx(0.3, abs=0.05)
