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


# The numpy formulas spatial computed before it called the compiled kernels: oracles of its behaviour.
def numpy_normalize_quat(q):
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def numpy_project_to_so3(M):
    U, _, Vt = np.linalg.svd(M)
    d = np.sign(np.linalg.det(U @ Vt))
    U = U.copy()
    U[..., :, 2] *= np.where(d == 0.0, 1.0, d)[..., None]
    return U @ Vt


def numpy_geodesic_angle(R1, R2):
    M = np.swapaxes(R1, -1, -2) @ R2
    return np.arctan2(np.linalg.norm(spatial.vee(M), axis=-1), 0.5 * (np.trace(M, axis1=-2, axis2=-1) - 1.0))


def numpy_attitude_error(R, R_d):
    return spatial.vee(np.swapaxes(R, -1, -2) @ R_d)


def test_spatial_is_the_compiled_kernels_row_by_row(rng):
    """Each batched spatial function gives, row for row, what its compiled kernel gives on a state-like row."""
    from rwvtol_gym.vehicles import _compiled

    n = 300
    R, R_d = random_rotations(rng, n), random_rotations(rng, n)
    R_d[:3] = R[:3]  # θ = 0, and angles near 0 and π: the ends of atan2
    R_d[3:6] = R[3:6] @ spatial.rot_z(rng.uniform(-1e-9, 1e-9, 3))
    R_d[6:9] = R[6:9] @ spatial.rot_y(np.pi - rng.uniform(0.0, 1e-9, 3))
    # The env's rows hold R and R_d at offsets (6 in its kinematics row, 12 in its reference row).
    kin, ref = rng.normal(size=(n, 18)), rng.normal(size=(n, 24))
    kin[:, 6:15], ref[:, 12:21] = R.reshape(n, 9), R_d.reshape(n, 9)
    e_R = np.array([_compiled.attitude_error(kin[i], 6, ref[i], 12) for i in range(n)])
    theta = np.array([_compiled.geodesic_angle(kin[i], 6, ref[i], 12) for i in range(n)])
    np.testing.assert_array_equal(spatial.attitude_error(R, R_d), e_R)
    np.testing.assert_array_equal(spatial.geodesic_angle(R, R_d), theta)

    q = rng.normal(size=(n, 4))
    rows = q.copy()
    for i in range(n):
        _compiled.normalize_quaternion(rows[i], 0)
    np.testing.assert_array_equal(spatial.normalize_quat(q), rows)
    R_q = np.array([_compiled.quaternion_to_rotation(*row) for row in rows]).reshape(n, 3, 3)
    np.testing.assert_array_equal(spatial.quat_to_rot(rows), R_q)


def test_spatial_keeps_its_numpy_results_shapes_and_dtypes(rng):
    """Against the numpy formulas to 1e-15, with broadcasting, float32 and list inputs, and 0-d results."""
    R = random_rotations(rng, 60).reshape(4, 15, 3, 3)
    R_d = random_rotations(rng, 15)  # broadcasts against R's leading (4,)
    M = R + 1e-3 * rng.normal(size=R.shape)
    M[0, 0] = np.diag([1.0, 1.0, -1.0])  # a reflection: the determinant fix
    M[0, 1] = 3.0 * rng.normal(size=(3, 3))  # far from SO(3)
    q = rng.normal(size=(4, 15, 4))
    for got, want in [
        (spatial.attitude_error(R, R_d), numpy_attitude_error(R, R_d)),
        (spatial.geodesic_angle(R, R_d), numpy_geodesic_angle(R, R_d)),
        (spatial.project_to_so3(M), numpy_project_to_so3(M)),
        (spatial.normalize_quat(q), numpy_normalize_quat(q)),
        (spatial.geodesic_angle(R_d[0], R[0]), numpy_geodesic_angle(R_d[0], R[0])),
        (spatial.attitude_error(R[1, 2].astype(np.float32), R_d[2].tolist()),
         numpy_attitude_error(R[1, 2].astype(np.float32).astype(float), R_d[2])),
    ]:  # fmt: skip
        assert got.shape == np.shape(want) and got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-15)
    assert isinstance(spatial.geodesic_angle(np.eye(3), np.eye(3)), np.float64)  # a scalar, as before
    q0, M0 = q.copy(), M.copy()
    spatial.normalize_quat(q)
    spatial.project_to_so3(M)
    np.testing.assert_array_equal(q, q0)  # the in-place kernels work on copies
    np.testing.assert_array_equal(M, M0)
    with pytest.raises(ValueError, match="shape"):
        spatial.attitude_error(np.eye(3), np.eye(4))
    with pytest.raises(ValueError, match="shape"):
        spatial.normalize_quat(np.ones(3))


@pytest.mark.parametrize("axis", [None, 0, 1, 2])
def test_rot_to_quat_on_each_pivot_of_shepperds_method(rng, axis):
    # Rotations whose largest of (tr R, R00, R11, R22) is the trace (small angles) or one diagonal entry
    # (near a half turn about that axis), so every branch of the kernel runs; q0 >= 0 picks one of ±q.
    if axis is None:
        R = spatial.euler_zyx_to_rot(rng.uniform(-0.5, 0.5, (50, 3)))
    else:
        R = [spatial.rot_x, spatial.rot_y, spatial.rot_z][axis](np.pi - rng.uniform(0.0, 0.3, 50))
        R = R @ spatial.euler_zyx_to_rot(rng.uniform(-0.1, 0.1, (50, 3)))
    diag = np.stack([np.trace(R, axis1=1, axis2=2), R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]], axis=1)
    assert np.all(np.argmax(diag, axis=1) == (0 if axis is None else axis + 1))
    q = spatial.rot_to_quat(R)
    assert np.all(q[:, 0] >= 0.0)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(spatial.quat_to_rot(q), R, atol=1e-15)
    np.testing.assert_array_equal(spatial.rot_to_quat(R[0]), q[0])  # one matrix = a row of the batch


def test_rot_to_quat_rejects_a_wrong_shape():
    with pytest.raises(ValueError, match="rotation matrices must have shape"):
        spatial.rot_to_quat(np.eye(4))
