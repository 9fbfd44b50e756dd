"""The WAM's numpy kinematics (DH chain, Jacobian, damped-least-squares IK) against Drake's model and IK, and
the IK cache of :class:`~wrt_drake.systems.wam_kinematics.WamKinematics`."""

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.robot import barrett
from wrt_drake.robot.wam_ik import WamChain, pose_error, rotation_log, solve_dls
from wrt_drake.scenario import Scenario
from wrt_drake.systems import wam_kinematics
from wrt_drake.systems.station import make_kinematics, start_hand_pose
from wrt_drake.systems.wam_kinematics import (ORIENTATION_TOLERANCE_RAD, POSITION_TOLERANCE_M, START_SEEDS,
                                              DrakeWamIk, WamKinematics)

LOWER, UPPER = barrett.WAM_LOWER_LIMITS, barrett.WAM_UPPER_LIMITS
X_WB = poses.transform(poses.rotation_z(0.3), np.array([-0.55, 0.1, -0.1]))


@pytest.fixture(scope="module")
def drake():
    return DrakeWamIk(X_WB, LOWER, UPPER)


def random_q(rng, margin=0.2):
    return rng.uniform(LOWER + margin, UPPER - margin)


def angle_between(R_a, R_b) -> float:
    return float(np.linalg.norm(rotation_log(R_a.T @ R_b)))


def assert_reaches(drake, q, X_target):
    """``q`` puts the model's palm (Drake's FK) at ``X_target`` within the IK's tolerances (Drake's: a box of
    +-1 mm per axis, 0.01 rad) and within the joint limits."""
    X = drake.hand_pose(q)
    assert np.max(np.abs(X[:3, 3] - X_target[:3, 3])) < POSITION_TOLERANCE_M + 1e-9
    assert angle_between(X[:3, :3], X_target[:3, :3]) < ORIENTATION_TOLERANCE_RAD + 1e-6
    assert np.all(q >= LOWER - 1e-9) and np.all(q <= UPPER + 1e-9)


def test_the_chain_is_drakes_model(drake):
    chain, rng = WamChain(X_WB), np.random.default_rng(3)
    for _ in range(20):
        q = random_q(rng, margin=0.0)
        np.testing.assert_allclose(chain.hand_pose(q), drake.hand_pose(q), atol=1e-12)


def test_the_jacobian_is_the_derivative_of_the_hand_pose():
    chain, rng, h = WamChain(X_WB), np.random.default_rng(4), 1e-6
    for _ in range(5):
        q = random_q(rng)
        X, J = chain.hand_pose_and_jacobian(q)
        for i in range(7):
            dq = np.zeros(7)
            dq[i] = h
            X_plus, X_minus = chain.hand_pose(q + dq), chain.hand_pose(q - dq)
            v = (X_plus[:3, 3] - X_minus[:3, 3]) / (2 * h)
            w = rotation_log(X_plus[:3, :3] @ X_minus[:3, :3].T) / (2 * h)
            np.testing.assert_allclose(J[:, i], np.concatenate([v, w]), atol=1e-6)


@pytest.mark.parametrize("angle", [0.0, 1e-5, 0.7, np.pi - 1e-7, np.pi])
def test_rotation_log_inverts_the_rotation_about_an_axis(angle):
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    R = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K      # Rodrigues
    v = rotation_log(R)
    assert np.linalg.norm(v) == pytest.approx(angle, abs=1e-6)
    if angle > 1e-3:
        assert abs(abs(v @ axis) - angle) < 1e-5          # along the axis (either sign at pi)


def test_least_squares_from_a_near_seed_reaches_the_target_like_drakes_ik(drake):
    chain, rng = WamChain(X_WB), np.random.default_rng(5)
    for _ in range(15):
        q_target = random_q(rng)
        X_target = chain.hand_pose(q_target)
        seed = q_target + rng.normal(0.0, 0.03, 7)
        q = solve_dls(chain, X_target, seed, LOWER, UPPER)
        assert q is not None
        assert_reaches(drake, q, X_target)
        assert np.linalg.norm(pose_error(X_target, drake.hand_pose(q))) < 1e-5   # far inside the tolerance
        q_drake = drake.solve(X_target, seed)
        assert q_drake is not None
        # Drake's solution of least joint motion and the least-squares one are the same local solution (Drake's
        # stops at the edge of its tolerance box, up to a few centiradians off in the wrist's joints).
        assert np.max(np.abs(q - q_drake)) < 0.05
        assert np.linalg.norm(q - seed) < np.linalg.norm(q_drake - seed) + 0.05


