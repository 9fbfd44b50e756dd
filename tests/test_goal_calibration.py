"""Calibrating a goal tolerance box: corners of the box against a known success region."""

import numpy as np
import pytest

from wrt_drake.task.goal_calibration import calibrate_tolerance, check_points, corners


def diamond(limit_x, limit_theta):
    """A success region where x and theta offsets add up: |ex| / limit_x + |etheta| / limit_theta <= 1."""
    return lambda e: abs(e[0]) / limit_x + abs(e[2]) / limit_theta <= 1.0 and abs(e[1]) <= 0.02


def test_corners_of_a_box_and_of_a_symmetric_goal():
    box = corners((0.01, 0.02, 0.1), symmetric=False)
    assert len(box) == 8 and len({tuple(c) for c in box}) == 8
    assert all(np.allclose(np.abs(c), (0.01, 0.02, 0.1)) for c in box)
    flat = corners((0.01, 0.02, 0.1), symmetric=True)
    assert len(flat) == 4 and all(c[2] == 0.0 for c in flat)


def inside(result, e) -> bool:
    """Whether ``e`` is in the calibrated region (its shape about its centre)."""
    from wrt_drake.task.goal import SHAPE_EXPONENTS, inside_shape

    u = np.abs(np.asarray(e) - result.center) / result.calibrated
    return bool(inside_shape(u, SHAPE_EXPONENTS[result.shape]))


def test_where_offsets_add_up_a_diamond_through_the_axis_ends_is_chosen():
    succeeds = diamond(limit_x=0.02, limit_theta=0.2)
    # Each axis alone is fine up to its end, but the box's corner (0.016, *, 0.16) is far outside the diamond.
    result = calibrate_tolerance((0.016, 0.015, 0.16), succeeds)
    assert result.holds and result.shape == "diamond"
    assert np.allclose(result.calibrated, (0.016, 0.015, 0.16))   # the axis ends needed no shrinking
    assert any(not ok for _, ok in result.trials)                 # the box and the ellipsoid were refused
    rng = np.random.default_rng(0)
    samples = rng.uniform(-1, 1, (4000, 3)) * (0.016, 0.015, 0.16)
    assert all(succeeds(e) for e in samples if inside(result, e))  # the whole region really succeeds


def test_a_round_success_region_gets_an_ellipsoid():
    def succeeds(e):
        return (e[0] / 0.01) ** 2 + (e[1] / 0.02) ** 2 + (e[2] / 0.1) ** 2 <= 1.0 + 1e-9

    result = calibrate_tolerance((0.01, 0.02, 0.1), succeeds)
    assert result.holds and result.shape == "ellipsoid"
    assert np.allclose(result.calibrated, (0.01, 0.02, 0.1))


def test_a_region_thinner_than_a_diamond_shrinks_the_axes_that_matter():
    def succeeds(e):   # star-shaped: the ends of x and theta succeed, their mixtures far less
        return np.sqrt(abs(e[0]) / 0.02) + np.sqrt(abs(e[2]) / 0.2) <= 1.0 and abs(e[1]) <= 0.02

    result = calibrate_tolerance((0.02, 0.02, 0.2), succeeds, max_rounds=12)
    assert result.holds and result.shape == "diamond"
    assert all(succeeds(e) for e in check_points(result.center, result.calibrated, "diamond", False))
    assert result.calibrated[1] == pytest.approx(0.02)            # y never mattered: not shrunk
    assert result.calibrated[0] < 0.02 and result.calibrated[2] < 0.2
    assert result.calibrated[0] > 0.8 * 0.005                     # not shrunk past what was needed (1/4)


def test_a_box_that_already_holds_is_kept_and_each_point_checked_once():
    calls = []

    def succeeds(e):
        calls.append(e)
        return True

    result = calibrate_tolerance((0.01, 0.01, 0.1), succeeds)
    assert result.holds and result.shape == "box" and np.allclose(result.calibrated, (0.01, 0.01, 0.1))
    # both ends of each axis (the box's vertices), then its 12 edge points and 8 corners
    assert len(calls) == 6 + 12 + 8 and result.failures == []


def test_a_goal_that_never_succeeds_is_reported_as_failing():
    result = calibrate_tolerance((0.01, 0.01, 0.1), lambda e: False, max_rounds=3)
    assert not result.holds
    assert np.all(result.calibrated < result.original)


@pytest.mark.parametrize("bad", [(0.01, 0.0, 0.1), (0.01, float("nan"), 0.1), (0.01, 0.02)])
def test_bad_half_widths_are_refused(bad):
    with pytest.raises(ValueError, match="half_widths"):
        calibrate_tolerance(bad, lambda e: True)


def test_an_axis_that_fails_alone_is_shrunk_first_and_only_it():
    # Success needs |ex| <= 5 mm whatever the others: corners alone would never point at x.
    result = calibrate_tolerance((0.012, 0.02, 0.2), lambda e: abs(e[0]) <= 0.005)
    assert result.holds
    assert 0.005 * 0.8 < result.calibrated[0] <= 0.005
    assert np.allclose(result.calibrated[1:], (0.02, 0.2))


def test_a_lopsided_success_region_gives_a_lopsided_box_that_may_pass_the_start():
    # A guarded approach forgives the hand being far back (-x) more than too far forward (+x).
    def succeeds(e):
        return -0.02 <= e[0] <= 0.004 and abs(e[1]) <= 0.01 and abs(e[2]) <= 0.1

    result = calibrate_tolerance((0.012, 0.012, 0.08), succeeds, grow=2.0, max_rounds=12)
    assert result.holds and result.shape == "box"
    assert -0.02 <= result.lower[0] < -0.012                     # grew past the starting tolerance
    assert 0.004 * 0.8 < result.upper[0] <= 0.004                # the near end, shrunk only as needed
    assert result.center[0] < 0.0 and np.all(result.lower <= 0.0) and np.all(result.upper >= 0.0)
    assert all(succeeds(e) for e in corners(result.calibrated, False, result.center))
    assert all(succeeds(e) for e in np.random.default_rng(1).uniform(-0.03, 0.03, (4000, 3)) if inside(result, e))


def test_grow_below_one_is_refused():
    with pytest.raises(ValueError, match="grow"):
        calibrate_tolerance((0.01, 0.01, 0.1), lambda e: True, grow=0.5)
