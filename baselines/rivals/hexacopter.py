"""Geometric SE(3) tracking with integral action for the hexacopter (Lee, Leok & McClamroch, CDC 2010).

What a practitioner flies instead of the report's Euler-angle feedback linearisation (§4.1,
:mod:`baselines.hexacopter`): the law of :mod:`baselines.rivals.geometric` with an integral of the position
error (Goodarzi, Lee & Lee, JDSMC 2015), so that a constant force (wind, a wrong mass or thrust coefficient)
leaves no steady-state error::

    F_d = m (p̈_d − k_v e_v − k_x e_x − k_i ξ_x + g e3)      (horizontal part limited to a 0.35 rad tilt)
    f   = F_d · R e3,    R_c = [b1_c, b2_c, F_d/‖F_d‖]       (b1_c from the reference's heading)
    M   = −k_R e_R − k_Ω e_Ω + Ω × J Ω                      (e_R, e_Ω against R_c, Ω_c = 0)
    ω   = allocate_with_priority(f, M)                       (the report controller's mixer, idle..max)

Ω_c = 0: the rate of the commanded attitude is not fed forward (it needs the jerk of the closed loop), as the
report controller's position loop also takes η̇_d = 0; on the Hover setpoint and the z = cos t reference
the commanded thrust direction only moves in transients.

Gains (all designed in code, none pasted):

- position: accelerations per unit error, poles of ``s³ + k_v s² + k_x s + k_i`` at the report controller's
  Hover position loop (:func:`baselines.hexacopter.hover_gains`: ω_n = 2 rad/s, ζ = 0.9) plus an integral
  pole at −1 s⁻¹ (a time constant of 1 s, so a 10 s episode integrates out a constant force; slower than the
  pair, so the integral does not eat the loop's phase margin);
- attitude: k_R = Kp, k_Ω = Kd of :func:`baselines.hexacopter.hover_gains` per body axis (roll and pitch
  ω_n = 8 rad/s, ζ = 0.8, a fifth of the Firefly's 40 rad/s motor bandwidth; yaw slowed to the drag-torque
  authority): near hover ``J_ii ë_R,i + k_Ω,i ė_R,i + k_R,i e_R,i = 0``, the same closed loop as the report
  controller's attitude PD;
- anti-windup: ``|k_i ξ_x| ≤ 0.5 g`` per axis, i.e. the integral may cancel a constant force of up to half
  the weight (a +20 % mass with a −20 % thrust coefficient needs 0.5; the 3 m/s wind 0.02 on the Firefly).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from baselines.hexacopter import allocate_with_priority, hover_gains
from baselines.rivals.geometric import PositionGains, attitude_torque, commanded_attitude, desired_force, limit_tilt
from baselines.rivals.integral import IntegralActionPolicy
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import hexacopter

#: Poles of the position loop: the report controller's Hover outer loop (ω_n, ζ) and the integral pole (s⁻¹).
POSITION_POLES = {"natural_frequency": 2.0, "damping": 0.9, "integral_pole": -1.0}
#: The integral may cancel a constant force up to this fraction of the weight (per axis).
DISTURBANCE_FRACTION = 0.5
#: Largest tilt of the desired force (rad): the report controller's position-loop limit.
MAX_TILT = 0.35


def geometric_law(
    position: np.ndarray,
    velocity: np.ndarray,
    rotation: np.ndarray,
    body_rates: np.ndarray,
    integral: np.ndarray,
    reference: Reference,
    params: hexacopter.Params,
    position_gains: PositionGains,
    k_R: np.ndarray,
    k_Omega: np.ndarray,
    rotor_speed_bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Rotor speeds (rad/s) of the geometric law (module docstring), batch-first ``(..., 6)``.

    Args:
        position: p, world (m), ``(..., 3)``.
        velocity: ṗ, world (m/s), ``(..., 3)``.
        rotation: R, body → world, ``(..., 3, 3)``.
        body_rates: Ω, body (rad/s), ``(..., 3)``.
        integral: ξ_x = ∫(p − p_d) dt, world (m·s), ``(..., 3)``.
        reference: p_d, ṗ_d, p̈_d and the heading of R_d.
        params: The vehicle.
        position_gains: k_x, k_v, k_i.
        k_R: Attitude gain per body axis (N·m/rad).
        k_Omega: Rate gain per body axis (N·m·s/rad).
        rotor_speed_bounds: Per-rotor (low, high) speeds for the allocation; default ``[0, ω_max]``.
    """
    e_x = np.asarray(position, dtype=float) - reference.position
    e_v = np.asarray(velocity, dtype=float) - reference.velocity
    m, g = params.mass, params.gravity
    F = desired_force(e_x, e_v, integral, reference.acceleration, m, g, position_gains)
    F = limit_tilt(F, MAX_TILT, 0.5 * m * g)
    R = np.asarray(rotation, dtype=float)
    thrust = np.clip(np.sum(F * R[..., :, 2], axis=-1), 0.0, params.max_thrust)
    R_c = commanded_attitude(F, reference.rotation)
    zero = np.zeros(np.shape(F))
    torque = attitude_torque(R, body_rates, R_c, zero, zero, params.inertia_diagonal, k_R, k_Omega)
    return allocate_with_priority(thrust, torque, params, rotor_speed_bounds)


class HexacopterGeometric(IntegralActionPolicy):
    """Geometric SE(3) tracking with a clamped position integral, as an SB3-style policy (module docstring).

    Controller state: ξ_x = ∫(p − p_d) dt (world, m·s), shape ``(N, 3)``, zero at each episode start.

    Args:
        env: A hexacopter env.
        position_gains: Default :data:`POSITION_POLES` placed by :meth:`PositionGains.from_poles`.
    """

    vehicle = "Hexacopter"
    integral_size = 3

    def __init__(self, env: gym.Env, position_gains: PositionGains | None = None) -> None:
        super().__init__(env)
        self.position_gains = position_gains or PositionGains.from_poles(**POSITION_POLES)
        attitude = hover_gains(self.params)
        self.k_R = np.asarray(attitude.kp_attitude, dtype=float)
        self.k_Omega = np.asarray(attitude.kd_attitude, dtype=float)
        self.integral_limit = np.full(3, DISTURBANCE_FRACTION * self.params.gravity / self.position_gains.ki)
        # The env's command range (an idle speed above 0): the ends of the action box, as the report controller.
        ones = np.ones((1, hexacopter.INPUT_SIZE))
        low, high = (np.asarray(self.env.action_to_command(s * ones), float)[0] for s in (-1.0, 1.0))
        self.rotor_speed_bounds = (np.maximum(low, 0.0), np.minimum(high, self.params.max_rotor_speed))

    def control(self, obs: dict[str, Any]) -> np.ndarray:
        """Rotor-speed command (N, 6) in rad/s from decoded observations; then advances ξ_x."""
        speeds = geometric_law(
            obs["position"], obs["velocity"], obs["rotation"], obs["body_rates"], self._ctrl_state,
            obs["reference"], self.params, self.position_gains, self.k_R, self.k_Omega, self.rotor_speed_bounds,
        )  # fmt: skip
        self.advance_integral(obs["position"] - obs["reference"].position)
        return speeds
