"""Rotations on SO(3): hat/vee, quaternions, ZYX Euler angles, projection and distances.

Conventions (docs/physics.md): a rotation matrix ``R`` maps body coordinates to world coordinates; quaternions are
Hamilton, scalar first ``q = (q0, q1, q2, q3)``, body to world; Euler angles are ZYX,
``R = Rz(psi) @ Ry(theta) @ Rx(phi)``, stored as ``(phi, theta, psi)``.

Every function is batch-first: vectors are ``(..., 3)``, quaternions ``(..., 4)``, matrices ``(..., 3, 3)``,
and leading dimensions broadcast. Where the vehicle models and the env need the same formula (``R(q)``, quaternion
normalisation, the SVD projection, the attitude error and the geodesic angle), it is written once, as a compiled
kernel in :mod:`rwvtol_gym.vehicles._compiled`, and the functions here are its batched wrappers.
"""

from __future__ import annotations

import numpy as np

from rwvtol_gym.vehicles import _compiled

ArrayLike = np.ndarray


def _float_rows(x: ArrayLike, tail: tuple[int, ...], name: str) -> np.ndarray:
    """``x`` as a fresh C-contiguous float64 array whose trailing shape must be ``tail`` (the kernels' rows)."""
    arr = np.array(x, dtype=np.float64, order="C")  # a copy: the in-place kernels must not touch the input
    if arr.ndim < len(tail) or arr.shape[-len(tail) :] != tail:
        raise ValueError(f"{name} must have shape (..., {', '.join(map(str, tail))}), got {arr.shape}")
    return arr


def _matrix_pairs(A: ArrayLike, B: ArrayLike, names: tuple[str, str]) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """``A``, ``B`` ``(..., 3, 3)`` broadcast against each other, flattened for the kernels, and their batch shape."""
    a, b = np.broadcast_arrays(_float_rows(A, (3, 3), names[0]), _float_rows(B, (3, 3), names[1]))
    return np.ascontiguousarray(a).reshape(-1), np.ascontiguousarray(b).reshape(-1), a.shape[:-2]


def hat(v: ArrayLike) -> np.ndarray:
    """Skew-symmetric matrix ``S(v)`` with ``S(v) @ u == cross(v, u)``.

    Args:
        v: Vectors, shape ``(..., 3)``.

    Returns:
        Matrices, shape ``(..., 3, 3)``.
    """
    v = np.asarray(v, dtype=float)
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1] = -v[..., 2]
    S[..., 0, 2] = v[..., 1]
    S[..., 1, 0] = v[..., 2]
    S[..., 1, 2] = -v[..., 0]
    S[..., 2, 0] = -v[..., 1]
    S[..., 2, 1] = v[..., 0]
    return S


def vee(S: ArrayLike) -> np.ndarray:
    """Inverse of :func:`hat` on the skew part of ``S``: ``vee(hat(v)) == v``.

    Args:
        S: Matrices, shape ``(..., 3, 3)``; only their skew-symmetric part is read.

    Returns:
        Vectors, shape ``(..., 3)``.
    """
    S = np.asarray(S, dtype=float)
    return 0.5 * np.stack(
        [S[..., 2, 1] - S[..., 1, 2], S[..., 0, 2] - S[..., 2, 0], S[..., 1, 0] - S[..., 0, 1]], axis=-1
    )


def _elementary_rotation(angle: ArrayLike, axis: int) -> np.ndarray:
    """Rotation about body axis ``axis`` (0, 1, 2 = x, y, z) by ``angle`` (rad), shape ``(..., 3, 3)``.

    Filled in place rather than stacked from nine arrays: a reset draws its attitudes one episode at a time,
    where the stacking was most of the cost.
    """
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    i, j = (axis + 1) % 3, (axis + 2) % 3  # the rotated plane, in the right-handed order
    R = np.zeros(a.shape + (3, 3))
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    R[..., j, j] = c
    return R


