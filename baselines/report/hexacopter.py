"""Reproduction of the report's hexacopter runs: the closed loop of §4.1 (figs 4.1–4.5), the same task on the
Firefly with designed and with the report's gains, hover from an offset with the position loop, and the
open-loop run of §3.3.2, as PNG figures and key numbers.

The controller itself (gains, law, allocation, policy) is :mod:`baselines.hexacopter`; this module only runs it
on the report's task and draws the figures.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from baselines.hexacopter import Gains, control_law, design_gains, hover_gains, report_gains
from rwvtol_gym import plotting
from rwvtol_gym.simulate import Trajectory, simulate
from rwvtol_gym.spatial import euler_zyx_to_rot, rot_to_euler_zyx
from rwvtol_gym.tasks import Reference, Sinusoid
from rwvtol_gym.vehicles import hexacopter

#: The report's reference: z_d = cos t, x_d = y_d = 0, η_d = 0.
REPORT_TRAJECTORY = Sinusoid(amplitude=(0.0, 0.0, 1.0), frequency=(0.0, 0.0, 1.0), name="report z = cos t")


def report_initial_state(params: hexacopter.Params, z0: float = 1.0) -> np.ndarray:
    """The report's initial condition: ξ = (0, 0, z0), η = (0.5, 0.5, 0.5), zero velocities."""
    R0 = euler_zyx_to_rot(np.array([0.5, 0.5, 0.5]))
    return hexacopter.make_state(np.array([0.0, 0.0, z0]), np.zeros(3), R0, np.zeros(3), params)


def closed_loop(
    params: hexacopter.Params,
    gains: Gains,
    state0: np.ndarray,
    t_final: float,
    control_dt: float = 1e-3,
    substeps: int = 1,
    trajectory: Any = REPORT_TRAJECTORY,
    position_loop: bool = False,
) -> Trajectory:
    """Simulate the controller on the vehicle model (RK4, zero-order hold); ``state0`` may be a batch."""

    def controller(t: float, x: np.ndarray) -> np.ndarray:
        ref = trajectory(np.asarray(t))
        return control_law(
            hexacopter.position(x),
            hexacopter.velocity(x),
            hexacopter.rotation(x),
            hexacopter.body_rates(x),
            ref,
            params,
            gains,
            position_loop,
        )

    return simulate(hexacopter, state0, controller, params, t_final, control_dt, substeps)


def _euler(traj: Trajectory) -> np.ndarray:
    return rot_to_euler_zyx(hexacopter.rotation(traj.states))


def _at(traj: Trajectory, t: float) -> int:
    return int(np.argmin(np.abs(traj.t - t)))


