"""The report's hexacopter controller (§4.1): static feedback linearisation of height, PD on Euler angles.

Control law (docs/physics.md §2, "Baseline"), with ``η = (φ, θ, ψ)`` the ZYX Euler angles of ``R`` and
``η̇ = W(η)·ν``::

    T = m·(z̈_d + Kp_z·(z_d − z) + Kd_z·(ż_d − ż) + g) / R33          R33 = cos φ cos θ
    τ = Kp·(η_d − η) + Kd·(η̇_d − η̇)                                 (ψ error wrapped to (−π, π])
    ω_i² = [A⁺·(T, τ)]_i within [0, ω_max²],   ω_i = √ω_i²           (A: the geometry-derived mixer)

Inverting the z dynamics ``z̈ = −g + (T/m)·R33`` makes the height error obey ``ë + Kd_z ė + Kp_z e = 0``
exactly (up to the zero-order hold of the control), whatever the mass: the report's ``Kp_z = 0.1``,
``Kd_z = 1.0`` put its poles at −0.113 and −0.887. The attitude channel is ``I_ii·η̈_i ≈ τ_i`` near level, so
the report's ``Kp = Kd = 0.01`` on its inertia 8.8e−3 give per axis ``s² + 1.136 s + 1.136`` (poles
−0.568 ± 0.902j, ω_n = 1.066 rad/s, ζ = 0.533).

Guards the report does not have (it never reaches them on its own task): ``R33`` is floored at
``Gains.r33_min`` so the thrust never divides by ~0 near a 90° tilt (or a negative ``R33`` upside down);
the thrust is clipped to ``[0, 6 k ω_max²]``; ``θ`` is kept ``0.01 rad`` inside ±π/2 in ``W(η)`` (gimbal
lock); when a rotor would leave ``[0, ω_max]``, :func:`allocate_with_priority` gives up yaw first, then
roll/pitch, instead of clipping each rotor (the report's clip, ``saturation="clip"``, can sacrifice thrust
for an unreachable yaw torque). Unsaturated, both are exactly ``A⁺·(T, τ)``.

Gains. :func:`report_gains` are the report's numbers (for the ``report`` preset). :func:`design_gains`
transplants the report's closed loop to any airframe by pole placement (``scipy.signal.place_poles``): the
same height poles, and per attitude axis the report's normalised poles placed on ``I_ii·η̈ = τ``, which gives
``Kp = Kd = (0.01/8.8e−3)·I_ii = 1.136·I_ii`` (docs/physics.md §2; the report's 0.01 on the Firefly is slow and
oscillatory). :func:`hover_gains` designs faster loops from documented bandwidths for the Hover task.

Outer position loop (an ADDITION to the report's controller, which regulates only z and attitude, so x and y
drift): a PD on x, y gives a desired horizontal acceleration
``a = p̈_d + Kp_xy·(p_d − p) + Kd_xy·(ṗ_d − ṗ)`` (its norm clipped to ``f_z·tan(max_tilt)``), rotated into
the yaw frame ``a' = Rz(−ψ)·a``; with the vertical specific force ``f_z = u_z + g`` of the height loop, the
thrust direction ``(a'_x, a'_y, f_z)`` is realised exactly by ``θ_d = atan2(a'_x, f_z)``,
``φ_d = −atan2(a'_y, √(a'_x² + f_z²))`` (since ``Rz(ψ)ᵀ·R·e3 = (sθ cφ, −sφ, cθ cφ)``), and ``ψ_d`` comes from
the reference. Its gains are placed on the double integrator ``ẍ = a`` (time-scale separation) at a natural
frequency a quarter of the attitude loop's, ζ = 0.9. ``η̇_d`` of the outer loop's roll and pitch is taken as
0 (their derivative would need the jerk of the closed loop).

This module holds the controller only (gains, law, allocation, policy); the report's closed-loop and
open-loop runs, the hover-from-offset run and the figures are in :mod:`baselines.report.hexacopter`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from scipy.signal import place_poles

from baselines.base import BaselinePolicy
from rwvtol_gym.spatial import euler_zyx_rate_matrix, rot_to_euler_zyx
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import hexacopter

#: Position-loop natural frequency as a fraction of the attitude loop's (time-scale separation).
POSITION_BANDWIDTH_RATIO = 0.25
#: Damping ratio of the designed position and (in :func:`hover_gains`) height loops.
POSITION_DAMPING = 0.9
#: Margin kept from θ = ±π/2 where W(η) is singular (rad).
_GIMBAL_MARGIN = 0.01


@dataclass(frozen=True)
class Gains:
    """Gains of the feedback-linearising controller.

    Height and position gains act on accelerations (the loops are linearised), attitude gains produce
    torques.
    """

    kp_z: float  # Kp_z, 1/s²
    kd_z: float  # Kd_z, 1/s
    kp_attitude: tuple[float, float, float]  # Kp for (φ, θ, ψ), N·m/rad
    kd_attitude: tuple[float, float, float]  # Kd for (φ, θ, ψ), N·m·s/rad
    kp_position: float  # Kp_xy of the outer position loop (addition), 1/s²
    kd_position: float  # Kd_xy of the outer position loop (addition), 1/s
    max_tilt: float = 0.35  # tilt the position loop may ask for, rad
    r33_min: float = 0.25  # floor of R33 = cos φ cos θ in the thrust division (tilt ≈ 75.5°), –

    def __post_init__(self) -> None:
        scalars = {"kp_z": self.kp_z, "kd_z": self.kd_z, "kp_position": self.kp_position,
                   "kd_position": self.kd_position}  # fmt: skip
        for name, value in scalars.items():
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"Gains.{name} must be finite and >= 0, got {value}")
        for name in ("kp_attitude", "kd_attitude"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value) & (value >= 0.0)):
                raise ValueError(f"Gains.{name} must be 3 finite values >= 0, got {getattr(self, name)}")
        if not 0.0 < self.max_tilt < np.pi / 2:
            raise ValueError(f"Gains.max_tilt must be in (0, pi/2), got {self.max_tilt}")
        if not 0.0 < self.r33_min <= 1.0:
            raise ValueError(f"Gains.r33_min must be in (0, 1], got {self.r33_min}")


# ----------------------------------------------------------------------------------------------------------------
# Gain design
def _place_double_integrator(poles: np.ndarray, b: float) -> tuple[float, float]:
    """(Kp, Kd) placing the poles of ``ẍ = b·u``, ``u = −Kp x − Kd ẋ`` (scipy's place_poles)."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [b]])
    K = place_poles(A, B, np.asarray(poles)).gain_matrix
    return float(K[0, 0]), float(K[0, 1])


def _pair(natural_frequency: float, damping: float) -> np.ndarray:
    """The roots of ``s² + 2ζω_n s + ω_n²``."""
    return np.roots([1.0, 2.0 * damping * natural_frequency, natural_frequency**2])


def _natural_frequency(poles: np.ndarray) -> float:
    """ω_n = √(product of the two poles) of a second-order pair."""
    return float(np.sqrt(np.real(np.prod(poles))))


#: The report's gains as printed (§4.1).
_REPORT_KP_Z, _REPORT_KD_Z, _REPORT_KP_ATT, _REPORT_KD_ATT = 0.1, 1.0, 0.01, 0.01
#: Height error poles of the report: roots of s² + Kd_z s + Kp_z (−0.113, −0.887).
REPORT_Z_POLES = np.roots([1.0, _REPORT_KD_Z, _REPORT_KP_Z])
#: Attitude poles of the report per axis on its own inertia: roots of s² + (Kd/I) s + Kp/I (−0.568 ± 0.902j).
REPORT_ATTITUDE_POLES = np.roots(
    [
        1.0,
        _REPORT_KD_ATT / hexacopter.PRESETS["report"].inertia_xx,
        _REPORT_KP_ATT / hexacopter.PRESETS["report"].inertia_xx,
    ]
)


def _position_gains(attitude_poles: np.ndarray, position_poles: np.ndarray | None) -> tuple[float, float]:
    if position_poles is None:
        wn = POSITION_BANDWIDTH_RATIO * _natural_frequency(attitude_poles)
        position_poles = _pair(wn, POSITION_DAMPING)
    return _place_double_integrator(position_poles, 1.0)


def report_gains() -> Gains:
    """The report's gains: Kp_z 0.1, Kd_z 1.0, Kp = Kd = 0.01 on every Euler angle (for ``report``).

    The position loop (not in the report) is designed for the report's attitude poles (see the module
    docstring): ω_n = 0.25·1.066 rad/s, ζ = 0.9.
    """
    kp_xy, kd_xy = _position_gains(REPORT_ATTITUDE_POLES, None)
    return Gains(
        kp_z=_REPORT_KP_Z,
        kd_z=_REPORT_KD_Z,
        kp_attitude=(_REPORT_KP_ATT,) * 3,
        kd_attitude=(_REPORT_KD_ATT,) * 3,
        kp_position=kp_xy,
        kd_position=kd_xy,
    )


def design_gains(
    params: hexacopter.Params,
    attitude_poles: np.ndarray | None = None,
    z_poles: np.ndarray | None = None,
    position_poles: np.ndarray | None = None,
    yaw_poles: np.ndarray | None = None,
) -> Gains:
    """Gains for ``params`` by pole placement; by default the report's closed loop transplanted.

    Each channel is a double integrator after the linearisation: height ``z̈ = u`` (b = 1), attitude axis i
    ``η̈_i = τ_i / I_ii`` (b = 1/I_ii, the near-level model), position ``ẍ = a`` (b = 1). The default poles
    are the report's own (:data:`REPORT_Z_POLES`, :data:`REPORT_ATTITUDE_POLES`), so the attitude gains are
    the report's 0.01 scaled by ``I_ii/8.8e−3`` (``Kp = Kd = 1.136·I_ii``) and ``design_gains(report)``
    equals the report's gains; the position poles default to ω_n = 0.25·ω_n(attitude), ζ = 0.9.

    Args:
        params: The vehicle.
        attitude_poles: Two poles (rad/s) for every attitude axis.
        z_poles: Two poles for the height error.
        position_poles: Two poles for the x, y errors of the outer loop.
        yaw_poles: Two poles for ψ; default the attitude poles.
    """
    att = REPORT_ATTITUDE_POLES if attitude_poles is None else np.asarray(attitude_poles)
    zp = REPORT_Z_POLES if z_poles is None else np.asarray(z_poles)
    yaw = att if yaw_poles is None else np.asarray(yaw_poles)
    kp_z, kd_z = _place_double_integrator(zp, 1.0)
    axes = [_place_double_integrator(poles, 1.0 / inertia)
            for poles, inertia in zip((att, att, yaw), params.inertia_diagonal, strict=True)]  # fmt: skip
    kp_xy, kd_xy = _position_gains(att, position_poles)
    return Gains(
        kp_z=kp_z,
        kd_z=kd_z,
        kp_attitude=tuple(k[0] for k in axes),
        kd_attitude=tuple(k[1] for k in axes),
        kp_position=kp_xy,
        kd_position=kd_xy,
    )


def hover_gains(params: hexacopter.Params, attitude_frequency: float = 8.0, attitude_damping: float = 0.8) -> Gains:
    """Faster gains for holding a full pose (Hover task), designed from bandwidths by pole placement.

    The report's loops are too slow for a 3-D setpoint: with its height poles a 1 m height error is still
    0.37 m after 10 s, and with its attitude poles no PD outer loop decays faster than e^(−0.28 t).
    Design rule:

    - roll and pitch: ω_n = 8 rad/s, ζ = 0.8 (a fifth of the Firefly's motor bandwidth 1/τ_m = 40 rad/s, so
      the lag costs ≈ 11° of phase);
    - height and x, y: ω_n a quarter of that (2 rad/s), ζ = 0.9 (time-scale separation);
    - yaw: the drag torque gives little authority (Firefly: ±0.24 N·m at hover, see :func:`yaw_authority`),
      so ω_n,ψ = min(8, √(τ_z,max/I_zz)) rad/s: a 0.5 rad yaw error then asks for at most half the yaw torque
      available at hover (Firefly 1.55 rad/s, report 4.47 rad/s), ζ = 0.8.

    Args:
        params: The vehicle.
        attitude_frequency: ω_n of roll and pitch (rad/s).
        attitude_damping: ζ of every attitude axis.
    """
    att = _pair(attitude_frequency, attitude_damping)
    outer = _pair(POSITION_BANDWIDTH_RATIO * attitude_frequency, POSITION_DAMPING)
    yaw_frequency = min(attitude_frequency, float(np.sqrt(yaw_authority(params) / params.inertia_zz)))
    yaw = _pair(yaw_frequency, attitude_damping)
    return design_gains(params, attitude_poles=att, z_poles=outer, position_poles=outer, yaw_poles=yaw)


# ----------------------------------------------------------------------------------------------------------------
# Allocation with priorities
def _feasible_fraction(a: np.ndarray, d: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Largest s ≥ 0 with ``lower ≤ a + s·d ≤ upper`` for every rotor (last axis); ``inf`` if d never binds.

    ``a`` is assumed inside the bounds (otherwise the result is 0).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(d > 0.0, (upper - a) / d, np.inf)
        down = np.where(d < 0.0, (lower - a) / d, np.inf)
    return np.maximum(np.min(np.minimum(up, down), axis=-1), 0.0)


def yaw_authority(params: hexacopter.Params) -> float:
    """Largest |τ_z| (N·m) the rotors can add to a level hover (T = m g, τ_x = τ_y = 0) within [0, ω_max].

    Found along the minimum-norm yaw direction ``A⁺·(0, 0, 0, 1)`` of ω²; for the presets' alternating
    layout that is ``3·b·min(2ω_h², 2(ω_max² − ω_h²))``.
    """
    P = _pinv(params)
    hover = P @ np.array([params.mass * params.gravity, 0.0, 0.0, 0.0])
    return float(_feasible_fraction(hover, P[:, 3], np.zeros(6), np.full(6, params.max_rotor_speed**2)))


def allocate_with_priority(
    thrust: np.ndarray,
    torque: np.ndarray,
    params: hexacopter.Params,
    rotor_speed_bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Rotor speeds for (T, τ) that give up yaw first, then roll/pitch, when the rotors saturate.

    ``ω² = A⁺(T, 0, 0, 0) + s_rp·A⁺(0, τ_x, τ_y, 0) + s_y·A⁺(0, 0, 0, τ_z)`` with the largest ``s_rp``, then
    ``s_y``, in [0, 1] that keep every ω_i in its bounds (a guard in the spirit of Faessler et al., RA-L 2017,
    not in the report). Inside the bounds ``s_rp = s_y = 1``: exactly the report's ``A⁺(T, τ)``. The
    report's plain clip can instead trade thrust and roll/pitch for an unreachable yaw torque (the Firefly's
    yaw authority is ±0.24 N·m at hover).

    Args:
        thrust: T (N), shape ``(...)``, in ``[0, 6 k ω_max²]``.
        torque: (τ_x, τ_y, τ_z) body (N·m), shape ``(..., 3)``.
        params: The vehicle.
        rotor_speed_bounds: Per-rotor (low, high) speeds (rad/s), e.g. an env's idle speed; default
            ``[0, ω_max]``.

    Returns:
        Rotor speeds (rad/s) within the bounds, shape ``(..., 6)``.
    """
    T = np.asarray(thrust, dtype=float)
    tau = np.asarray(torque, dtype=float)
    P = _pinv(params)
    if rotor_speed_bounds is None:
        lower, upper = np.zeros(6), np.full(6, params.max_rotor_speed**2)
    else:
        lower, upper = (np.asarray(b, dtype=float) ** 2 for b in rotor_speed_bounds)
    base = T[..., None] * P[:, 0]
    roll_pitch = tau[..., 0:1] * P[:, 1] + tau[..., 1:2] * P[:, 2]
    yaw = tau[..., 2:3] * P[:, 3]
    base = np.clip(base, lower, upper)  # thrust first; it alone may already need the clip near the limits
    w2 = base + roll_pitch + yaw
    if np.all((w2 >= lower) & (w2 <= upper)):
        return np.sqrt(w2)  # nothing saturates (the usual case): the same sums as below with s = 1
    s_rp = np.minimum(_feasible_fraction(base, roll_pitch, lower, upper), 1.0)
    w2 = base + s_rp[..., None] * roll_pitch
    s_y = np.minimum(_feasible_fraction(w2, yaw, lower, upper), 1.0)
    w2 = w2 + s_y[..., None] * yaw
    return np.sqrt(np.clip(w2, lower, upper))


@lru_cache(maxsize=64)
def _pinv(params: hexacopter.Params) -> np.ndarray:
    # A⁺ per (frozen, hashable) Params: the law runs at every control step.
    P = np.linalg.pinv(hexacopter.allocation_matrix(params))
    P.setflags(write=False)
    return P


# ----------------------------------------------------------------------------------------------------------------
# Control law
def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to (−π, π]."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


def _matvec(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    # M @ v as product and sum: rounds the same for one state and a batch (BLAS does not).
    return np.sum(M * v[..., None, :], axis=-1)


def _gimbal_guard(eta: np.ndarray) -> np.ndarray:
    """η with θ kept ``_GIMBAL_MARGIN`` inside ±π/2, where ``W(η)`` (its 1/cos θ) is singular."""
    out = np.array(eta, dtype=float)
    out[..., 1] = np.clip(out[..., 1], -np.pi / 2 + _GIMBAL_MARGIN, np.pi / 2 - _GIMBAL_MARGIN)
    return out


def control_law(
    position: np.ndarray,
    velocity: np.ndarray,
    rotation: np.ndarray,
    body_rates: np.ndarray,
    reference: Reference,
    params: hexacopter.Params,
    gains: Gains,
    position_loop: bool = False,
    saturation: str = "priority",
    rotor_speed_bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Rotor speeds of the feedback-linearising controller (module docstring), batch-first and pure.

    Args:
        position: ξ, world (m), shape ``(..., 3)``.
        velocity: ξ̇, world (m/s), shape ``(..., 3)``.
        rotation: R body → world, shape ``(..., 3, 3)``.
        body_rates: ν (rad/s), shape ``(..., 3)``.
        reference: Desired position/velocity/acceleration (height channel, and x, y with the position loop),
            attitude ``R_d`` and body rates ``ω_d`` (only the yaw of ``R_d`` with the position loop).
        params: The vehicle.
        gains: The gains.
        position_loop: Add the outer x, y loop (not in the report).
        saturation: ``"priority"`` (:func:`allocate_with_priority`: yaw, then roll/pitch give way when the
            rotors saturate) or ``"clip"`` (the report's ``A⁺(T, τ)`` clipped per rotor). The two are
            identical while no rotor saturates, as on the report's task.
        rotor_speed_bounds: Per-rotor (low, high) speeds (rad/s) the priority allocation keeps to (an env's
            command range, which may have an idle speed above 0); default ``[0, ω_max]``.

    Returns:
        Rotor speeds (rad/s) within the bounds, shape ``(..., 6)``: the command of the env.
    """
    if saturation not in ("priority", "clip"):
        raise ValueError(f"saturation must be 'priority' or 'clip', got {saturation!r}")
    p = np.asarray(position, dtype=float)
    v = np.asarray(velocity, dtype=float)
    R = np.asarray(rotation, dtype=float)
    nu = np.asarray(body_rates, dtype=float)
    g = params.gravity

    eta = rot_to_euler_zyx(R)
    eta_dot = _matvec(euler_zyx_rate_matrix(_gimbal_guard(eta)), nu)

    # Height: invert z̈ = −g + (T/m) R33 for z̈ = u_z.
    u_z = (
        reference.acceleration[..., 2]
        + gains.kp_z * (reference.position[..., 2] - p[..., 2])
        + gains.kd_z * (reference.velocity[..., 2] - v[..., 2])
    )
    f_z = u_z + g
    r33 = np.maximum(R[..., 2, 2], gains.r33_min)
    thrust = np.clip(params.mass * f_z / r33, 0.0, params.max_thrust)

    # Desired Euler angles and rates: from the reference, or roll/pitch from the outer position loop.
    eta_ref = rot_to_euler_zyx(reference.rotation)
    omega_d = np.asarray(reference.body_rates, dtype=float)
    if np.any(omega_d):
        eta_dot_ref = _matvec(euler_zyx_rate_matrix(_gimbal_guard(eta_ref)), omega_d)
    else:  # the common setpoint case; W(η_d)·0 = 0 (W is finite after the guard)
        eta_dot_ref = np.zeros(omega_d.shape[:-1] + (3,))
    batch = np.broadcast_shapes(eta.shape, eta_ref.shape)
    eta_d = np.array(np.broadcast_to(eta_ref, batch))
    eta_dot_d = np.array(np.broadcast_to(eta_dot_ref, batch))
    if position_loop:
        a = (
            reference.acceleration[..., :2]
            + gains.kp_position * (reference.position[..., :2] - p[..., :2])
            + gains.kd_position * (reference.velocity[..., :2] - v[..., :2])
        )
        # The loop cannot ask for a downward or weightless thrust: keep f_z ≥ g/2 for the tilt only.
        f_tilt = np.maximum(f_z, 0.5 * g)
        a_max = f_tilt * np.tan(gains.max_tilt)
        norm = np.linalg.norm(a, axis=-1)
        a = a * (np.minimum(1.0, a_max / np.maximum(norm, 1e-300)))[..., None]
        c, s = np.cos(eta[..., 2]), np.sin(eta[..., 2])
        ax = c * a[..., 0] + s * a[..., 1]
        ay = -s * a[..., 0] + c * a[..., 1]
        eta_d[..., 0] = -np.arctan2(ay, np.hypot(ax, f_tilt))
        eta_d[..., 1] = np.arctan2(ax, f_tilt)
        eta_dot_d[..., :2] = 0.0

    e = eta_d - eta
    e[..., 2] = _wrap(e[..., 2])
    torque = np.asarray(gains.kp_attitude) * e + np.asarray(gains.kd_attitude) * (eta_dot_d - eta_dot)
    if saturation == "clip":
        return hexacopter.rotor_speeds_from_wrench(thrust, torque, params)
    return allocate_with_priority(thrust, torque, params, rotor_speed_bounds)


# ----------------------------------------------------------------------------------------------------------------
# Policy
class HexacopterFeedbackLinearization(BaselinePolicy):
    """The report's hexacopter controller as an SB3-style policy over the env's observation.

    Args:
        env: The hexacopter env.
        position_loop: Add the outer x, y position loop (needed for Hover; not in the report).
        gains: Gains; default :func:`hover_gains` with the position loop, else :func:`design_gains` (which
            equals :func:`report_gains` on the ``report`` preset).

    The priority allocation keeps to the env's command range, read from ``env.action_to_command(±1)``
    when the env has it (the hexacopter envs map the actions to an idle-to-maximum speed range).
    """

    vehicle = "Hexacopter"

    def __init__(self, env: Any, position_loop: bool = True, gains: Gains | None = None) -> None:
        super().__init__(env)
        self.position_loop = bool(position_loop)
        if gains is None:
            gains = hover_gains(self.params) if self.position_loop else design_gains(self.params)
        self.gains = gains
        # The env's command range (it may hold an idle speed above 0): the ends of the action box.
        if hasattr(self.env, "action_to_command"):
            ones = np.ones((1, hexacopter.INPUT_SIZE))
            low, high = (np.asarray(self.env.action_to_command(s * ones), float)[0] for s in (-1.0, 1.0))
            self.rotor_speed_bounds = (np.maximum(low, 0.0), np.minimum(high, self.params.max_rotor_speed))
        else:
            self.rotor_speed_bounds = None

    def reset_state(self, batch: int, mask: np.ndarray | None = None) -> None:
        """The law is static: the state is an empty ``(batch, 0)`` array that only records the batch size."""
        self._ctrl_state = np.zeros((batch, 0))

    def control(self, obs: dict[str, Any]) -> np.ndarray:
        """Rotor-speed command (N, 6) in rad/s from decoded observations (world p, v; R; body ν; reference)."""
        return control_law(
            obs["position"],
            obs["velocity"],
            obs["rotation"],
            obs["body_rates"],
            obs["reference"],
            self.params,
            self.gains,
            self.position_loop,
            rotor_speed_bounds=self.rotor_speed_bounds,
        )
