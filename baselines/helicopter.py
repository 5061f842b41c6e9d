"""The report's helicopter controller (§4.2): decoupled linear state feedback through the mixer inverse.

Control law (report §4.2, docs/physics.md §1 Baseline), written in the project's z-up/FLU frame::

    Γ2 = Γ2* − K1·[x, v_x, θ − θ*, ω2]        longitudinal
    Γ1 = Γ1* − K2·[y, v_y, φ − φ*, ω1]        lateral
    T  = T*  − K3·[z, v_z]                    altitude
    Γ3 = Γ3* − K4·[ψ − ψ_d, ω3] − ΔQ(T)       yaw
    (bT, aT, T_t) = M⁻¹ Γ,  a = aT/T,  b = bT/T

with position and velocity errors (world velocities, as the linear model uses) expressed in the heading frame
``Rz(ψ)`` so that θ, φ (ZYX Euler angles, small) act along them for any yaw; for ψ = 0 this is the report's law
verbatim. ``(T*, Γ*, φ*, θ*)`` is the exact hover trim of the vehicle (zero for the report preset except
``T* = m g``); ``ΔQ(T) = reaction(T) − reaction(T*)`` feeds forward the change of the main-rotor reaction
torque with the commanded thrust (zero when the vehicle has no reaction torque).

Gains:

- ``report`` preset: the report's K1..K4, converted from the report's NED frame to z-up with
  ``K_zup = s_u · K_ned · S`` (``S``, ``s_u`` the state and input signs of
  :data:`rwvtol_gym.vehicles.helicopter.NED_CHANNEL_SIGNS`). Altitude: the report's table writes
  ``v̇_z = … + (T − m g)/m`` with z down, which is inconsistent (thrust up must decrease a down-pointing z);
  docs/physics.md §1 shows K3 = (−0.0236, −1.35) stabilises only in the NED reading ``v̇_z = −(Q/m)v_z −
  (T − m g)/m``, ``T = m g − K3·[z, v_z]`` (poles −0.4356, −0.0120). In z-up that law is
  ``T = m g − K3'·[z, v_z]`` with ``K3' = −K3 = (0.0236, 1.35)``: the flip is explicit in
  :func:`report_gains`. K4 = (0.02, 0.3) as printed (the author's file multiplies it by 20).
- any other airframe: pole placement (``scipy.signal.place_poles``) on :func:`linear_model` at
  :data:`DEFAULT_POLES`: {−1, −2, −3, −4} s⁻¹ for the longitudinal and lateral channels (the report's own
  choice, which reproduces its K1, K2 on its parameters) and {−1, −2} s⁻¹ for altitude and yaw (time
  constants ≈ 1 s, far faster than the report's 83 s altitude mode, far slower than its −300 s⁻¹ yaw mode,
  and within the X-Cell's thrust and flapping limits from the report's initial condition).

This module holds the controller only (gains, law, policy); the report's linear and nonlinear closed-loop
runs, open-loop run and figures are in :mod:`baselines.report.helicopter`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.signal

from baselines.base import BaselinePolicy
from rwvtol_gym.spatial import rot_to_euler_zyx
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import helicopter as heli

CHANNELS = ("longitudinal", "lateral", "altitude", "yaw")

#: Closed-loop poles (s⁻¹) used by :func:`design_gains`.
DEFAULT_POLES: dict[str, tuple[float, ...]] = {
    "longitudinal": (-1.0, -2.0, -3.0, -4.0),
    "lateral": (-1.0, -2.0, -3.0, -4.0),
    "altitude": (-1.0, -2.0),
    "yaw": (-1.0, -2.0),
}

#: The report's gains as printed (§4.2), in its NED frame: K1 longitudinal, K2 lateral, K3 altitude, K4 yaw.
REPORT_GAINS_NED: dict[str, tuple[float, ...]] = {
    "longitudinal": (-0.0024, -0.0191, 0.0543, 0.0141),
    "lateral": (0.0024, 0.0191, 0.0543, 0.0141),
    "altitude": (-0.0236, -1.35),
    "yaw": (0.02, 0.3),
}

#: Thrust floor of the law as a fraction of the weight: keeps a = aT/T finite (never reached in the runs here).
THRUST_FLOOR = 0.05


@dataclass(frozen=True, eq=False)
class HelicopterGains:
    """State-feedback gains in the z-up frame, one row per channel (``u_i = −K_i x_i``).

    Attributes:
        longitudinal: K1 on ``(x, v_x, θ, ω2)``, input Γ2 (N·m per m, m/s, rad, rad/s).
        lateral: K2 on ``(y, v_y, φ, ω1)``, input Γ1.
        altitude: K3 on ``(z, v_z)``, input ``T − T*`` (N per m, m/s).
        yaw: K4 on ``(ψ, ω3)``, input Γ3.
    """

    longitudinal: np.ndarray
    lateral: np.ndarray
    altitude: np.ndarray
    yaw: np.ndarray

    def __getitem__(self, channel: str) -> np.ndarray:
        """The gain row of ``channel`` (one of :data:`CHANNELS`)."""
        if channel not in CHANNELS:
            raise KeyError(f"unknown channel {channel!r}; choose one of {CHANNELS}")
        return getattr(self, channel)


def gains_from_ned(gains_ned: Mapping[str, tuple[float, ...]]) -> HelicopterGains:
    """Convert NED-frame channel gains to the z-up frame: ``K_zup = s_u · K_ned · S``.

    With ``x_zup = S x_ned`` (S diagonal, ±1) and ``u_zup = s_u u_ned``, the law ``u_ned = −K_ned x_ned``
    reads ``u_zup = −(s_u K_ned S) x_zup``.
    """
    out = {}
    for ch in CHANNELS:
        signs, s_u = heli.NED_CHANNEL_SIGNS[ch]
        out[ch] = s_u * np.asarray(gains_ned[ch], dtype=float) * np.asarray(signs)
    return HelicopterGains(**out)


def report_gains() -> HelicopterGains:
    """The report's K1..K4 (NED, :data:`REPORT_GAINS_NED`) in the z-up frame.

    Result: K1 = (0.0024, 0.0191, 0.0543, 0.0141), K2 = (−0.0024, −0.0191, 0.0543, 0.0141),
    K3 = (0.0236, 1.35) (the NED sign flip of z and of the thrust direction), K4 = (0.02, 0.3).
    """
    return gains_from_ned(REPORT_GAINS_NED)


def design_gains(params: heli.Params, poles: Mapping[str, tuple[float, ...]] = DEFAULT_POLES) -> HelicopterGains:
    """Pole placement on each channel of :func:`~rwvtol_gym.vehicles.helicopter.linear_model`.

    For each channel ``ẋ = A x + B u`` the gain K gives ``eig(A − B K) = poles[channel]``
    (``scipy.signal.place_poles``; single input, so K is unique).

    Raises:
        ValueError: If a channel is uncontrollable (e.g. zero hub height) or the poles are invalid.
    """
    model = heli.linear_model(params)
    out = {}
    for ch in CHANNELS:
        A, B = model[ch]
        if np.linalg.matrix_rank(_ctrb(A, B)) < A.shape[0]:
            raise ValueError(f"the {ch} channel is not controllable for these params")
        out[ch] = scipy.signal.place_poles(A, B, np.asarray(poles[ch], dtype=float)).gain_matrix[0]
    return HelicopterGains(**out)


def _ctrb(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    return np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(A.shape[0])])


def closed_loop_matrices(params: heli.Params, gains: HelicopterGains) -> dict[str, np.ndarray]:
    """``A − B K`` of every channel of the linear model."""
    model = heli.linear_model(params)
    return {ch: model[ch][0] - model[ch][1] @ gains[ch][None, :] for ch in CHANNELS}


def default_gains(params: heli.Params) -> HelicopterGains:
    """The report's gains for the report preset, pole-placed gains for any other airframe."""
    return report_gains() if params == heli.PRESETS["report"] else design_gains(params)


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def control_law(state: np.ndarray, reference: Reference, params: heli.Params, gains: HelicopterGains) -> np.ndarray:
    """The report's state feedback (module docstring): inputs ``(T, a, b, T_t)``, batch-first, unsaturated.

    Args:
        state: Helicopter states ``(..., 18)``.
        reference: Setpoint: ``position`` (m, world, ``(..., 3)``), ``velocity`` (m/s, world; zero for
            regulation) and the yaw of ``rotation`` (``(..., 3, 3)``) are used.
        params: Helicopter parameters (trim and mixer).
        gains: Channel gains in the z-up frame.

    Returns:
        Inputs ``(T, a, b, T_t)``, ``(..., 4)``. The thrust is floored at ``THRUST_FLOOR·m g`` so that the
        flapping is defined; saturate with :func:`saturate` before applying.
    """
    s = np.asarray(state, dtype=float)
    T0, a0, b0, Tt0 = heli.hover_inputs(params)
    phi0, theta0, _ = rot_to_euler_zyx(heli.hover_rotation(params))
    gamma0 = heli.wrench_from_inputs(np.array([T0, a0, b0, Tt0]), params)[1:]

    eta = rot_to_euler_zyx(heli.rotation(s))
    phi, theta, psi = eta[..., 0], eta[..., 1], eta[..., 2]
    psi_d = rot_to_euler_zyx(np.asarray(reference.rotation, dtype=float))[..., 2]
    e_p = heli.position(s) - np.asarray(reference.position, dtype=float)
    e_v = heli.velocity(s) - np.asarray(reference.velocity, dtype=float)
    # Heading frame Rz(ψ): the ZYX pitch and roll tilt the thrust along its x and y axes.
    c, sn = np.cos(psi), np.sin(psi)
    ex, ey = c * e_p[..., 0] + sn * e_p[..., 1], -sn * e_p[..., 0] + c * e_p[..., 1]
    vx, vy = c * e_v[..., 0] + sn * e_v[..., 1], -sn * e_v[..., 0] + c * e_v[..., 1]
    w = heli.body_rates(s)

    # Trajectory feedforward (zero for a setpoint): the state (p_d, v_d, tilt_ff, 0) and input Γ_ff that make
    # the reference a solution of the linear model. The rate equations give Γ_ff (the momentum drag acting
    # at drag_height pitches the vehicle), the velocity equations the tilt that carries the acceleration
    # and the drag. Without it the regulator lags a moving reference by metres (drag Q/m ≈ 1.2 /s).
    m, g, Q, h, d = params.mass, params.g, params.Q, params.main_rotor_z, params.drag_height
    v_d = np.asarray(reference.velocity, dtype=float)
    a_d = np.asarray(reference.acceleration, dtype=float)
    vdx, vdy = c * v_d[..., 0] + sn * v_d[..., 1], -sn * v_d[..., 0] + c * v_d[..., 1]
    adx, ady = c * a_d[..., 0] + sn * a_d[..., 1], -sn * a_d[..., 0] + c * a_d[..., 1]
    gamma2_ff = d * Q * vdx
    gamma1_ff = -d * Q * vdy
    theta_ff = (adx + (Q / m) * vdx - gamma2_ff / (m * h)) / g
    phi_ff = -(ady + (Q / m) * vdy + gamma1_ff / (m * h)) / g
    T_ff = m * a_d[..., 2] + Q * v_d[..., 2]

    K1, K2, K3, K4 = gains.longitudinal, gains.lateral, gains.altitude, gains.yaw
    gamma2 = gamma0[1] + gamma2_ff - (K1[0] * ex + K1[1] * vx + K1[2] * (theta - theta0 - theta_ff) + K1[3] * w[..., 1])
    gamma1 = gamma0[0] + gamma1_ff - (K2[0] * ey + K2[1] * vy + K2[2] * (phi - phi0 - phi_ff) + K2[3] * w[..., 0])
    T = T0 + T_ff - (K3[0] * e_p[..., 2] + K3[1] * e_v[..., 2])
    T = np.maximum(T, THRUST_FLOOR * params.weight)
    # Reaction feedforward: Γ3 must also cancel the change of the reaction torque with T.
    dQ = heli.reaction_yaw_torque(T, params) - heli.reaction_yaw_torque(T0, params)
    gamma3 = gamma0[2] - (K4[0] * _wrap(psi - psi_d) + K4[1] * w[..., 2]) - dQ
    wrench = np.stack(np.broadcast_arrays(T, gamma1, gamma2, gamma3), axis=-1)
    return heli.inputs_from_wrench(wrench, params)