def rot_x(angle: ArrayLike) -> np.ndarray:
    """Elementary rotation about x by ``angle`` (rad), shape ``(..., 3, 3)``."""
    return _elementary_rotation(angle, 0)


def rot_y(angle: ArrayLike) -> np.ndarray:
    """Elementary rotation about y by ``angle`` (rad), shape ``(..., 3, 3)``."""
    return _elementary_rotation(angle, 1)


def rot_z(angle: ArrayLike) -> np.ndarray:
    """Elementary rotation about z by ``angle`` (rad), shape ``(..., 3, 3)``."""
    return _elementary_rotation(angle, 2)


def quat_to_rot(q: ArrayLike) -> np.ndarray:
    """Rotation matrix of a unit quaternion (the report's matrix ``Q``).

    Args:
        q: Quaternions ``(q0, q1, q2, q3)``, scalar first, shape ``(..., 4)``. Assumed unit norm.

    Returns:
        ``R(q)``, shape ``(..., 3, 3)``.
    """
    q = np.asarray(q, dtype=np.float64)
    if q.shape[-1:] != (4,):
        raise ValueError(f"quaternions must have 4 entries in their last axis, got shape {q.shape}")
    rows = np.ascontiguousarray(q.reshape(-1, 4))
    R = np.empty((rows.shape[0], 9))
    _compiled.quaternion_rows_to_rotation(rows, R)
    return R.reshape(q.shape[:-1] + (3, 3))


def rot_to_quat(R: ArrayLike) -> np.ndarray:
    """Unit quaternion of a rotation matrix, with ``q0 >= 0`` (one of the double cover).

    Uses Shepperd's method: the largest of the four diagonal combinations is the pivot, which keeps the
    division well conditioned for every rotation (the compiled row kernel
    :func:`rwvtol_gym.vehicles._compiled.rotation_to_quaternion`).

    Args:
        R: Rotation matrices, shape ``(..., 3, 3)``.

    Returns:
        Quaternions, shape ``(..., 4)``.

    Raises:
        ValueError: If ``R`` is not of shape ``(..., 3, 3)``.
    """
    R = np.ascontiguousarray(R, dtype=np.float64)
    if R.ndim < 2 or R.shape[-2:] != (3, 3):
        raise ValueError(f"rotation matrices must have shape (..., 3, 3), got {R.shape}")
    q = np.empty(R.shape[:-2] + (4,))
    _compiled.rotation_rows_to_quaternion(R.reshape(-1), q.reshape(-1))
    return q


