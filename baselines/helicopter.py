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
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg
import scipy.signal

from baselines.base import BaselinePolicy
from rwvtol_gym import plotting
from rwvtol_gym.simulate import Trajectory, simulate
from rwvtol_gym.spatial import euler_zyx_to_rot, rot_to_euler_zyx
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

#: The report's initial condition (§4.2), NED frame: position, velocity, ZYX Euler (φ, θ, ψ), body rates.
REPORT_IC_NED = {
    "position": (0.1, 0.2, 0.3),
    "velocity": (0.0, 0.0, 0.0),
    "euler": (0.0, 0.2, 0.2),
    "body_rates": (0.0, 0.0, 0.0),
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


# ----- report reproduction -----
def report_initial_state_zup() -> dict[str, np.ndarray]:
    """The report's IC converted from NED to z-up: ``x = P x_ned``, (φ, θ, ψ) → (φ, −θ, −ψ), ``ω = P ω_ned``."""
    P = heli.NED_TO_ZUP
    phi, theta, psi = REPORT_IC_NED["euler"]
    return {
        "position": P @ np.asarray(REPORT_IC_NED["position"]),
        "velocity": P @ np.asarray(REPORT_IC_NED["velocity"]),
        "euler": np.array([phi, -theta, -psi]),
        "body_rates": P @ np.asarray(REPORT_IC_NED["body_rates"]),
    }


def simulate_linear(
    params: heli.Params,
    gains: HelicopterGains,
    t_final: float,
    dt: float = 1e-3,
    channels: tuple[str, ...] = CHANNELS,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Closed loop ``ẋ = (A − BK) x`` of each channel from the report IC, exact discretisation.

    ``x_{k+1} = expm((A − BK) dt) x_k`` is exact for the continuous feedback of the report's Simulink model
    and is not limited by the stiff yaw pole (−300 s⁻¹ with the report's K4).

    Args:
        params: Helicopter parameters (of the linear model).
        gains: Channel gains, z-up.
        t_final: End time (s).
        dt: Sample step (s).
        channels: Channels to run.

    Returns:
        ``(t, {channel: states (K + 1, n)})`` in the z-up frame.
    """
    ic = report_initial_state_zup()
    p, v, e, w = ic["position"], ic["velocity"], ic["euler"], ic["body_rates"]
    x0 = {
        "longitudinal": np.array([p[0], v[0], e[1], w[1]]),
        "lateral": np.array([p[1], v[1], e[0], w[0]]),
        "altitude": np.array([p[2], v[2]]),
        "yaw": np.array([e[2], w[2]]),
    }
    n = int(round(t_final / dt))
    t = np.arange(n + 1) * dt
    out = {}
    closed = closed_loop_matrices(params, gains)
    for ch in channels:
        A_cl = closed[ch]
        Phi = scipy.linalg.expm(A_cl * dt)
        xs = np.empty((n + 1, A_cl.shape[0]))
        xs[0] = x0[ch]
        for k in range(n):
            xs[k + 1] = Phi @ xs[k]
        out[ch] = xs
    return t, out


def simulate_nonlinear(
    params: heli.Params,
    gains: HelicopterGains,
    t_final: float = 10.0,
    control_dt: float = 0.01,
    substeps: int = 10,
) -> Trajectory:
    """The nonlinear helicopter under :func:`control_law` (saturated, zero-order hold) from the report IC.

    The report IC is taken as absolute (level roll φ = 0, not the trim roll), converted to z-up; the
    setpoint is the origin with zero yaw.
    """
    ic = report_initial_state_zup()
    x0 = heli.make_state(ic["position"], ic["velocity"], euler_zyx_to_rot(ic["euler"]), ic["body_rates"], params)
    ref = Reference.setpoint(np.zeros(3))

    def controller(t: float, x: np.ndarray) -> np.ndarray:
        return saturate(control_law(x, ref, params, gains), params)

    return simulate(heli, x0, controller, params, t_final, control_dt, substeps)


def _errors_nonlinear(traj: Trajectory, params: heli.Params) -> dict[str, np.ndarray]:
    eta = rot_to_euler_zyx(heli.rotation(traj.states))
    eta0 = rot_to_euler_zyx(heli.hover_rotation(params))
    return {
        "position": np.linalg.norm(heli.position(traj.states), axis=-1),
        "attitude": np.max(np.abs(_wrap(eta - eta0)), axis=-1),
    }


def reproduce_report(out_dir: str | Path) -> dict[str, float]:
    """Reproduce the report's §4.2 figures 4.6–4.9 and the nonlinear X-Cell counterpart.

    (a) The corrected linear model (report parameters, report gains converted to z-up) from the report IC:
    10 s of all channels and 120 s of altitude. (b) The nonlinear ``xcell60`` model with pole-placed gains
    from the same IC for 10 s (100 Hz control, 1 kHz RK4).

    Args:
        out_dir: Folder for the PNGs (created).

    Returns:
        Key numbers: linear ``|x|, |y|, |θ|, |φ|`` at 10 s, z (NED sign, as the report plots it) at 10, 60,
        120 s, |ψ| at 10 s; nonlinear final position and attitude errors, peak flapping and tail thrust.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rp = heli.PRESETS["report"]
    gains = report_gains()
    t, lin = simulate_linear(rp, gains, 10.0)
    t_z, lin_long = simulate_linear(rp, gains, 120.0, channels=("altitude",))
    z_long = lin_long["altitude"][:, 0]
    pos = np.stack([lin["longitudinal"][:, 0], lin["lateral"][:, 0], lin["altitude"][:, 0]], axis=-1)
    eul = np.stack([lin["lateral"][:, 2], lin["longitudinal"][:, 2], lin["yaw"][:, 0]], axis=-1)
    note = (
        "Corrected linear model (docs/physics.md §1): drag on v_z (report: on z), NED-consistent thrust sign "
        "with K3 read in NED, K4 = (0.02, 0.3) as printed, pitch uses J_yy. Plotted in the z-up frame: "
        "y, z, theta, psi are the negatives of the report's NED curves."
    )
    plotting.plot_timeseries(t, {"x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2]}, "position [m]",
                             "Fig. 4.6: linear coordinates, linearised helicopter", out / "fig4_6_position.png",
                             caption=note)  # fmt: skip
    plotting.plot_timeseries(t_z, {"z": z_long}, "z [m]", "Fig. 4.6 (altitude, 120 s): slow pole -0.012 1/s",
                             out / "fig4_6_altitude_120s.png", caption=note)  # fmt: skip
    plotting.plot_timeseries(t, {"phi": eul[:, 0], "theta": eul[:, 1], "psi": eul[:, 2]}, "angle [rad]",
                             "Fig. 4.7: Euler angles, linearised helicopter", out / "fig4_7_euler.png",
                             caption=note)  # fmt: skip
    Rs = euler_zyx_to_rot(eul)
    plotting.plot_trajectory_3d(pos, Rs, "Fig. 4.8: trajectory, linearised helicopter (z-up frame)",
                                out / "fig4_8_trajectory.png", n_frames=0)  # fmt: skip
    plotting.plot_trajectory_3d(pos, Rs, "Fig. 4.9: orientation, linearised helicopter (z-up; body axes)",
                                out / "fig4_9_orientation.png", n_frames=10)  # fmt: skip

    xp = heli.PRESETS["xcell60"]
    traj = simulate_nonlinear(xp, design_gains(xp), 10.0)
    err = _errors_nonlinear(traj, xp)
    pos_n = heli.position(traj.states)
    eul_n = rot_to_euler_zyx(heli.rotation(traj.states))
    note_n = (
        "Departs from the report: nonlinear X-Cell 60 model (reaction torque, h_m != h_t, trim roll "
        f"{rot_to_euler_zyx(heli.hover_rotation(xp))[0]:.4f} rad) with gains pole-placed at "
        "{-1,-2,-3,-4} / {-1,-2}; 100 Hz control, 1 kHz RK4; z-up frame."
    )
    plotting.plot_timeseries(traj.t, {"x": pos_n[:, 0], "y": pos_n[:, 1], "z": pos_n[:, 2]}, "position [m]",
                             "X-Cell 60, nonlinear: position", out / "xcell60_position.png",
                             caption=note_n)  # fmt: skip
    plotting.plot_timeseries(traj.t, {"phi": eul_n[:, 0], "theta": eul_n[:, 1], "psi": eul_n[:, 2]},
                             "angle [rad]", "X-Cell 60, nonlinear: Euler angles", out / "xcell60_euler.png",
                             caption=note_n)  # fmt: skip
    plotting.plot_timeseries(traj.t[:-1], {"a": traj.inputs[:, 1], "b": traj.inputs[:, 2]}, "flapping [rad]",
                             "X-Cell 60, nonlinear: flapping", out / "xcell60_flapping.png",
                             caption=note_n)  # fmt: skip
    plotting.plot_trajectory_3d(pos_n, heli.rotation(traj.states), "X-Cell 60, nonlinear: trajectory",
                                out / "xcell60_trajectory.png", n_frames=10)  # fmt: skip
    k10 = len(t) - 1
    return {
        "linear_abs_x_10s": float(abs(pos[k10, 0])),
        "linear_abs_y_10s": float(abs(pos[k10, 1])),
        "linear_abs_theta_10s": float(abs(eul[k10, 1])),
        "linear_abs_phi_10s": float(abs(eul[k10, 0])),
        "linear_abs_psi_10s": float(abs(eul[k10, 2])),
        "linear_z_ned_10s": float(-z_long[round(10.0 / 1e-3)]),
        "linear_z_ned_60s": float(-z_long[round(60.0 / 1e-3)]),
        "linear_z_ned_120s": float(-z_long[-1]),
        "xcell60_position_error_10s": float(err["position"][-1]),
        "xcell60_attitude_error_10s": float(err["attitude"][-1]),
        "xcell60_peak_flapping": float(np.max(np.abs(traj.inputs[:, 1:3]))),
        "xcell60_peak_tail_thrust": float(np.max(np.abs(traj.inputs[:, 3]))),
    }


def open_loop(out_dir: str | Path, t_final: float = 2.0, dt: float = 1e-3) -> dict[str, float]:
    """Report §3.2.1 open-loop run: X-Cell 60 from hover trim with a longitudinal flapping pulse.

    Inputs: the exact hover trim, plus ``Δa = +0.005`` rad for the first 0.2 s (the rotor tilts back: a
    nose-up moment and a backward force). Hover is open-loop unstable: the momentum drag acting at the hub
    couples speed into pitch, and the pitch-speed oscillation grows (period ≈ 2 s, pitch ≈ 0.15 rad after
    2 s; the X-Cell overturns within about 3 s). RK4 at ``dt`` with SVD projection of R (report §3.2.2).

    Returns:
        Final position (m), Euler angles (rad) and ‖RᵀR − I‖ at ``t_final``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = heli.PRESETS["xcell60"]
    u0 = heli.hover_inputs(p)
    pulse = np.array([0.0, 0.005, 0.0, 0.0])

    def controller(t: float, x: np.ndarray) -> np.ndarray:
        return u0 + pulse if t < 0.2 else u0

    traj = simulate(heli, heli.hover_state(p), controller, p, t_final, dt, 1)
    pos = heli.position(traj.states)
    R = heli.rotation(traj.states)
    eul = rot_to_euler_zyx(R)
    w = heli.body_rates(traj.states)
    cap = "X-Cell 60, hover trim + 0.005 rad longitudinal flapping for 0.2 s, open loop (RK4 1 ms, z-up frame)."
    plotting.plot_timeseries(traj.t, {"x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2]}, "position [m]",
                             "Open loop: position", out / "open_loop_position.png", caption=cap)  # fmt: skip
    plotting.plot_timeseries(traj.t, {"phi": eul[:, 0], "theta": eul[:, 1], "psi": eul[:, 2]}, "angle [rad]",
                             "Open loop: Euler angles", out / "open_loop_euler.png", caption=cap)  # fmt: skip
    plotting.plot_timeseries(traj.t, {"omega_1": w[:, 0], "omega_2": w[:, 1], "omega_3": w[:, 2]},
                             "rate [rad/s]", "Open loop: body rates", out / "open_loop_rates.png",
                             caption=cap)  # fmt: skip
    plotting.plot_trajectory_3d(pos, R, "Open loop: trajectory with body axes", out / "open_loop_trajectory.png")
    ortho = np.linalg.norm(np.swapaxes(R[-1], -1, -2) @ R[-1] - np.eye(3))
    return {
        "final_x": float(pos[-1, 0]),
        "final_y": float(pos[-1, 1]),
        "final_z": float(pos[-1, 2]),
        "final_phi": float(eul[-1, 0]),
        "final_theta": float(eul[-1, 1]),
        "final_psi": float(eul[-1, 2]),
        "orthonormality_error": float(ortho),
        "max_abs_angle": float(math.fabs(np.max(np.abs(eul)))),
    }
