"""Rotations: round trips, orthonormality after projection, and known values."""

import numpy as np
import pytest

from rwvtol_gym import spatial


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def random_rotations(rng, n):
    return spatial.quat_to_rot(spatial.normalize_quat(rng.normal(size=(n, 4))))


def test_hat_vee_cross(rng):
    v, u = rng.normal(size=(2, 50, 3))
    np.testing.assert_allclose(spatial.hat(v) @ u[..., None], np.cross(v, u)[..., None], atol=1e-14)
    np.testing.assert_allclose(spatial.vee(spatial.hat(v)), v, atol=1e-14)


def test_quaternion_rotation_round_trip(rng):
    q = spatial.normalize_quat(rng.normal(size=(200, 4)))
    R = spatial.quat_to_rot(q)
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-13)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-13)
    q_back = spatial.rot_to_quat(R)
    # q and -q are the same rotation: compare up to sign.
    np.testing.assert_allclose(np.abs(np.sum(q * q_back, axis=-1)), 1.0, atol=1e-12)


def test_quaternion_product_matches_matrix_product(rng):
    p, q = spatial.normalize_quat(rng.normal(size=(2, 20, 4)))
    np.testing.assert_allclose(
        spatial.quat_to_rot(spatial.quat_multiply(p, q)),
        spatial.quat_to_rot(p) @ spatial.quat_to_rot(q),
        atol=1e-13,
    )


def test_quat_rate_matrix_is_half_q_times_pure_nu(rng):
    q = spatial.normalize_quat(rng.normal(size=(10, 4)))
    nu = rng.normal(size=(10, 3))
    pure = np.concatenate([np.zeros((10, 1)), nu], axis=1)
    np.testing.assert_allclose(
        (spatial.quat_rate_matrix(q) @ nu[..., None])[..., 0],
        0.5 * spatial.quat_multiply(q, pure),
        atol=1e-14,
    )


def test_euler_zyx_round_trip_and_elementary_rotations(rng):
    e = rng.uniform([-3, -1.5, -3], [3, 1.5, 3], size=(100, 3))
    R = spatial.euler_zyx_to_rot(e)
    np.testing.assert_allclose(spatial.rot_to_euler_zyx(R), e, atol=1e-10)
    np.testing.assert_allclose(spatial.rot_z(np.pi / 2) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(spatial.rot_x(0.1)[1:, 1:], [[np.cos(0.1), -np.sin(0.1)], [np.sin(0.1), np.cos(0.1)]])


def test_euler_rate_matrix_by_finite_differences(rng):
    e = rng.uniform(-0.8, 0.8, size=3)
    nu = rng.normal(size=3)
    R = spatial.euler_zyx_to_rot(e)
    h = 1e-6
    R_next = R @ (np.eye(3) + h * spatial.hat(nu))  # Ṙ = R S(ν)
    e_dot = (spatial.rot_to_euler_zyx(spatial.project_to_so3(R_next)) - e) / h
    np.testing.assert_allclose(spatial.euler_zyx_rate_matrix(e) @ nu, e_dot, atol=1e-5)


def test_projection_is_a_rotation_and_fixes_reflections(rng):
    R = random_rotations(rng, 50)
    M = R + 1e-3 * rng.normal(size=R.shape)
    P = spatial.project_to_so3(M)
    np.testing.assert_allclose(P @ np.swapaxes(P, -1, -2), np.broadcast_to(np.eye(3), P.shape), atol=1e-13)
    np.testing.assert_allclose(np.linalg.det(P), 1.0, atol=1e-13)
    assert np.max(np.abs(P - R)) < 1e-2
    # A reflection (det -1): a plain U Vᵀ would return a reflection; the determinant fix must not.
    P2 = spatial.project_to_so3(np.diag([1.0, 1.0, -1.0]))
    np.testing.assert_allclose(np.linalg.det(P2), 1.0)


def test_geodesic_angle_and_attitude_error():
    R1 = np.eye(3)
    R2 = spatial.rot_x(0.3) @ spatial.rot_y(0.0)
    assert spatial.geodesic_angle(R1, R2) == pytest.approx(0.3, abs=1e-12)
    assert spatial.geodesic_angle(R2, R2) == pytest.approx(0.0, abs=1e-15)
    assert spatial.geodesic_angle(np.eye(3), spatial.rot_z(np.pi)) == pytest.approx(np.pi)
    # small angles are resolved (arccos of the trace would return 0 below ~1e-8)
    assert spatial.geodesic_angle(R1, spatial.rot_y(1e-10)) == pytest.approx(1e-10, rel=1e-6)
    # e_R = ½vee(RᵀR_d − R_dᵀR) = sin(θ)·axis for a rotation of θ about an axis.
    np.testing.assert_allclose(spatial.attitude_error(R1, R2), [np.sin(0.3), 0.0, 0.0], atol=1e-14)
