"""Thin features (issue 16, item 5): a sweep that misses the giant tea cup's 5 mm handle moves the belief
about the cup's heading. Uses only the estimator's public interface, so the same test runs against code
without the thin-part term (there it fails: the depth term alone moves the headings by less than 1.4x)."""

import numpy as np
import pytest

from wrt_drake.belief.estimator import StateEstimator
from wrt_drake.belief.grid import Belief, PoseGrid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.task.observation import ARM_ASPECT, Aspect, Observation

pytestmark = pytest.mark.xdist_group("geometry")


def finger_down_through(theta0: float, n: int = 30) -> Observation:
    """The floating hand with its fingers open, finger 3 pointing straight down, lowered from 0.30 m to 0.17 m
    (finger 3 then spans z = 4-131 mm) at 0.19 m from the cup's axis along heading ``theta0``: finger 3
    (24 mm thick across the heading, 54 mm wide along it) passes down through the outer half of the handle
    of a cup at heading ``theta0``, and 50 mm or more clear of its body; no contact is felt."""
    u = np.array([np.cos(theta0), np.sin(theta0), 0.0])
    v = np.array([-np.sin(theta0), np.cos(theta0), 0.0])
    X = np.repeat(np.eye(4)[None], n, axis=0)
    X[:, :3, :3] = np.column_stack([v, [0.0, 0.0, -1.0], -u])     # H's y (finger 3) down, H's z inward
    X[:, :3, 3] = 0.19 * u + np.linspace(0.30, 0.17, n)[:, None] * [0.0, 0.0, 1.0]
    arm = Aspect(name=ARM_ASPECT, X_WH_path=X, hand_q_path=np.zeros((n, 8)), contacts=(), stopped_by_contact=False)
    return Observation(wrt_name="finger down", X_WO_assumed=np.eye(4), aspects=(arm,), arm_q_final=np.zeros(0))


@pytest.mark.slow
def test_missing_the_handle_moves_the_heading_belief():
    """A sweep through where the handle would be at heading 12 deg, no contact: with the thin-part term the
    headings whose handle it crosses lose at least a factor 100 of their mass against headings 20 deg or
    more away (the depth term alone, at most 0.32 nats here, moved them by less than a factor 1.4).

    The cup's body and foot are round, so on this grid (x = y = 0, 25 headings over +-30 deg) only the
    handle tells headings apart."""
    estimator = StateEstimator.for_object(object_geometry(load_object("giant_tea_cup")))
    grid = PoseGrid(center=(0.0, 0.0, 0.0), half_extent=(1e-3, 1e-3, np.deg2rad(30.0)), shape=(1, 1, 25))
    prior = Belief.uniform(grid)
    theta0 = np.deg2rad(12.0)
    posterior, info = estimator.update(prior, finger_down_through(theta0))
    assert not info.tempered
    ratio = (posterior.p / prior.p).ravel()
    offset = np.rad2deg(grid.thetas - theta0)
    crossed = np.abs(offset) < 5.0
    far = np.abs(offset) > 20.0
    assert crossed.sum() >= 3 and far.sum() >= 5
    np.testing.assert_allclose(ratio[far], ratio[far][0], rtol=1e-9)    # untouched headings stay alike
    assert ratio[crossed].max() < ratio[far].min() / 100.0
    # and the mass went: at most 1 % of it still on the headings within 5 deg of the crossing
    assert posterior.p.ravel()[crossed].sum() < 0.01
