"""Fully actuated geometric PID for the tilting-propeller quadrotor: wrench control with static allocation.

What a practitioner flies on an over-actuated multirotor instead of the report's dynamic feedback
linearisation (§4.3, :mod:`baselines.tiltquad`), in the manner of the tilt-rotor and omnidirectional
controllers of Ryll et al. (2016) and Kamel et al. (Voliro, 2018): the position and attitude loops are
independent, each a PID (Lee-style geometric attitude error, :mod:`baselines.rivals.geometric`), they ask for
a body WRENCH, and a static allocation turns it into rotor speeds and tilt angles. Only measured states enter
the law (no model accelerations, unlike the DFL, whose third-order inversion relies on the model's ``p̈`` and
``ω̇`` and loses the attitude loop under the ±20 % ``mismatch`` condition)::

    F_d = m (p̈_d − k_v e_v − k_x e_x − k_i ξ_x + g e3),     f_B = Rᵀ F_d              position PID, world
          (horizontal part limited to a 0.35 rad tilt of F_d, :data:`MAX_FORCE_TILT`)
    τ_d = −k_R e_R − k_Ω e_Ω − k_I,R ξ_R + Ω × JΩ − J(S(Ω)RᵀR_dΩ_d)                attitude PID, body

Static allocation. Propeller i's thrust and drag torque are linear in its spin axis
``n_i = −sin α_i Rz_i e2 + cos α_i e3``, hence in the eight "virtual inputs" ``c_i = w_i cos α_i`` and
``s_i = w_i sin α_i``: ``(f_B; τ_d) = M (c; s)`` with the CONSTANT 6×8 matrix
``M = [[F(0), D_F(0)], [τ(0), D_τ(0)]]`` (the vehicle's own allocation columns and their α-derivatives at
α = 0, :func:`rwvtol_gym.vehicles.tiltquad.static_allocation`). The minimum-norm ``(c; s) = M⁺ (f_B; τ_d)``
gives each propeller's desired spin and tilt, ``w_i = σ_i·‖(c_i, s_i)‖`` (its own spin direction) and
``α_d,i = atan2(σ_i s_i, σ_i c_i)``, clipped to the tilt stops.

Tilt-rate inputs. The servos take tilt RATES, so the tilt angles are driven to α_d by a proportional servo loop
``α̇ = k_α (α_d − α)`` (clipped to the rate limit and the stops), ``k_α`` = :data:`TILT_SERVO_GAIN`; while the
tilts lag, each rotor is commanded the spin that realises its desired virtual input best at the ACTUAL tilt,
``w_i = c_i cos α_i + s_i sin α_i`` (the projection onto the current spin axis), clipped to the speed range.
At the desired tilt this is exactly ``σ_i‖(c_i, s_i)‖``. This plays the role of the DFL's integrated ``w`` and
``w_α`` (:class:`baselines.tiltquad.TiltQuadDFL`) without a model of the servo-to-acceleration chain.

Gains (designed in code): position poles of ``s³ + k_v s² + k_x s + k_i`` at ω_n = 2.5 rad/s, ζ = 0.9 and
−1.25 s⁻¹ (integral); attitude per body axis ``J_ii·(s³ + …)`` at ω_n = 8 rad/s, ζ = 0.8 and −2 s⁻¹
(:data:`POSITION_POLES`, :data:`ATTITUDE_POLES`). The tilt servo at 20 s⁻¹ (50 ms) is 2.5× the attitude
bandwidth; roll and pitch act mostly through the rotor speeds, which are instantaneous inputs here.
Anti-windup: the position integral may cancel up to 0.5 m g per axis, the attitude integral up to
0.1 m g L per axis (the torque of a tenth of the weight at the arm). The attitude error is saturated at
0.3 rad in the proportional and integral terms (:data:`MAX_ATTITUDE_ERROR`) and the desired force's tilt at
0.35 rad: the Hover env draws attitude errors up to about 1 rad (mostly yaw, which only the tilts can
produce) and position errors up to 1.7 m (k_x·1.7 m ≈ 2 g sideways); unsaturated, the wrench drives every
tilt to its stop and a rotor to its idle speed, and the vehicle turns over (tuning runs on reset seeds
30000–30039, not the benchmark's: 1 of 40 episodes lost nominally and under ``mismatch`` without the
limits, none with them).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from baselines.rivals.geometric import (
    PositionGains,
    attitude_torque,
    desired_force,
    lee_attitude_error,
    limit_tilt,
    saturate_norm,
)
from baselines.rivals.integral import IntegralActionPolicy, cubic_gains
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import tiltquad
from rwvtol_gym.vehicles.tiltquad import Params

#: Position loop poles: the pair (ω_n rad/s, ζ) and the integral pole (s⁻¹).
POSITION_POLES = {"natural_frequency": 2.5, "damping": 0.9, "integral_pole": -1.25}
#: Attitude loop poles per body axis: the pair and the integral pole.
ATTITUDE_POLES = {"natural_frequency": 8.0, "damping": 0.8, "integral_pole": -2.0}
#: k_α of the tilt servo loop α̇ = k_α (α_d − α) (1/s).
TILT_SERVO_GAIN = 20.0
#: Largest tilt of the desired force from the vertical (rad): a third of the realistic preset's tilt stops.
MAX_FORCE_TILT = 0.35
#: Largest attitude error (rad) the proportional term acts on (see :func:`~baselines.rivals.geometric.saturate_norm`).
MAX_ATTITUDE_ERROR = 0.3
#: Anti-windup: fractions of the weight (force) and of the weight's moment at the arm (torque).
FORCE_FRACTION, TORQUE_FRACTION = 0.5, 0.1


def _mv(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.sum(M * v[..., None, :], axis=-1)


def attitude_gains(params: Params) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(k_R, k_Ω, k_I,R)`` per body axis: ``J_ii`` times the coefficients placing :data:`ATTITUDE_POLES`."""
    p = ATTITUDE_POLES
    pair = np.roots([1.0, 2.0 * p["damping"] * p["natural_frequency"], p["natural_frequency"] ** 2])
    kd, kp, ki = cubic_gains(np.append(pair, p["integral_pole"]))
    J = np.array([params.inertia_xx, params.inertia_yy, params.inertia_zz])
    return kp * J, kd * J, ki * J