def quat_multiply(p: ArrayLike, q: ArrayLike) -> np.ndarray:
    """Hamilton product ``p ⊗ q`` of quaternions, shape ``(..., 4)``."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    p0, pv = p[..., :1], p[..., 1:]
    q0, qv = q[..., :1], q[..., 1:]
    scalar = p0 * q0 - np.sum(pv * qv, axis=-1, keepdims=True)
    vector = p0 * qv + q0 * pv + np.cross(pv, qv)
    return np.concatenate([scalar, vector], axis=-1)


def quat_rate_matrix(q: ArrayLike) -> np.ndarray:
    """The matrix ``E(q)`` of ``q̇ = E(q) ν`` for body rates ``ν`` (equals ``½ q ⊗ (0, ν)``).

    Args:
        q: Quaternions, shape ``(..., 4)``.

    Returns:
        ``E(q)``, shape ``(..., 4, 3)``.
    """
    q = np.asarray(q, dtype=float)
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    E = np.stack(
        [-q1, -q2, -q3,
         q0, -q3, q2,
         q3, q0, -q1,
         -q2, q1, q0], axis=-1)  # fmt: skip
    return 0.5 * E.reshape(q.shape[:-1] + (4, 3))


def normalize_quat(q: ArrayLike) -> np.ndarray:
    """Quaternions scaled to unit norm (the report's renormalisation), shape ``(..., 4)``."""
    q = _float_rows(q, (4,), "quaternions")
    _compiled.normalize_quaternion_rows(q.reshape(-1))
    return q


def euler_zyx_to_rot(euler: ArrayLike) -> np.ndarray:
    """``R = Rz(psi) Ry(theta) Rx(phi)`` from ``euler = (phi, theta, psi)``, shape ``(..., 3)`` → ``(..., 3, 3)``."""
    e = np.asarray(euler, dtype=float)
    return rot_z(e[..., 2]) @ rot_y(e[..., 1]) @ rot_x(e[..., 0])


def rot_to_euler_zyx(R: ArrayLike) -> np.ndarray:
    """ZYX Euler angles ``(phi, theta, psi)`` of ``R``; ``theta`` in ``[-pi/2, pi/2]``.

    Singular at ``|theta| = pi/2`` (gimbal lock), where ``phi`` and ``psi`` are not unique.

    Args:
        R: Rotation matrices, shape ``(..., 3, 3)``.

    Returns:
        Angles in rad, shape ``(..., 3)``.
    """
    R = np.asarray(R, dtype=float)
    phi = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    theta = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    psi = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([phi, theta, psi], axis=-1)


def euler_zyx_rate_matrix(euler: ArrayLike) -> np.ndarray:
    """The matrix ``W(η)`` of ``η̇ = W(η) ν`` for ZYX angles ``η`` and body rates ``ν``.

    Args:
        euler: ``(phi, theta, psi)`` in rad, shape ``(..., 3)``. Singular at ``cos(theta) = 0``.

    Returns:
        ``W``, shape ``(..., 3, 3)``.
    """
    e = np.asarray(euler, dtype=float)
    sp, cp = np.sin(e[..., 0]), np.cos(e[..., 0])
    tt, ct = np.tan(e[..., 1]), np.cos(e[..., 1])
    o, z = np.ones_like(sp), np.zeros_like(sp)
    W = np.stack(
        [o, sp * tt, cp * tt,
         z, cp, -sp,
         z, sp / ct, cp / ct], axis=-1)  # fmt: skip
    return W.reshape(e.shape[:-1] + (3, 3))


def project_to_so3(M: ArrayLike) -> np.ndarray:
    """Nearest rotation matrix to ``M`` in the Frobenius norm (orthogonal Procrustes, report §3.2.2).

    ``M = U Σ Vᵀ`` gives ``R = U diag(1, 1, sign det(U Vᵀ)) Vᵀ``; the determinant fix keeps ``det R = +1``
    (a plain ``U Vᵀ`` can be a reflection).

    Args:
        M: Nearly orthonormal matrices, shape ``(..., 3, 3)``.

    Returns:
        Rotation matrices, shape ``(..., 3, 3)``.
    """
    R = _float_rows(M, (3, 3), "M")
    _compiled.project_rotation_rows_svd(R.reshape(-1))
    return R


def geodesic_angle(R1: ArrayLike, R2: ArrayLike) -> np.ndarray:
    """Angle (rad, in ``[0, pi]``) of the rotation ``R1ᵀ R2``: the geodesic distance on SO(3).

    Args:
        R1: Rotation matrices, shape ``(..., 3, 3)``.
        R2: Rotation matrices, shape ``(..., 3, 3)``.

    Returns:
        Angles, shape ``(...)``.
    """
    a, b, batch = _matrix_pairs(R1, R2, ("R1", "R2"))
    angles = np.empty(batch)
    _compiled.geodesic_angle_rows(a, b, angles.reshape(-1))
    return angles[()]  # a float64 scalar for one pair, as numpy's own ufuncs return


def attitude_error(R: ArrayLike, R_d: ArrayLike) -> np.ndarray:
    """Attitude error ``e_R = ½ vee(Rᵀ R_d − R_dᵀ R)`` (report §4.3), shape ``(..., 3)``.

    Zero at ``R = R_d``; to first order equals the rotation vector taking ``R`` to ``R_d`` in body axes.
    """
    a, b, batch = _matrix_pairs(R, R_d, ("R", "R_d"))
    e_R = np.empty(batch + (3,))
    _compiled.attitude_error_rows(a, b, e_R.reshape(-1, 3))
    return e_R
