"""Compiled attitude helpers shared by the vehicle kernels (numba, one vehicle row at a time).

The vehicle modules keep their equations in per-row kernels (see :mod:`rwvtol_gym.integrators`); what they
share is attitude bookkeeping on a state row, the rotation formulas that :mod:`rwvtol_gym.spatial` (the
batched public API) calls too (tests/test_spatial.py checks spatial against these kernels, and
tests/test_compiled.py the Newton–Schulz projection against the SVD):

- :func:`project_rotation`: the polar factor of ``M`` — the nearest rotation in the Frobenius norm, the same
  matrix as :func:`rwvtol_gym.spatial.project_to_so3` (SVD with the determinant fix) — computed by Newton–Schulz
  iteration when ``M`` is close to a rotation (always, after an integrator step) and by that SVD otherwise;
- :func:`normalize_quaternion` and :func:`quaternion_to_rotation`, the one implementation of ``R(q)``;
- :func:`relative_rotation` ``RᵀR_d``, :func:`attitude_error` ``e_R`` and :func:`geodesic_angle`, the attitude
  errors of the env's observation and reward;
- :func:`kinematics`: the Python side of each vehicle's ``kinematics(state)`` rows (p, ṗ, R, ω).

:mod:`rwvtol_gym.spatial` calls these (through the ``*_rows`` loops) for ``quat_to_rot``, ``normalize_quat``,
``project_to_so3`` (the SVD path), ``attitude_error`` and ``geodesic_angle``, so each formula is written once.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from rwvtol_gym.integrators import row_kernel, row_loop

#: Newton–Schulz is used when every entry of ``MᵀM − I`` is below this (then its spectral norm is below
#: 0.75 < 1, where the iteration converges) and ``det M > 0`` (otherwise the polar factor is a reflection,
#: and the SVD's determinant fix gives the rotation instead).
NEWTON_SCHULZ_RADIUS = 0.25
#: An iteration that starts within this of orthonormality ends at rounding level (the error squares).
_CONVERGED = 1e-9
_MAX_ITERATIONS = 30


@row_kernel
def project_rotation(x: np.ndarray, k: int) -> None:
    """Replace the row-major 3×3 matrix ``M = x[k:k+9]`` by its nearest rotation, in place.

    Newton–Schulz ``X ← X − ½ X (XᵀX − I)`` preserves the singular vectors of ``M`` and drives its singular
    values to 1 quadratically, so it converges to ``U Vᵀ`` of ``M = U Σ Vᵀ``: for ``det M > 0`` that is
    exactly what the SVD with the determinant fix returns (the fix is then the identity). One iteration
    suffices after an RK4 step (``‖MᵀM − I‖ ≈ 1e-13``), against a LAPACK SVD that costs far more than the
    step's four derivatives. Matrices far from a rotation, or with ``det M <= 0``, take the SVD.
    """
    a00, a01, a02 = x[k], x[k + 1], x[k + 2]
    a10, a11, a12 = x[k + 3], x[k + 4], x[k + 5]
    a20, a21, a22 = x[k + 6], x[k + 7], x[k + 8]
    det = a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20) + a02 * (a10 * a21 - a11 * a20)
    converged = False
    if det > 0.0:
        for _ in range(_MAX_ITERATIONS):
            # G = XᵀX − I (symmetric), G[i][j] = Σ_r X[r][i] X[r][j].
            g00 = a00 * a00 + a10 * a10 + a20 * a20 - 1.0
            g11 = a01 * a01 + a11 * a11 + a21 * a21 - 1.0
            g22 = a02 * a02 + a12 * a12 + a22 * a22 - 1.0
            g01 = a00 * a01 + a10 * a11 + a20 * a21
            g02 = a00 * a02 + a10 * a12 + a20 * a22
            g12 = a01 * a02 + a11 * a12 + a21 * a22
            delta = max(abs(g00), abs(g11), abs(g22), abs(g01), abs(g02), abs(g12))
            if not delta < NEWTON_SCHULZ_RADIUS:
                break  # too far from SO(3) (or NaN): the SVD below
            # X ← X − ½ X G, row by row.
            b00 = a00 - 0.5 * (a00 * g00 + a01 * g01 + a02 * g02)
            b01 = a01 - 0.5 * (a00 * g01 + a01 * g11 + a02 * g12)
            b02 = a02 - 0.5 * (a00 * g02 + a01 * g12 + a02 * g22)
            b10 = a10 - 0.5 * (a10 * g00 + a11 * g01 + a12 * g02)
            b11 = a11 - 0.5 * (a10 * g01 + a11 * g11 + a12 * g12)
            b12 = a12 - 0.5 * (a10 * g02 + a11 * g12 + a12 * g22)
            b20 = a20 - 0.5 * (a20 * g00 + a21 * g01 + a22 * g02)
            b21 = a21 - 0.5 * (a20 * g01 + a21 * g11 + a22 * g12)
            b22 = a22 - 0.5 * (a20 * g02 + a21 * g12 + a22 * g22)
            a00, a01, a02, a10, a11, a12, a20, a21, a22 = b00, b01, b02, b10, b11, b12, b20, b21, b22
            if delta < _CONVERGED:
                converged = True
                break
    if converged:
        x[k], x[k + 1], x[k + 2] = a00, a01, a02
        x[k + 3], x[k + 4], x[k + 5] = a10, a11, a12
        x[k + 6], x[k + 7], x[k + 8] = a20, a21, a22
    else:
        _project_rotation_svd(x, k)


@row_loop
def _project_rotation_svd(x: np.ndarray, k: int) -> None:
    # Far from SO(3) or a reflection: R = U diag(1, 1, sign det(U Vᵀ)) Vᵀ, as spatial.project_to_so3.
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = x[k + 3 * i + j]
    U, _, Vt = np.linalg.svd(M)
    d = np.sign(np.linalg.det(U @ Vt))
    if d == 0.0:
        d = 1.0
    for i in range(3):
        U[i, 2] *= d
    R = U @ Vt
    for i in range(3):
        for j in range(3):
            x[k + 3 * i + j] = R[i, j]


@row_kernel
def normalize_quaternion(x: np.ndarray, k: int) -> None:
    """Scale the quaternion ``x[k:k+4]`` to unit norm in place (as :func:`rwvtol_gym.spatial.normalize_quat`)."""
    norm = math.sqrt(x[k] * x[k] + x[k + 1] * x[k + 1] + x[k + 2] * x[k + 2] + x[k + 3] * x[k + 3])
    for j in range(4):
        x[k + j] = x[k + j] / norm


@row_kernel
def quaternion_to_rotation(q0: float, q1: float, q2: float, q3: float) -> tuple[float, ...]:
    """``R(q)`` of a unit quaternion, row-major (the expressions of :func:`rwvtol_gym.spatial.quat_to_rot`)."""
    return (
        q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3,
        2.0 * (q1 * q2 - q0 * q3),
        2.0 * (q0 * q2 + q1 * q3),
        2.0 * (q1 * q2 + q0 * q3),
        q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3,
        2.0 * (q2 * q3 - q0 * q1),
        2.0 * (q1 * q3 - q0 * q2),
        2.0 * (q0 * q1 + q2 * q3),
        q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
    )


@row_kernel
def quaternion_rows_to_rotation(q: np.ndarray, out: np.ndarray) -> None:
    """Rows ``q`` ``(N, 4)`` to row-major ``R(q)`` rows ``out`` ``(N, 9)``: :func:`rwvtol_gym.spatial.quat_to_rot`."""
    for i in range(q.shape[0]):
        R = quaternion_to_rotation(q[i, 0], q[i, 1], q[i, 2], q[i, 3])
        for j in range(9):
            out[i, j] = R[j]


@row_kernel
def rotation_to_quaternion(R: np.ndarray, k: int, q: np.ndarray, m: int) -> None:
    """The unit quaternion (``q0 >= 0``) of the row-major rotation ``R[k:k+9]`` into ``q[m:m+4]``, by Shepperd.

    The pivot is the largest of ``(tr R, R00, R11, R22)`` (the first on a tie), which keeps the division by
    ``s`` well conditioned for every rotation; :func:`rwvtol_gym.spatial.rot_to_quat` is its batch form.
    """
    r00, r01, r02 = R[k], R[k + 1], R[k + 2]
    r10, r11, r12 = R[k + 3], R[k + 4], R[k + 5]
    r20, r21, r22 = R[k + 6], R[k + 7], R[k + 8]
    tr = r00 + r11 + r22
    if tr >= r00 and tr >= r11 and tr >= r22:
        s = 2.0 * math.sqrt(1.0 + tr)
        q0, q1, q2, q3 = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 >= r11 and r00 >= r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        q0, q1, q2, q3 = (r21 - r12) / s, 0.25 * s, (r10 + r01) / s, (r20 + r02) / s
    elif r11 >= r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r22 - r00)
        q0, q1, q2, q3 = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r21 + r12) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        q0, q1, q2, q3 = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    sign = -1.0 if q0 < 0.0 else 1.0
    q[m], q[m + 1], q[m + 2], q[m + 3] = sign * q0, sign * q1, sign * q2, sign * q3


@row_kernel
def rotation_rows_to_quaternion(R: np.ndarray, out: np.ndarray) -> None:
    """:func:`rotation_to_quaternion` of each row-major 3×3 matrix ``R[9n:9n+9]`` into ``out[4n:4n+4]`` (flat)."""
    for n in range(R.shape[0] // 9):
        rotation_to_quaternion(R, 9 * n, out, 4 * n)


@row_loop
def project_rotation_rows_svd(x: np.ndarray) -> None:
    """Replace each row-major 3×3 matrix ``x[9n:9n+9]`` of the flat array ``x`` by its nearest rotation, by SVD.

    The batch form of the SVD path of :func:`project_rotation` (``R = U diag(1, 1, sign det(U Vᵀ)) Vᵀ``), without
    the Newton–Schulz shortcut: :func:`rwvtol_gym.spatial.project_to_so3` calls it.
    """
    for n in range(x.shape[0] // 9):
        _project_rotation_svd(x, 9 * n)


@row_kernel
def normalize_quaternion_rows(x: np.ndarray) -> None:
    """:func:`normalize_quaternion` of each quaternion ``x[4n:4n+4]`` of the flat array ``x``, in place."""
    for n in range(x.shape[0] // 4):
        normalize_quaternion(x, 4 * n)


@row_kernel
def relative_rotation(a: np.ndarray, i: int, b: np.ndarray, j: int) -> tuple[float, ...]:
    """``M = AᵀB`` row-major, of the row-major 3×3 matrices ``A = a[i:i+9]`` and ``B = b[j:j+9]``.

    ``M[r][c] = Σ_k A[k][r] B[k][c]``, summed over k = 0, 1, 2 in that order (the order of the env's
    observation pass, so that it can call this kernel and keep its numbers bit for bit).
    """
    return (
        a[i] * b[j] + a[i + 3] * b[j + 3] + a[i + 6] * b[j + 6],
        a[i] * b[j + 1] + a[i + 3] * b[j + 4] + a[i + 6] * b[j + 7],
        a[i] * b[j + 2] + a[i + 3] * b[j + 5] + a[i + 6] * b[j + 8],
        a[i + 1] * b[j] + a[i + 4] * b[j + 3] + a[i + 7] * b[j + 6],
        a[i + 1] * b[j + 1] + a[i + 4] * b[j + 4] + a[i + 7] * b[j + 7],
        a[i + 1] * b[j + 2] + a[i + 4] * b[j + 5] + a[i + 7] * b[j + 8],
        a[i + 2] * b[j] + a[i + 5] * b[j + 3] + a[i + 8] * b[j + 6],
        a[i + 2] * b[j + 1] + a[i + 5] * b[j + 4] + a[i + 8] * b[j + 7],
        a[i + 2] * b[j + 2] + a[i + 5] * b[j + 5] + a[i + 8] * b[j + 8],
    )


@row_kernel
def _skew_vee(m: tuple[float, ...]) -> tuple[float, float, float]:
    # vee of the skew part ½(M − Mᵀ) of a row-major M.
    return 0.5 * (m[7] - m[5]), 0.5 * (m[2] - m[6]), 0.5 * (m[3] - m[1])


@row_kernel
def attitude_error(a: np.ndarray, i: int, b: np.ndarray, j: int) -> tuple[float, float, float]:
    """``e_R = ½ vee(RᵀR_d − R_dᵀR)`` of ``R = a[i:i+9]`` and ``R_d = b[j:j+9]`` (row-major), body axes.

    The one implementation of :func:`rwvtol_gym.spatial.attitude_error` (report §4.3).
    """
    return _skew_vee(relative_rotation(a, i, b, j))


@row_kernel
def geodesic_angle(a: np.ndarray, i: int, b: np.ndarray, j: int) -> float:
    """Angle (rad, in [0, π]) of ``M = RᵀR_d`` for ``R = a[i:i+9]``, ``R_d = b[j:j+9]``: the distance on SO(3).

    ``atan2(‖vee(M)‖, (tr M − 1)/2)`` rather than ``arccos((tr M − 1)/2)``, which cannot resolve angles below
    ~1e-8. The one implementation of :func:`rwvtol_gym.spatial.geodesic_angle`.
    """
    m = relative_rotation(a, i, b, j)
    e0, e1, e2 = _skew_vee(m)
    return math.atan2(math.sqrt(e0 * e0 + e1 * e1 + e2 * e2), 0.5 * (m[0] + m[4] + m[8] - 1.0))


@row_kernel
def attitude_error_rows(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """:func:`attitude_error` of the matrices ``a[9n:9n+9]``, ``b[9n:9n+9]`` (flat arrays) into ``out[n]``."""
    for n in range(out.shape[0]):
        out[n, 0], out[n, 1], out[n, 2] = attitude_error(a, 9 * n, b, 9 * n)


@row_kernel
def geodesic_angle_rows(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """:func:`geodesic_angle` of the matrices ``a[9n:9n+9]``, ``b[9n:9n+9]`` (flat arrays) into ``out[n]``."""
    for n in range(out.shape[0]):
        out[n] = geodesic_angle(a, 9 * n, b, 9 * n)


def concatenate_blocks(blocks: list[np.ndarray]) -> np.ndarray:
    """State blocks ``(..., k_i)`` broadcast to their common batch shape and joined along the last axis.

    The vehicles' ``make_state``; one state row (every block 1-D, as each reset builds) needs no broadcasting,
    which would cost more than the rest of the call.
    """
    batch = np.broadcast_shapes(*(b.shape[:-1] for b in blocks))
    if not batch:
        return np.concatenate(blocks)
    return np.concatenate([np.broadcast_to(b, batch + b.shape[-1:]) for b in blocks], axis=-1)


#: Layout of :func:`kinematics` rows (every vehicle): world position, world velocity, R row-major, body rates.
KINEMATICS_SIZE = 18


def kinematics(kinematics_rows: Callable[[np.ndarray, np.ndarray], None], state: np.ndarray) -> np.ndarray:
    """``(..., 18)`` rows ``(p, ṗ, R, ω)`` of ``state`` (``(..., n)``) through a vehicle's compiled loop."""
    s = np.asarray(state, dtype=np.float64)
    if s.ndim == 2 and s.flags.c_contiguous:  # the env's (N, n) batch: no reshaping
        out = np.empty((s.shape[0], KINEMATICS_SIZE))
        kinematics_rows(s, out)
        return out
    rows = np.ascontiguousarray(s.reshape(-1, s.shape[-1]))
    out = np.empty((rows.shape[0], KINEMATICS_SIZE))
    kinematics_rows(rows, out)
    return out.reshape(s.shape[:-1] + (KINEMATICS_SIZE,))