def test_least_squares_keeps_a_joint_at_its_limit(drake):
    chain = WamChain(X_WB)
    q_target = np.array([0.2, 0.5, 0.1, 1.5, UPPER[4], 0.4, -0.3])   # the wrist's joint 5 at its upper limit
    X_target = chain.hand_pose(q_target)
    seed = q_target + np.array([0.02, -0.02, 0.03, 0.02, -0.01, 0.02, 0.01])
    q = solve_dls(chain, X_target, seed, LOWER, UPPER)
    assert q is not None
    assert_reaches(drake, q, X_target)


def test_an_out_of_reach_target_has_no_solution():
    kin = WamKinematics(X_WB, start_hand_pose(Scenario(robot="wam", wam_base=(-0.55, 0.1, -0.1))))
    X_far = kin.hand_pose(kin.q_start)
    X_far[:3, 3] = X_WB[:3, 3] + np.array([1.6, 0.0, 0.3])        # beyond the arm's 1.0 m reach
    assert solve_dls(kin._chain, X_far, kin.q_start, LOWER, UPPER) is None
    assert kin.solve(X_far, kin.q_start) is None


def test_a_planned_path_follows_its_straight_segment(drake):
    kin = WamKinematics(X_WB, start_hand_pose(Scenario(robot="wam", wam_base=(-0.55, 0.1, -0.1))))
    X_from = kin.hand_pose(kin.q_start)
    X_to = X_from.copy()
    X_to[:3, 3] += np.array([0.12, 0.05, -0.15])
    path = kin.plan(np.stack([X_from, X_to]), kin.q_start)
    for q in path[1:]:
        X = drake.hand_pose(q)
        along = np.clip((X[:3, 3] - X_from[:3, 3]) @ (X_to[:3, 3] - X_from[:3, 3])
                        / np.sum((X_to[:3, 3] - X_from[:3, 3]) ** 2), 0.0, 1.0)
        nearest = X_from[:3, 3] + along * (X_to[:3, 3] - X_from[:3, 3])
        assert np.linalg.norm(X[:3, 3] - nearest) < POSITION_TOLERANCE_M
        assert angle_between(X[:3, :3], X_from[:3, :3]) < ORIENTATION_TOLERANCE_RAD
    assert_reaches(drake, path[-1], X_to)


def test_the_start_configuration_is_drakes_least_motion_one(drake):
    # A far seed goes to the optimiser: least squares from it ended on another branch of the redundancy.
    X_start = start_hand_pose(Scenario(robot="wam", wam_base=(-0.55, 0.1, -0.1)))
    kin = WamKinematics(X_WB, X_start)
    q_drake = drake.solve(X_start, START_SEEDS[0])
    assert q_drake is not None
    assert np.max(np.abs(kin.q_start - q_drake)) < 0.02
    assert_reaches(drake, kin.q_start, X_start)


def test_the_cache_answers_the_same_question_with_the_same_answer_for_every_instance(monkeypatch):
    wam_kinematics.clear_ik_cache()
    kin = make_kinematics(Scenario(robot="wam"))
    X = kin.hand_pose(kin.q_start)
    X[:3, 3] += [0.01, 0.0, -0.01]
    q = kin.solve(X, kin.q_start)
    assert q is not None
    q[:] = 99.0                                    # a caller scribbling on its answer changes no cached one
    calls = []
    monkeypatch.setattr(wam_kinematics, "solve_dls", lambda *args: calls.append(args))
    other = make_kinematics(Scenario(robot="wam"))
    again = other.solve(X.copy(), kin.q_start.copy())
    assert calls == []                            # answered from the cache
    assert np.max(np.abs(again)) < 4.0
    np.testing.assert_allclose(kin.hand_pose(again), X, atol=1e-5)
    moved = make_kinematics(Scenario(robot="wam", wam_base=(-0.55, 0.0, -0.1)))
    moved.solve(moved.hand_pose(moved.q_start), moved.q_start + 0.01)
    assert len(calls) == 1                        # another base is another question
