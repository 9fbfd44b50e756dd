"""The shared rotation and angle helpers of :mod:`wrt_drake.poses`."""

import numpy as np
import pytest

from wrt_drake import poses


def random_rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_wrap_angle_lands_in_minus_pi_to_pi_and_keeps_the_direction():
    angles = np.linspace(-20.0, 20.0, 4001)
    wrapped = poses.wrap_angle(angles)
    assert np.all(wrapped >= -np.pi) and np.all(wrapped < np.pi)
    assert np.allclose(np.cos(wrapped), np.cos(angles)) and np.allclose(np.sin(wrapped), np.sin(angles))
    assert poses.wrap_angle(np.pi) == pytest.approx(-np.pi)


@pytest.mark.parametrize("axis", [poses.rotation_x, poses.rotation_y, poses.rotation_z])
def test_rotation_angle_of_a_turn_about_an_axis_is_its_magnitude(axis):
    for a in np.linspace(-3.1, 3.1, 63):
        assert poses.rotation_angle(axis(a)) == pytest.approx(abs(a), abs=1e-7)


def test_rotation_angle_of_a_stack_is_that_of_each_matrix():
    rng = np.random.default_rng(3)
    stack = np.stack([random_rotation(rng) for _ in range(50)]).reshape(5, 10, 3, 3)
    angles = poses.rotation_angle(stack)
    assert angles.shape == (5, 10)
    assert np.array_equal(angles.ravel(), [poses.rotation_angle(R) for R in stack.reshape(-1, 3, 3)])
    assert np.all((angles >= 0.0) & (angles <= np.pi))


def test_rotation_angle_between_is_symmetric_and_zero_for_equal_rotations():
    rng = np.random.default_rng(4)
    for _ in range(50):
        R_a, R_b = random_rotation(rng), random_rotation(rng)
        assert poses.rotation_angle_between(R_a, R_b) == pytest.approx(poses.rotation_angle_between(R_b, R_a))
        assert poses.rotation_angle_between(R_a, R_a) == pytest.approx(0.0, abs=1e-7)
    R = poses.rotation_rpy(0.3, -0.2, 1.0)
    assert poses.rotation_angle_between(R, R @ poses.rotation_z(0.7)) == pytest.approx(0.7)


def test_slerp_goes_along_the_geodesic_at_a_constant_rate():
    rng = np.random.default_rng(5)
    for _ in range(30):
        R0, R1 = random_rotation(rng), random_rotation(rng)
        total = poses.rotation_angle_between(R0, R1)
        assert np.allclose(poses.slerp_rotation(R0, R1, 0.0), R0, atol=1e-12)
        assert np.allclose(poses.slerp_rotation(R0, R1, 1.0), R1, atol=1e-9)
        for s in (0.25, 0.5, 0.8):
            R = poses.slerp_rotation(R0, R1, s)
            assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.linalg.det(R) == pytest.approx(1.0)
            assert poses.rotation_angle_between(R0, R) == pytest.approx(s * total, abs=1e-7)
            assert poses.rotation_angle_between(R, R1) == pytest.approx((1 - s) * total, abs=1e-7)


def test_slerp_handles_no_turn_and_a_half_turn():
    R0 = poses.rotation_rpy(0.1, 0.2, 0.3)
    assert np.array_equal(poses.slerp_rotation(R0, R0, 0.5), R0)
    R1 = R0 @ poses.rotation_x(np.pi)
    half = poses.slerp_rotation(R0, R1, 0.5)
    assert np.allclose(half, R0 @ poses.rotation_x(np.pi / 2), atol=1e-6) or \
        np.allclose(half, R0 @ poses.rotation_x(-np.pi / 2), atol=1e-6)
    assert np.allclose(poses.slerp_rotation(R0, R1, 1.0), R1, atol=1e-9)
