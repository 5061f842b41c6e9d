"""Reproduction of the report's helicopter runs: the linear closed loop of §4.2 (figs 4.6–4.9), its nonlinear
X-Cell 60 counterpart and the open-loop run of §3.2.1, as PNG figures and key numbers.

The controller itself (gains, law, policy) is :mod:`baselines.helicopter`; this module only runs it from the
report's initial condition and draws the figures.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import scipy.linalg

from baselines.helicopter import (
    CHANNELS,
    HelicopterGains,
    closed_loop_matrices,
    control_law,
    design_gains,
    report_gains,
    saturate,
)
from rwvtol_gym import plotting
from rwvtol_gym.simulate import Trajectory, simulate
from rwvtol_gym.spatial import euler_zyx_to_rot, rot_to_euler_zyx
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import helicopter as heli

#: The report's initial condition (§4.2), NED frame: position, velocity, ZYX Euler (φ, θ, ψ), body rates.
REPORT_IC_NED = {
    "position": (0.1, 0.2, 0.3),
    "velocity": (0.0, 0.0, 0.0),
    "euler": (0.0, 0.2, 0.2),
    "body_rates": (0.0, 0.0, 0.0),
}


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
    d = eta - eta0
    return {
        "position": np.linalg.norm(heli.position(traj.states), axis=-1),
        # arctan2(sin, cos) wraps each angle error into (−π, π] (a yaw near ±π is a small error).
        "attitude": np.max(np.abs(np.arctan2(np.sin(d), np.cos(d))), axis=-1),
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