def allocate(
    body_force: np.ndarray, torque: np.ndarray, tilt_angles: np.ndarray, params: Params, dt: float
) -> np.ndarray:
    """Model inputs ``(w, α̇)`` for a desired body wrench (module docstring), ``(..., 8)``.

    Args:
        body_force: f_B (N, body), ``(..., 3)``.
        torque: τ (N·m, body), ``(..., 3)``.
        tilt_angles: Measured α (rad), ``(..., 4)``.
        params: The vehicle.
        dt: Control period (s): the tilt rate is limited so that ``α + dt·α̇`` stays within the stops.
    """
    c, s, alpha_d = tiltquad.static_allocation(body_force, torque, params)
    alpha = np.asarray(tilt_angles, dtype=float)
    rate = tiltquad.tilt_servo_rates(alpha_d, alpha, params, TILT_SERVO_GAIN, dt)
    sigma = tiltquad.SPIN_DIRECTIONS
    # The spin that best realises (c_i, s_i) along the current spin axis, in the rotor's own direction.
    spin = sigma * (c * np.cos(alpha) + s * np.sin(alpha))
    spin = np.clip(spin, params.rotor_speed_min**2, params.rotor_speed_max**2)
    return np.concatenate([sigma * spin, rate], axis=-1)


def pid_law(
    state: np.ndarray,
    integral: np.ndarray,
    reference: Reference,
    params: Params,
    position_gains: PositionGains,
    attitude: tuple[np.ndarray, np.ndarray, np.ndarray],
    dt: float,
) -> np.ndarray:
    """Model inputs ``(w, α̇)`` of the wrench PID (module docstring), batch-first ``(..., 8)``.

    Args:
        state: Tilt-quad states ``(..., 22)``.
        integral: ``(ξ_x, ξ_R)``: ∫(p − p_d) dt (world, m·s) and ∫e_R dt (body, rad·s), ``(..., 6)``.
        reference: p_d, ṗ_d, p̈_d, R_d, Ω_d, Ω̇_d.
        params: The vehicle.
        position_gains: k_x, k_v, k_i (accelerations).
        attitude: ``(k_R, k_Ω, k_I,R)`` per body axis.
        dt: Control period (s).
    """
    R = tiltquad.rotation(state)
    e_x = tiltquad.position(state) - reference.position
    e_v = tiltquad.velocity(state) - reference.velocity
    F = desired_force(e_x, e_v, integral[..., :3], reference.acceleration, params.mass, params.gravity,
                      position_gains)  # fmt: skip
    F = limit_tilt(F, MAX_FORCE_TILT, 0.5 * params.mass * params.gravity)
    f_B = _mv(np.swapaxes(R, -1, -2), F)
    k_R, k_Omega, k_I = attitude
    torque = attitude_torque(R, tiltquad.body_rates(state), reference.rotation, reference.body_rates,
                             reference.body_accel, params.inertia.diagonal(), k_R, k_Omega, k_I,
                             integral[..., 3:], MAX_ATTITUDE_ERROR)  # fmt: skip
    return allocate(f_B, torque, tiltquad.tilt_angles(state), params, dt)


class TiltQuadGeometricPID(IntegralActionPolicy):
    """Wrench PID with static allocation and tilt servo loops, as an SB3-style policy (module docstring).

    Controller state: ``(ξ_x, ξ_R)`` (m·s world, rad·s body), shape ``(N, 6)``, zero at each episode start.

    Args:
        env: A TiltQuad env (its ``decode_observation`` gives ``tilt_angles``).
        position_gains: Default :data:`POSITION_POLES` placed by :meth:`PositionGains.from_poles`.
    """

    vehicle = "TiltQuad"
    integral_size = 6

    def __init__(self, env: gym.Env, position_gains: PositionGains | None = None) -> None:
        super().__init__(env)
        self.position_gains = position_gains or PositionGains.from_poles(**POSITION_POLES)
        self.attitude = attitude_gains(self.params)
        p = self.params
        weight = p.mass * p.gravity
        self.integral_limit = np.concatenate(
            [
                np.full(3, FORCE_FRACTION * p.gravity / self.position_gains.ki),
                TORQUE_FRACTION * weight * p.arm_length / self.attitude[2],
            ]
        )

    def control(self, obs: dict[str, Any]) -> np.ndarray:
        """Rotor speed magnitudes (rad/s) and tilt rates (rad/s), shape ``(N, 8)``; then advances ξ."""
        state = tiltquad.make_state(obs["position"], obs["velocity"], obs["rotation"], obs["body_rates"],
                                    self.params, tilt_angles=obs["tilt_angles"])  # fmt: skip
        ref = obs["reference"]
        inputs = pid_law(state, self._ctrl_state, ref, self.params, self.position_gains, self.attitude,
                         self.control_dt)  # fmt: skip
        # The attitude error is integrated as the proportional term sees it (saturated): a large initial error
        # must not wind the integral up.
        e_R = saturate_norm(lee_attitude_error(obs["rotation"], ref.rotation), MAX_ATTITUDE_ERROR)
        error = np.concatenate([obs["position"] - ref.position, e_R], axis=-1)
        self.advance_integral(error)
        return tiltquad.inputs_to_command(inputs, self.params)