def saturate(inputs: np.ndarray, params: heli.Params) -> np.ndarray:
    """Clip inputs to :func:`~rwvtol_gym.vehicles.helicopter.command_bounds`."""
    low, high = heli.command_bounds(params)
    return np.clip(inputs, low, high)


class HelicopterStateFeedback(BaselinePolicy):
    """The report's helicopter controller as an SB3-style policy.

    ``control`` rebuilds the state from the decoded observation (world position, world velocity, R, body
    rates, reference), runs :func:`control_law` and saturates to the command bounds. Stateless: the
    controller state is an empty ``(N, 0)`` array kept only for the batch size.

    Args:
        env: The helicopter environment.
        gains: Channel gains (z-up); default :func:`default_gains` of the env's parameters.
    """

    vehicle = "Helicopter"

    def __init__(self, env: Any, gains: HelicopterGains | None = None) -> None:
        super().__init__(env)
        self.gains = gains if gains is not None else default_gains(self.params)

    def reset_state(self, batch: int, mask: np.ndarray | None = None) -> None:
        """No controller memory; keeps an ``(N, 0)`` placeholder for the batch size."""
        self._ctrl_state = np.zeros((batch, 0))

    def control(self, obs: dict[str, Any]) -> np.ndarray:
        """Physical command ``(T, a, b, T_t)`` (N, rad, rad, N), shape ``(N, 4)``."""
        state = heli.make_state(obs["position"], obs["velocity"], obs["rotation"], obs["body_rates"], self.params)
        inputs = saturate(control_law(state, obs["reference"], self.params, self.gains), self.params)
        return heli.inputs_to_command(inputs, self.params)
