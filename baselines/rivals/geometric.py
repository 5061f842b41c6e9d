"""Geometric tracking control on SE(3) with integral terms (Lee, Leok & McClamroch, CDC 2010), shared pieces.

The laws below are those of Lee et al. (2010) rewritten in the project's frames (world z up, thrust along
+b3 of the body, ``R`` body → world, body rates Ω), with the integral term on the position error of Goodarzi,
Lee & Lee (ASME JDSMC 2015) in its simplest clamped form::

    e_x = p − p_d,   e_v = ṗ − ṗ_d,   ξ̇_x = e_x  (clamped, :mod:`baselines.rivals.integral`)
    F_d = m (p̈_d − k_v e_v − k_x e_x − k_i ξ_x + g e3)                       desired force, world
    e_R = ½ vee(R_dᵀ R − Rᵀ R_d),    e_Ω = Ω − Rᵀ R_d Ω_d
    M   = −k_R e_R − k_Ω e_Ω − k_I,R ξ_R + Ω × J Ω − J (S(Ω) Rᵀ R_d Ω_d − Rᵀ R_d Ω̇_d)      torque, body

(``ξ_R`` only where a controller integrates the attitude error too). The position gains are accelerations per
metre (multiplied by m) so that a vehicle of any mass has the error dynamics ``e⃛ + k_v ë + k_x ė + k_i e = 0``
wherever the force is realised; :func:`baselines.rivals.integral.cubic_gains` places its three poles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baselines.rivals.integral import cubic_gains
from rwvtol_gym.spatial import attitude_error, hat

_E3 = np.array([0.0, 0.0, 1.0])


def _mv(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    # M @ v as product and sum: rounds the same for one row and a batch (BLAS does not).
    return np.sum(M * v[..., None, :], axis=-1)


def _pair(natural_frequency: float, damping: float) -> np.ndarray:
    """The roots of ``s² + 2ζω_n s + ω_n²``."""
    return np.roots([1.0, 2.0 * damping * natural_frequency, natural_frequency**2])


@dataclass(frozen=True)
class PositionGains:
    """Position loop with integral action: accelerations per unit error (``F = m·(…)``).

    Attributes:
        kx: k_x (1/s²).
        kv: k_v (1/s).
        ki: k_i (1/s³).
    """

    kx: float
    kv: float
    ki: float

    @classmethod
    def from_poles(cls, natural_frequency: float, damping: float, integral_pole: float) -> PositionGains:
        """Poles ``−ζω_n ± jω_n√(1 − ζ²)`` and ``integral_pole`` (< 0) of ``s³ + k_v s² + k_x s + k_i``."""
        kv, kx, ki = cubic_gains(np.append(_pair(natural_frequency, damping), integral_pole))
        return cls(kx=kx, kv=kv, ki=ki)

    def poles(self) -> np.ndarray:
        """Closed-loop poles of the position error (s⁻¹)."""
        return np.roots([1.0, self.kv, self.kx, self.ki])


def desired_force(
    position_error: np.ndarray,
    velocity_error: np.ndarray,
    integral: np.ndarray,
    acceleration_d: np.ndarray,
    mass: float,
    gravity: float,
    gains: PositionGains,
) -> np.ndarray:
    """``F_d = m (p̈_d − k_v e_v − k_x e_x − k_i ξ_x + g e3)`` (N, world), batch-first ``(..., 3)``."""
    acc = (
        np.asarray(acceleration_d, dtype=float)
        - gains.kv * np.asarray(velocity_error, dtype=float)
        - gains.kx * np.asarray(position_error, dtype=float)
        - gains.ki * np.asarray(integral, dtype=float)
    )
    return mass * (acc + gravity * _E3)


def lee_attitude_error(rotation: np.ndarray, rotation_d: np.ndarray) -> np.ndarray:
    """Lee's ``e_R = ½ vee(R_dᵀR − RᵀR_d)``: the rotation vector from R_d to R to first order (body axes).

    It is the negative of :func:`rwvtol_gym.spatial.attitude_error` (which points from R to R_d).
    """
    return -attitude_error(rotation, rotation_d)


def attitude_torque(
    rotation: np.ndarray,
    body_rates: np.ndarray,
    rotation_d: np.ndarray,
    body_rates_d: np.ndarray,
    body_accel_d: np.ndarray,
    inertia: np.ndarray,
    k_R: np.ndarray,
    k_Omega: np.ndarray,
    k_I: np.ndarray | None = None,
    integral: np.ndarray | None = None,
    max_error: float | None = None,
) -> np.ndarray:
    """Lee's attitude tracking torque (module docstring), body axes (N·m), ``(..., 3)``.

    Args:
        rotation: R, ``(..., 3, 3)``.
        body_rates: Ω (rad/s), ``(..., 3)``.
        rotation_d: R_d, ``(..., 3, 3)``.
        body_rates_d: Ω_d (rad/s), ``(..., 3)``.
        body_accel_d: Ω̇_d (rad/s²), ``(..., 3)``.
        inertia: Principal inertias (kg·m²), ``(3,)`` (the body axes are principal in every preset).
        k_R: Proportional gain per body axis (N·m/rad), ``(3,)``.
        k_Omega: Rate gain per body axis (N·m·s/rad), ``(3,)``.
        k_I: Integral gain per body axis (N·m/(rad·s)), ``(3,)``; ``None`` for no integral term.
        integral: ξ_R = ∫e_R (rad·s), ``(..., 3)``.
        max_error: Largest ‖e_R‖ (rad) the proportional term acts on (:func:`saturate_norm`); ``None``: no
            limit. A large attitude error then asks for a bounded torque that the actuators can deliver.
    """
    R = np.asarray(rotation, dtype=float)
    Omega = np.asarray(body_rates, dtype=float)
    J = np.asarray(inertia, dtype=float)
    R_rel = np.swapaxes(R, -1, -2) @ np.asarray(rotation_d, dtype=float)  # Rᵀ R_d
    Omega_d_body = _mv(R_rel, np.asarray(body_rates_d, dtype=float))
    e_R = lee_attitude_error(R, rotation_d)
    if max_error is not None:
        e_R = saturate_norm(e_R, max_error)
    e_Omega = Omega - Omega_d_body
    torque = (
        -np.asarray(k_R) * e_R
        - np.asarray(k_Omega) * e_Omega
        + np.cross(Omega, J * Omega)
        - J * (_mv(hat(Omega), Omega_d_body) - _mv(R_rel, np.asarray(body_accel_d, dtype=float)))
    )
    if k_I is not None:
        torque = torque - np.asarray(k_I) * np.asarray(integral, dtype=float)
    return torque


def saturate_norm(v: np.ndarray, limit: float) -> np.ndarray:
    """``v`` scaled down (direction kept) to a Euclidean norm of at most ``limit`` over the last axis."""
    v = np.asarray(v, dtype=float)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return v * np.minimum(1.0, limit / np.maximum(norm, 1e-300))


def commanded_attitude(force: np.ndarray, heading_rotation: np.ndarray) -> np.ndarray:
    """Lee's ``R_c = [b1_c, b2_c, b3_c]``: b3 along the desired force, b1 as close to the heading's x as it can.

    ``b3 = F/‖F‖``, ``b2 = (b3 × b1_d)/‖b3 × b1_d‖`` with ``b1_d = R_ref e1``, ``b1 = b2 × b3``.

    Args:
        force: Desired force (world), ``(..., 3)``; must not be zero or parallel to ``b1_d``.
        heading_rotation: The reference attitude, whose first column gives the heading, ``(..., 3, 3)``.
    """
    F = np.asarray(force, dtype=float)
    b3 = F / np.linalg.norm(F, axis=-1, keepdims=True)
    b1_d = np.asarray(heading_rotation, dtype=float)[..., :, 0]
    b2 = np.cross(b3, b1_d)
    b2 = b2 / np.linalg.norm(b2, axis=-1, keepdims=True)
    b1 = np.cross(b2, b3)
    return np.stack([b1, b2, b3], axis=-1)


def limit_tilt(force: np.ndarray, max_tilt: float, min_lift: float) -> np.ndarray:
    """``force`` with its vertical part at least ``min_lift`` and its tilt from e3 at most ``max_tilt``.

    The horizontal part is scaled down (direction kept) to ``F_z·tan(max_tilt)``: a large initial offset then
    asks for a bounded tilt rather than turning the vehicle over.
    """
    F = np.array(force, dtype=float)
    F[..., 2] = np.maximum(F[..., 2], min_lift)
    horizontal = np.linalg.norm(F[..., :2], axis=-1)
    allowed = F[..., 2] * np.tan(max_tilt)
    F[..., :2] *= (np.minimum(1.0, allowed / np.maximum(horizontal, 1e-300)))[..., None]
    return F
