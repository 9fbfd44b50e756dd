"""Arm kinematics: the gantry's closed form, Cartesian path sampling, WAM inverse kinematics."""

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.kinematics import Unreachable
from wrt_drake.task.paths import densify_cartesian
from wrt_drake.systems.station import make_kinematics, start_hand_pose


def _side_grasp(x, y, z, yaw=0.0):
    return poses.transform(poses.rotation_z(yaw) @ poses.rotation_rpy(0.0, np.pi / 2, 0.0), np.array([x, y, z]))


def test_gantry_round_trip_for_side_top_and_tilted_hands():
    kin = make_kinematics(scenario_from_dict({"robot": "floating"}))
    for X in (_side_grasp(0.1, -0.2, 0.06, yaw=2.0), start_hand_pose(scenario_from_dict({})),
              poses.transform(poses.rotation_rpy(0.0, 2.3, 0.7), np.array([0.0, 0.1, 0.2]))):
        q = kin.solve(X, kin.q_start)
        assert q is not None
        assert kin.hand_pose(q) == pytest.approx(X, abs=1e-9)


def test_densified_path_is_straight_and_evenly_spaced():
    X0, X1 = _side_grasp(-0.2, 0.0, 0.06), _side_grasp(0.0, 0.0, 0.06)
    samples, towards = densify_cartesian(np.stack([X0, X1]), max_step=0.01)
    steps = np.linalg.norm(np.diff(samples[:, :3, 3], axis=0), axis=1)
    assert len(samples) == 21 and steps == pytest.approx(np.full(20, 0.01))
    assert np.allclose(samples[:, 1:3, 3], [0.0, 0.06])
    assert list(towards) == [0] + [1] * 20


def test_gantry_plan_follows_waypoints_in_order():
    kin = make_kinematics(scenario_from_dict({"robot": "floating"}))
    waypoints = np.stack([_side_grasp(-0.25, 0.0, 0.06), _side_grasp(-0.12, 0.0, 0.06)])
    path = kin.plan(waypoints, kin.q_start)
    assert kin.hand_pose(path[0]) == pytest.approx(kin.hand_pose(kin.q_start))
    assert kin.hand_pose(path[-1]) == pytest.approx(waypoints[-1], abs=1e-9)
    # The approach segment is a straight line along world x at constant height.
    approach = np.stack([kin.hand_pose(q)[:3, 3] for q in path if kin.hand_pose(q)[0, 3] > -0.25 + 1e-9])
    assert np.allclose(approach[:, 1:], [0.0, 0.06], atol=1e-9)


@pytest.mark.parametrize("first_z", [0.06, 0.55])
def test_the_floating_hand_turns_at_a_clearance_height_not_beside_the_object(first_z):
    """The transit rises to (or stays at) the higher of the start's and the first waypoint's heights, turns
    there, and only then goes straight down to the first waypoint: below that height, the hand only moves
    vertically above the first waypoint (or, going up, above the start)."""
    kin = make_kinematics(scenario_from_dict({"robot": "floating"}))
    X_start = kin.hand_pose(kin.q_start)
    first = _side_grasp(-0.1, 0.15, first_z, yaw=1.2)
    path = kin.plan(np.stack([first, _side_grasp(0.0, 0.15, first_z, yaw=1.2)]), kin.q_start)
    z_clear = max(X_start[2, 3], first_z)
    hands = [kin.hand_pose(q) for q in path]
    reached = int(np.argmin([np.linalg.norm(X[:3, 3] - first[:3, 3]) for X in hands]))
    for X, q in zip(hands[:reached + 1], path[:reached + 1]):
        if X[2, 3] < z_clear - 1e-9:
            above_first = np.allclose(X[:2, 3], first[:2, 3], atol=1e-9) and np.allclose(X[:3, :3], first[:3, :3])
            above_start = np.allclose(q[[0, 1, 3, 4, 5]], kin.q_start[[0, 1, 3, 4, 5]])
            assert above_first or above_start, f"off the vertical lines at height {X[2, 3]:.3f} m"
    assert hands[reached] == pytest.approx(first, abs=1e-9)
    assert max(X[2, 3] for X in hands[:reached + 1]) == pytest.approx(z_clear)


def test_wam_ik_reaches_a_front_grasp_and_reports_an_unreachable_one():
    kin = make_kinematics(scenario_from_dict({"robot": "wam"}))
    assert kin.within_limits(kin.q_start)
    target = _side_grasp(-0.12, 0.0, 0.06)
    path = kin.plan(np.stack([_side_grasp(-0.22, 0.0, 0.06), target]), kin.q_start)
    X_end = kin.hand_pose(path[-1])
    assert np.linalg.norm(X_end[:3, 3] - target[:3, 3]) < 2e-3
    assert poses.rotation_angle_between(X_end[:3, :3], target[:3, :3]) < 0.02
    assert all(kin.within_limits(q) for q in path)
    with pytest.raises(Unreachable, match="out of reach"):
        kin.plan(np.stack([_side_grasp(1.2, 0.0, 0.06)]), kin.q_start)