def reproduce_report(out_dir: str | Path) -> dict[str, Any]:
    """Reproduce report §4.1 (figures 4.1–4.5) and run the Firefly with designed gains.

    Runs: the report's closed loop (``report`` preset, report gains, IC z0 = 1, η0 = 0.5 rad each, z_d = cos t,
    η_d = 0, 1 ms control and RK4 step, 20 s); the Firefly without and with its 25 ms motor lag under
    :func:`design_gains` (same task, 15 s); the Firefly with the report's unscaled 0.01 gains (60 s, 5 ms
    hold); and the Firefly (with lag) holding hover from a 1 m offset in x, y, z with the position loop and
    :func:`hover_gains` at the env's rates (100 Hz control, 1 kHz RK4, 15 s).

    Args:
        out_dir: Folder for the PNG figures (created).

    Returns:
        Key numbers (Euler angles at 5, 10, 20 s; peak rotor speed; max |e_z|; Firefly attitude at 10 s;
        hover errors) and the figure paths under ``"figures"``.
    """
    out = Path(out_dir)
    rep = hexacopter.PRESETS["report"]
    traj = closed_loop(rep, report_gains(), report_initial_state(rep), 20.0)
    eta = _euler(traj)
    pos = hexacopter.position(traj.states)
    ref = REPORT_TRAJECTORY(traj.t)
    e_z = ref.position[:, 2] - pos[:, 2]
    dep = ("Departures from the report: corrected torque coefficients (√3/2·k·l, k·l with ½) and gyroscopic "
           "signs (docs/physics.md §2); z_d = cos t really applied (the author's Simulink had z_d ≡ 0); RK4 with "
           "1 ms zero-order hold instead of Simulink's 1e−4 s fixed step.")  # fmt: skip
    figs = {
        "fig4_1_z": plotting.plot_timeseries(
            traj.t, {"z": pos[:, 2], "ref z_d = cos t": ref.position[:, 2]}, "z [m]",
            "Fig. 4.1: Z coordinate vs time (report preset)", out / "hexacopter_fig4_1_z.png", caption=dep),
        "fig4_2_error": plotting.plot_timeseries(
            traj.t, {"|e_z| = |z_d − z|": np.abs(e_z) + 1e-16}, "|e_z| [m]",
            "Fig. 4.2: error on Z vs time", out / "hexacopter_fig4_2_ez.png", logy=True,
            caption=dep + f" max |e_z| = {np.max(np.abs(e_z)):.3g} m ≈ 0.86·h for the 1 ms hold."),
        "fig4_3_euler": plotting.plot_timeseries(
            traj.t, {"φ": eta[:, 0], "θ": eta[:, 1], "ψ": eta[:, 2]}, "angle [rad]",
            "Fig. 4.3: Euler angles (ZYX) vs time", out / "hexacopter_fig4_3_euler.png", caption=dep),
        "fig4_4_trajectory": plotting.plot_trajectory_3d(
            pos, hexacopter.rotation(traj.states), "Fig. 4.4: trajectory, z reference (red); x, y drift (uncontrolled)",
            out / "hexacopter_fig4_4_trajectory.png", n_frames=0,
            reference=np.stack([pos[:, 0], pos[:, 1], ref.position[:, 2]], -1)),
        "fig4_5_orientation": plotting.plot_trajectory_3d(
            pos[:3001], hexacopter.rotation(traj.states[:3001]), "Fig. 4.5: orientation (body axes), first 3 s",
            out / "hexacopter_fig4_5_orientation.png", n_frames=10),
    }  # fmt: skip

    ff = hexacopter.PRESETS["firefly"]
    ff_nolag = replace(ff, motor_time_constant=0.0)
    results_ff = {}
    for label, prm in (("firefly_no_lag", ff_nolag), ("firefly_lag", ff)):
        tr = closed_loop(prm, design_gains(prm), report_initial_state(prm), 15.0)
        eta_ff = _euler(tr)
        results_ff[label] = {
            "euler_10s": eta_ff[_at(tr, 10.0)].tolist(),
            "max_abs_euler_after_10s": float(np.max(np.abs(eta_ff[_at(tr, 10.0) :]))),
            "max_rotor_speed": float(np.max(tr.inputs)),
        }
        figs[f"{label}_euler"] = plotting.plot_timeseries(
            tr.t, {"φ": eta_ff[:, 0], "θ": eta_ff[:, 1], "ψ": eta_ff[:, 2]}, "angle [rad]",
            f"Firefly ({'25 ms motor lag' if prm.has_motor_lag else 'no motor lag'}): report task, designed gains",
            out / f"hexacopter_{label}_euler.png",
            caption="Gains placed at the report's normalised poles: Kp = Kd = 1.136·I_ii (not in the report).",
        )  # fmt: skip
    # 5 ms hold: ample for a loop of ~1 rad/s, and a fifth of the cost of 60 000 steps.
    tr = closed_loop(ff_nolag, report_gains(), report_initial_state(ff_nolag), 60.0, control_dt=5e-3)
    eta_rg = _euler(tr)
    results_ff["firefly_report_gains_psi_60s"] = float(eta_rg[-1, 2])
    figs["firefly_report_gains_euler"] = plotting.plot_timeseries(
        tr.t, {"φ": eta_rg[:, 0], "θ": eta_rg[:, 1], "ψ": eta_rg[:, 2]}, "angle [rad]",
        "Firefly with the report's unscaled 0.01 gains: slow and oscillatory",
        out / "hexacopter_firefly_report_gains_euler.png")  # fmt: skip

    hover = hover_from_offset(ff, path=out / "hexacopter_hover_position_loop.png")
    figs["hover_position_loop"] = hover.pop("figure")

    return {
        "report": {
            "euler_5s": eta[_at(traj, 5.0)].tolist(),
            "euler_10s": eta[_at(traj, 10.0)].tolist(),
            "euler_20s": eta[-1].tolist(),
            "max_rotor_speed": float(np.max(traj.inputs)),
            "max_abs_ez": float(np.max(np.abs(e_z))),
        },
        **results_ff,
        "hover": hover,
        "figures": {k: str(v) for k, v in figs.items()},
    }


