"""The estimator's region-limited swept-volume sampling agrees with the full sweep inside the region."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from wrt_drake import poses
from wrt_drake.geometry import swept_volume
from wrt_drake.geometry.hand_points import HAND_LINKS, hand_link_poses, swept_points
from wrt_drake.geometry.swept_volume import (_step_bounds, region_swept_points, resample_path,
                                             swept_link_poses)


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


def _resample_path_one_slerp_per_piece(X_WH_path, hand_q_path, max_step):
    """The resampling as it was before the batched slerp: :func:`poses.slerp_rotation` for every piece."""
    steps = _step_bounds(X_WH_path, hand_q_path)
    X_out, q_out = [X_WH_path[0]], [hand_q_path[0]]
    travelled = 0.0
    for k in range(1, len(X_WH_path)):
        travelled += steps[k - 1]
        if k < len(X_WH_path) - 1 and travelled + steps[k] <= max_step:
            continue
        pieces = max(1, int(np.ceil(steps[k - 1] / max_step))) if steps[k - 1] > max_step else 1
        X0, X1, q0, q1 = X_WH_path[k - 1], X_WH_path[k], hand_q_path[k - 1], hand_q_path[k]
        for m in range(1, pieces):
            t = m / pieces
            X = np.eye(4)
            X[:3, :3] = poses.slerp_rotation(X0[:3, :3], X1[:3, :3], t)
            X[:3, 3] = (1.0 - t) * X0[:3, 3] + t * X1[:3, 3]
            X_out.append(X)
            q_out.append((1.0 - t) * q0 + t * q1)
        X_out.append(X1)
        q_out.append(q1)
        travelled = 0.0
    return np.stack(X_out), np.stack(q_out)


@pytest.mark.parametrize("R1", [poses.rotation_rpy(0.3, -0.7, 1.1),         # a generic turn
                                poses.rotation_rpy(0.0, 0.0, 1e-10),       # below 1e-9 rad: R0 itself
                                poses.rotation_rpy(np.pi, 0.0, 0.0)])       # a half turn: axis from eigh
def test_a_segment_slerp_is_bit_for_bit_the_one_at_a_time_slerp(R1):
    R0 = poses.rotation_rpy(0.2, 0.1, -0.4)
    R1 = R0 @ R1
    fractions = [m / 7 for m in range(1, 7)]
    for s, R in zip(fractions, poses.slerp_rotations(R0, R1, fractions)):
        assert np.array_equal(R, poses.slerp_rotation(R0, R1, s))
    assert poses.slerp_rotations(R0, R1, []) == []


def test_resampling_is_bit_for_bit_the_one_slerp_per_piece_resampling():
    X, q = _path()
    q = q + np.linspace(0.0, 1.2, len(q))[:, None]          # fingers closing too
    for step in (0.002, 0.004, 0.01):
        Xr, qr = resample_path(X, q, step)
        Xo, qo = _resample_path_one_slerp_per_piece(X, q, step)
        assert np.array_equal(Xr, Xo) and np.array_equal(qr, qo)


def test_link_poses_are_reused_only_for_the_same_path_links_and_step():
    swept_volume._link_pose_memo.clear()
    X, q = _path()
    first = swept_link_poses(X, q, HAND_LINKS, 0.004)
    assert swept_link_poses(X.copy(), q.copy(), HAND_LINKS, 0.004) is first      # the same bytes: reused
    assert not first.flags.writeable
    Xr, qr = resample_path(X, q, 0.004)
    X_HB = hand_link_poses(qr)
    assert np.array_equal(first, np.stack([Xr @ X_HB[name] for name in HAND_LINKS], axis=1))
    moved = X.copy()
    moved[-1, 0, 3] += 1e-9                                  # a changed path, links or step is a new entry
    variants = [swept_link_poses(moved, q, HAND_LINKS, 0.004), swept_link_poses(X, q, HAND_LINKS[:3], 0.004),
                swept_link_poses(X, q, HAND_LINKS, 0.003), swept_link_poses(X, q + 1e-9, HAND_LINKS, 0.004)]
    assert all(v is not first for v in variants)
    assert variants[0][-1, 0, 0, 3] == first[-1, 0, 0, 3] + 1e-9
    assert variants[1].shape[1] == 3 and variants[2].shape[0] > first.shape[0]


def test_the_link_pose_memo_keeps_only_the_last_few_paths():
    swept_volume._link_pose_memo.clear()
    X, q = _path()
    first = swept_link_poses(X, q, HAND_LINKS, 0.004)
    for k in range(swept_volume.LINK_POSE_MEMO_SIZE):
        swept_link_poses(X + 0.001 * (k + 1), q, HAND_LINKS, 0.004)
    assert len(swept_volume._link_pose_memo) == swept_volume.LINK_POSE_MEMO_SIZE
    again = swept_link_poses(X, q, HAND_LINKS, 0.004)
    assert again is not first and np.array_equal(again, first)
