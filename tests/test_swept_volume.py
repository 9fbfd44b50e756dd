"""The estimator's region-limited swept-volume sampling agrees with the full sweep inside the region."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from wrt_drake import poses
from wrt_drake.geometry.hand_points import swept_points
from wrt_drake.geometry.swept_volume import _step_bounds, region_swept_points, resample_path


def _path():
    R0 = poses.rotation_rpy(np.pi, 0.0, 0.0)
    R1 = poses.rotation_rpy(0.0, np.pi / 2, 0.0)
    X = [poses.transform(R0, np.array([-0.3, 0.0, 0.4]))]
    for s in np.linspace(0, 1, 40)[1:]:        # a transit that turns the hand, then a straight approach
        X.append(poses.transform(poses.rotation_rpy(np.pi * (1 - s), np.pi / 2 * s, 0.0) if s < 1 else R1,
                                 np.array([-0.3 + 0.1 * s, 0.0, 0.4 - 0.34 * s])))
    for x in np.linspace(-0.2, -0.1, 30)[1:]:
        X.append(poses.transform(R1, np.array([x, 0.0, 0.06])))
    q = np.zeros((len(X), 8))
    return np.stack(X), q


def test_resampled_paths_move_no_point_more_than_the_step():
    X, q = _path()
    Xr, qr = resample_path(X, q, 0.004)
    assert np.all(_step_bounds(Xr, qr) <= 0.004 + 1e-9)
    assert Xr[0] == pytest.approx(X[0]) and Xr[-1] == pytest.approx(X[-1])
    # A densely recorded straight move (every 0.1 mm) keeps only what the step needs.
    R = poses.rotation_rpy(0.0, np.pi / 2, 0.0)
    dense = np.stack([poses.transform(R, np.array([x, 0.0, 0.06])) for x in np.linspace(-0.2, -0.1, 1001)])
    kept, _ = resample_path(dense, np.zeros((1001, 8)), 0.004)
    assert 25 <= len(kept) <= 27


def test_region_sweep_matches_the_full_sweep_inside_the_region():
    X, q = _path()
    step, radius, z_max = 0.004, 0.15, 0.15
    region = region_swept_points(X, q, max_step=step, center_xy=(0.0, 0.0), radius=radius, z_max=z_max,
                                 z_min=-0.01)
    assert len(region) > 100
    assert np.all(np.hypot(region[:, 0], region[:, 1]) <= radius + step)
    assert np.all(region[:, 2] <= z_max + step)
    full = swept_points(X, q, max_step=step)
    inside = full[(np.hypot(full[:, 0], full[:, 1]) < radius - step) & (full[:, 2] < z_max - step)
                  & (full[:, 2] > -0.01 + step)]
    tolerance = np.sqrt(3) * step
    gap_full_to_region, _ = cKDTree(region).query(inside)
    assert gap_full_to_region.max() <= tolerance
    gap_region_to_full, _ = cKDTree(full).query(region)
    assert gap_region_to_full.max() <= tolerance