def hover_from_offset(
    params: hexacopter.Params,
    offset: tuple[float, float, float] = (1.0, -1.0, 1.0),
    t_final: float = 15.0,
    path: str | Path | None = None,
) -> dict[str, Any]:
    """Hold hover at the origin from a position offset with the position loop and :func:`hover_gains`.

    At the env's rates (100 Hz control, 10 RK4 sub-steps), level attitude reference.

    Args:
        params: The vehicle.
        offset: Initial position (m); the setpoint is the origin.
        t_final: Duration (s).
        path: Where to draw the figure (position and tilt vs time); ``None``: no figure.

    Returns:
        The position error norm at 5 s, 10 s and the end, the per-axis maximum |error| after 10 s, the peak
        tilt and rotor speed, and ``"figure"`` (the PNG path, or ``None``).
    """
    state0 = hexacopter.make_state(np.asarray(offset, float), np.zeros(3), np.eye(3), np.zeros(3), params)

    def setpoint(t: np.ndarray) -> Reference:
        return Reference.setpoint(np.zeros(np.shape(t) + (3,)))

    tr = closed_loop(params, hover_gains(params), state0, t_final, 0.01, 10, setpoint, position_loop=True)
    pos = hexacopter.position(tr.states)
    tilt = np.arccos(np.clip(hexacopter.rotation(tr.states)[:, 2, 2], -1.0, 1.0))

    figure = None
    if path is not None:
        figure = plotting.plot_timeseries(
            tr.t, {"x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2], "tilt [rad]": tilt}, "error [m] / tilt [rad]",
            f"Hexacopter hover from a {tuple(offset)} m offset: position loop + hover gains", path,
            caption="Outer PD position loop and faster designed gains: an addition to the report's controller.",
        )  # fmt: skip
    k10 = _at(tr, 10.0)
    return {
        "position_error_5s": float(np.linalg.norm(pos[_at(tr, 5.0)])),
        "position_error_10s": float(np.linalg.norm(pos[k10])),
        "position_error_end": float(np.linalg.norm(pos[-1])),
        "max_abs_error_after_10s": np.max(np.abs(pos[k10:]), axis=0).tolist(),
        "max_tilt": float(np.max(tilt)),
        "max_rotor_speed": float(np.max(tr.inputs)),
        "figure": None if figure is None else str(figure),
    }


def open_loop(out_dir: str | Path, t_final: float = 3.0, differential: float = 1e-3) -> dict[str, Any]:
    """Report §3.3.2: open-loop run of the ``report`` preset with fixed rotor speeds.

    The rotors run at hover speed with a small roll differential, ``ω = ω_h·(1, 1+δ, 1+δ, 1, 1−δ, 1−δ)``:
    rotors 2, 3 (left) speed up, 5, 6 (right) slow down, so τ_x = (√3/2)·k·l·ω_h²·8δ > 0 rolls the left side
    up (φ grows) and the tilted thrust pushes the vehicle towards −y. Starts level at rest.

    Args:
        out_dir: Folder for the figures.
        t_final: Duration (s).
        differential: δ.

    Returns:
        The initial roll acceleration (model and formula), final Euler angles and position, figure paths.
    """
    p = hexacopter.PRESETS["report"]
    wh = hexacopter.hover_rotor_speed(p)
    u = wh * (1.0 + differential * np.array([0.0, 1.0, 1.0, 0.0, -1.0, -1.0]))
    x0 = hexacopter.hover_state(p)
    tr = simulate(hexacopter, x0, lambda t, x: u, p, t_final, 1e-3)
    eta = _euler(tr)
    pos = hexacopter.position(tr.states)
    out = Path(out_dir)
    figs = {
        "euler": plotting.plot_timeseries(
            tr.t, {"φ": eta[:, 0], "θ": eta[:, 1], "ψ": eta[:, 2]}, "angle [rad]",
            f"Open loop (report §3.3.2): hover speeds with roll differential δ = {differential}",
            out / "hexacopter_open_loop_euler.png"),
        "position": plotting.plot_timeseries(
            tr.t, {"x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2]}, "position [m]",
            "Open loop: position", out / "hexacopter_open_loop_position.png"),
        "trajectory": plotting.plot_trajectory_3d(
            pos, hexacopter.rotation(tr.states), "Open loop: trajectory and body axes",
            out / "hexacopter_open_loop_trajectory.png"),
    }  # fmt: skip
    roll_acc_formula = (
        (np.sqrt(3.0) / 2.0)
        * p.thrust_coefficient
        * p.arm_length
        * wh[0] ** 2
        * (2.0 * (1.0 + differential) ** 2 - 2.0 * (1.0 - differential) ** 2)
        / p.inertia_xx
    )
    return {
        "initial_roll_acceleration_model": float(hexacopter.derivative(x0, u, p)[10]),
        "initial_roll_acceleration_formula": float(roll_acc_formula),
        "euler_end": eta[-1].tolist(),
        "position_end": pos[-1].tolist(),
        "figures": {k: str(v) for k, v in figs.items()},
    }
