"""Reproduction of the report's tilting-quadrotor runs: the DFL tracking task of §4.3 (figs 4.10–4.18) on the
report and realistic presets, continuous (the report's Simulink set-up) and with the env's zero-order hold, and
the open-loop run of §3.4.3, as PNG figures and key numbers.

The controller itself (gains, law, ``w`` hold, policy) is :mod:`baselines.tiltquad`; this module only runs it on
the report's task and draws the figures.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.tiltquad import DFLOutput, Gains, control_law, hold_w, report_gains_as_printed
from rwvtol_gym import plotting
from rwvtol_gym.integrators import rk4_step
from rwvtol_gym.simulate import simulate
from rwvtol_gym.spatial import attitude_error, rot_to_euler_zyx, rot_x
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import tiltquad
from rwvtol_gym.vehicles.tiltquad import Params

REPORT_ROTATION_D = rot_x(0.1)
"""R_d = Rx(+0.1) as the report's text says; its printed matrix is Rx(−0.1) (docs/physics.md §0.7)."""


def report_reference(t: np.ndarray | float, rotation_d: np.ndarray = REPORT_ROTATION_D) -> Reference:
    """The report's reference: x_d = cos t, y_d = 0, z_d = sin t (its third line mislabels z as x), R_d fixed.

    Args:
        t: Time(s) (s), scalar or shape ``(K,)``.
        rotation_d: Constant desired attitude (default Rx(+0.1)).

    Returns:
        A :class:`Reference` with leading shape ``t.shape``.
    """
    t = np.asarray(t, dtype=float)
    c, s, z = np.cos(t), np.sin(t), np.zeros_like(t)
    p = np.stack([c, z, s], -1)
    v = np.stack([-s, z, c], -1)
    a = np.stack([-c, z, -s], -1)
    j = np.stack([s, z, -c], -1)
    zero3 = np.zeros(t.shape + (3,))
    R = np.broadcast_to(np.asarray(rotation_d, dtype=float), t.shape + (3, 3)).copy()
    return Reference(p, v, a, j, R, zero3, zero3)


def report_initial_state(params: Params) -> np.ndarray:
    """The report's initial condition: p0 = (1, 0, 0), v0 = (0, 0, 1), R0 = I, ω0 = 0, α0 = 0."""
    return tiltquad.make_state([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], np.eye(3), np.zeros(3), params)


@dataclass(frozen=True)
class ClosedLoopRun:
    """A closed-loop run sampled at the control instants.

    Attributes:
        t: Times (s), ``(K + 1,)``.
        states: Plant states, ``(K + 1, 22)``.
        w: Controller's integrated w (rad²/s²), ``(K + 1, 4)``.
        tilt_rates: Tilt rates held over ``[t_k, t_{k+1})`` (rad/s), ``(K, 4)``.
        saturated: Per-step saturation flags, ``(K,)``.
        position_error: ‖p_d − p‖ (m), ``(K + 1,)``.
        attitude_error: ‖e_R‖ (rad to first order; ≈ sin of the geodesic angle), ``(K + 1,)``.
    """

    t: np.ndarray
    states: np.ndarray
    w: np.ndarray
    tilt_rates: np.ndarray
    saturated: np.ndarray
    position_error: np.ndarray
    attitude_error: np.ndarray


def _errors(t: np.ndarray, states: np.ndarray, reference: Callable[[np.ndarray], Reference]):
    ref = reference(t)
    e_p = np.linalg.norm(ref.position - tiltquad.position(states), axis=-1)
    # ‖e_R‖ rather than the geodesic angle: arccos cannot resolve angles below ~1e−8 in float64.
    e_R = np.linalg.norm(attitude_error(tiltquad.rotation(states), ref.rotation), axis=-1)
    return e_p, e_R


def simulate_continuous(
    params: Params,
    state0: np.ndarray,
    reference: Callable[[np.ndarray], Reference],
    gains: Gains | None = None,
    t_final: float = 30.0,
    dt: float = 1e-3,
) -> ClosedLoopRun:
    """Closed loop with the controller's integrator inside the ODE: ``(x, w, t)`` advanced together by RK4.

    The law is evaluated at every RK4 stage (no hold), as in the report's Simulink model; after each step R is
    projected onto SO(3). Rank-deficient A raises (see :func:`control_law`).

    Args:
        params: Vehicle parameters.
        state0: Initial plant state ``(22,)``; the controller starts at hover w.
        reference: ``reference(t) -> Reference`` for scalar ``t``.
        gains: Outer-loop gains.
        t_final: Duration (s).
        dt: RK4 step (s).

    Returns:
        :class:`ClosedLoopRun`; stops early if the state becomes non-finite.
    """
    gains = Gains() if gains is None else gains
    n = tiltquad.STATE_SIZE

    stages: list[DFLOutput] = []
    w_lo, w_hi = params.rotor_speed_min**2, params.rotor_speed_max**2

    def f(z: np.ndarray, _u: np.ndarray, _p: Any) -> np.ndarray:
        x, w, t = z[:n], z[n : n + 4], z[-1]
        out = control_law(x, w, reference(t), params, gains)
        stages.append(out)
        x_dot = tiltquad.derivative(x, np.concatenate([w, out.tilt_rates]), params)
        return np.concatenate([x_dot, out.w_dot, [1.0]])

    z = np.concatenate([np.asarray(state0, dtype=float), tiltquad.hover_inputs(params)[:4], [0.0]])
    steps = int(round(t_final / dt))
    zs, rates, sat = [z], [], []
    no_input = np.zeros(0)
    for k in range(steps):
        stages.clear()
        z = rk4_step(f, z, no_input, None, dt)
        # The first RK4 stage is the law at (x_k, w_k, t_k): log it as the step's command.
        rates.append(stages[0].tilt_rates)
        sat.append(any(bool(s.saturated) for s in stages))
        z[:n] = tiltquad.project(z[:n])
        # An RK4 step can carry w past a rotor-speed bound that the law only enforces as a rate: clamp it.
        z[n : n + 4] = tiltquad.SPIN_DIRECTIONS * np.clip(tiltquad.SPIN_DIRECTIONS * z[n : n + 4], w_lo, w_hi)
        z[-1] = (k + 1) * dt  # exact time, no drift from summing dt
        zs.append(z)
        if not np.all(np.isfinite(z)):
            break
    Z = np.array(zs)
    t = np.arange(len(Z)) * dt
    e_p, e_R = _errors(t, Z[:, :n], reference)
    return ClosedLoopRun(t, Z[:, :n], Z[:, n : n + 4], np.array(rates), np.array(sat), e_p, e_R)


def simulate_zoh(
    params: Params,
    state0: np.ndarray,
    reference: Callable[[np.ndarray], Reference],
    gains: Gains | None = None,
    t_final: float = 30.0,
    control_dt: float = 1e-2,
    substeps: int = 10,
    hold: str = "midpoint",
    column_scaling: bool = True,
) -> ClosedLoopRun:
    """Closed loop as the env runs it: law at the control instants, inputs held, w by forward Euler.

    Args:
        params: Vehicle parameters.
        state0: Initial plant state ``(22,)``; the controller starts at hover w.
        reference: ``reference(t) -> Reference`` for scalar ``t``.
        gains: Outer-loop gains.
        t_final: Duration (s).
        control_dt: Control period (s).
        substeps: RK4 plant steps per control period.
        hold: Which w the plant holds over a period (see :func:`hold_w`).
        column_scaling: Passed to :func:`control_law`.

    Returns:
        :class:`ClosedLoopRun`.
    """
    gains = Gains() if gains is None else gains
    w = [tiltquad.hover_inputs(params)[:4]]
    sat = []

    def controller(t: float, x: np.ndarray) -> np.ndarray:
        out = control_law(x, w[-1], reference(t), params, gains, dt=control_dt, column_scaling=column_scaling)
        held = hold_w(w[-1], out.w_dot, control_dt, hold)
        w.append(w[-1] + control_dt * out.w_dot)
        sat.append(bool(out.saturated))
        return np.concatenate([held, out.tilt_rates])

    traj = simulate(tiltquad, state0, controller, params, t_final, control_dt, substeps)
    e_p, e_R = _errors(traj.t, traj.states, reference)
    W = np.array(w)[: len(traj.t)]
    return ClosedLoopRun(traj.t, traj.states, W, traj.inputs[:, 4:], np.array(sat), e_p, e_R)


def _window_max(run: ClosedLoopRun, t0: float, t1: float) -> tuple[float, float]:
    m = (run.t >= t0 - 1e-9) & (run.t <= t1 + 1e-9)
    return float(np.max(run.position_error[m])), float(np.max(run.attitude_error[m]))


def _summary(run: ClosedLoopRun, params: Params) -> dict[str, float]:
    alpha = tiltquad.tilt_angles(run.states)
    speeds = np.sqrt(np.abs(run.w))
    # The last 10 s: t ∈ [20, 30] s on the report's 30 s run, the window of the ZOH errors in docs/physics.md §3.
    e_p_win, e_R_win = _window_max(run, max(0.0, run.t[-1] - 10.0), run.t[-1])
    return {
        "position_error_final": float(run.position_error[-1]),
        "attitude_error_final": float(run.attitude_error[-1]),
        "position_error_max_last_10s": e_p_win,
        "attitude_error_max_last_10s": e_R_win,
        "max_abs_tilt": float(np.max(np.abs(alpha))),
        "max_abs_tilt_rate": float(np.max(np.abs(run.tilt_rates))),
        "rotor_speed_min": float(np.min(speeds)),
        "rotor_speed_max": float(np.max(speeds)),
        "hover_rotor_speed": params.hover_rotor_speed,
        "saturated_steps": int(np.sum(run.saturated)),
    }


def reproduce_report(
    out_dir: str | Path,
    dt: float = 1e-3,
    t_final: float = 30.0,
    presets: tuple[str, ...] = ("report", "realistic"),
    extra_runs: bool = True,
) -> dict[str, Any]:
    """Reproduce report §4.3 (figures 4.10-4.18) on the report and realistic presets.

    Task: p0 = (1, 0, 0), v0 = (0, 0, 1), R0 = I, ω0 = 0; x_d = cos t, y_d = 0, z_d = sin t;
    R_d = Rx(+0.1) (the report prints Rx(−0.1)); stable gains K_ω = (10, 10, 10). Each preset is run with the
    continuous closed loop (:func:`simulate_continuous`, RK4 at ``dt``; the report's Simulink set-up).

    Args:
        out_dir: Folder for the PNG figures (created).
        dt: RK4 step of the continuous runs (s); the report's Simulink step was 1e−4 s.
        t_final: Duration (s).
        presets: Which parameter presets to run and plot.
        extra_runs: Also run, on the realistic preset, the env's zero-order hold at 10 ms
            (:func:`simulate_zoh`, 1 ms plant steps) and the report's printed gains K_ω = (3, 3, 10)
            (continuous, RK4 10 ms), whose attitude error grows.

    Returns:
        Key numbers per run (final and last-10-s maximum errors, peak tilt and tilt rate, rotor-speed range,
        saturated steps) and, for the plotted runs, the figure paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    gains = Gains()
    results: dict[str, Any] = {}
    note = (
        "Departures from the report: R_d = Rx(+0.1) (report prints Rx(-0.1)); K_w = (10,10,10) (printed (3,3,10)"
        " is unstable); z_d = sin t (report line mislabels it x_d); Rdot = R S(w); w integrator starts at hover."
    )
    for preset in presets:
        params = tiltquad.get_params(preset)
        run = simulate_continuous(params, report_initial_state(params), report_reference, gains, t_final, dt)
        summary = _summary(run, params)
        summary["figures"] = _report_figures(run, out, preset, note + f" Preset {preset!r}, RK4 {dt * 1e3:g} ms.")
        results[preset] = summary
    if extra_runs:
        params = tiltquad.get_params("realistic")
        x0 = report_initial_state(params)
        zoh = simulate_zoh(params, x0, report_reference, gains, t_final, 1e-2, 10)
        results["realistic_zoh_10ms"] = _summary(zoh, params)
        printed = simulate_continuous(params, x0, report_reference, report_gains_as_printed(), t_final, 1e-2)
        results["realistic_printed_gains"] = _summary(printed, params)
    return results


def _report_figures(run: ClosedLoopRun, out: Path, preset: str, caption: str) -> list[str]:
    t = run.t
    ref = report_reference(t)
    p = tiltquad.position(run.states)
    R = tiltquad.rotation(run.states)
    paths = []
    for fig, axis, name in (("4_10", 0, "x"), ("4_11", 1, "y"), ("4_12", 2, "z")):
        paths.append(
            plotting.plot_timeseries(
                t,
                {name: p[:, axis], f"ref {name}_d": ref.position[:, axis]},
                f"{name} [m]",
                f"Fig. {fig.replace('_', '.')}: {name} coordinate vs time ({preset})",
                out / f"tiltquad_{preset}_fig{fig}_{name}.png",
                caption=caption,
            )
        )
    alpha = tiltquad.tilt_angles(run.states)
    paths.append(
        plotting.plot_timeseries(
            t,
            {f"alpha_{i + 1}": alpha[:, i] for i in range(4)},
            "tilt angle [rad]",
            f"Fig. 4.13: tilt angles ({preset})",
            out / f"tiltquad_{preset}_fig4_13_tilt.png",
            caption="The report's Fig. 4.13 has no caption in the text; the tilt angles are drawn here. " + caption,
        )
    )
    floor = 1e-16
    paths.append(
        plotting.plot_timeseries(
            t,
            {"|p_d - p|": np.maximum(run.position_error, floor)},
            "position error [m]",
            f"Fig. 4.14: position error ({preset})",
            out / f"tiltquad_{preset}_fig4_14_position_error.png",
            logy=True,
            caption=caption,
        )
    )
    euler = rot_to_euler_zyx(R)
    paths.append(
        plotting.plot_timeseries(
            t,
            {"|e_R|": np.maximum(run.attitude_error, floor)},
            "posture error |e_R| [rad]",
            f"Fig. 4.15: posture error ({preset}); final roll {euler[-1, 0]:.4f} rad",
            out / f"tiltquad_{preset}_fig4_15_posture_error.png",
            logy=True,
            caption=caption,
        )
    )
    paths.append(
        plotting.plot_trajectory_3d(
            p,
            R,
            f"Fig. 4.16: trajectory ({preset}); blue executed, red reference",
            out / f"tiltquad_{preset}_fig4_16_trajectory.png",
            reference=ref.position,
            n_frames=0,
        )
    )
    # The report's step was 1e−4 s: its "first 20000 steps" are t < 2 s, "from step 50000" is t >= 5 s.
    t_late = 5.0 if t[-1] > 10.0 else 0.5 * t[-1]  # shorter runs: their second half
    windows = (("4_17", t <= 2.0, "t in [0, 2] s"), ("4_18", t >= t_late, f"t in [{t_late:g}, {t[-1]:g}] s"))
    for fig, mask, label in windows:
        idx = np.flatnonzero(mask)
        frames = idx[np.linspace(0, len(idx) - 1, 10).astype(int)] - idx[0]
        paths.append(
            plotting.plot_trajectory_3d(
                p[idx],
                R[idx],
                f"Fig. {fig.replace('_', '.')}: posture along the trajectory, {label} ({preset})",
                out / f"tiltquad_{preset}_fig{fig}_postures.png",
                reference=ref.position[idx],
                frames=list(frames),
            )
        )
    return [str(x) for x in paths]


def open_loop(out_dir: str | Path, preset: str = "realistic", t_final: float = 4.0, dt: float = 1e-3) -> dict:
    """Report §3.4.3 open-loop run: hover inputs plus a tilt-rate pulse on propellers 1 and 3.

    From level hover the rotors keep the hover w while propellers 1 and 3 are tilted in opposite directions
    at 0.2 rad/s for t ∈ [0.5, 1.5) s (α1 → −0.2, α3 → +0.2 rad, then held). With α = (−a, 0, a, 0) the body
    wrench per docs/physics.md §3 is F·w = k_f w_h (0, 2 sin a, 2 + 2 cos a) and
    τ·w = (0, −2 k_m w_h sin a, 2 k_m w_h (1 − cos a)): a sideways push along +y (the over-actuation), a
    small loss of lift, and a pitch moment from the tilted drag torques that nothing counters: open loop the
    vehicle pitches over and falls (the report shows no numbers for its open-loop run to compare with).

    Args:
        out_dir: Folder for the PNG figures.
        preset: Parameter preset.
        t_final: Duration (s).
        dt: RK4 step (s).

    Returns:
        Final position, Euler angles and tilt angles, and the figure paths.
    """
    params = tiltquad.get_params(preset)
    out = Path(out_dir)
    u_hover = tiltquad.hover_inputs(params)

    def inputs(t: float, _x: np.ndarray) -> np.ndarray:
        u = u_hover.copy()
        if 0.5 <= t < 1.5 - 1e-12:
            u[4:] = (-0.2, 0.0, 0.2, 0.0)
        return u

    traj = simulate(tiltquad, tiltquad.hover_state(params), inputs, params, t_final, dt)
    p = tiltquad.position(traj.states)
    R = tiltquad.rotation(traj.states)
    euler = rot_to_euler_zyx(R)
    alpha = tiltquad.tilt_angles(traj.states)
    cap = f"Open loop ({preset}): hover w, tilt rates (-0.2, 0, 0.2, 0) rad/s for t in [0.5, 1.5) s."
    figs = [
        plotting.plot_timeseries(
            traj.t, {k: p[:, i] for i, k in enumerate("xyz")}, "position [m]", "Open loop: position",
            out / f"tiltquad_{preset}_open_loop_position.png", caption=cap,
        ),
        plotting.plot_timeseries(
            traj.t, {k: euler[:, i] for i, k in enumerate(("roll", "pitch", "yaw"))}, "angle [rad]",
            "Open loop: ZYX Euler angles", out / f"tiltquad_{preset}_open_loop_euler.png", caption=cap,
        ),
        plotting.plot_timeseries(
            traj.t, {f"alpha_{i + 1}": alpha[:, i] for i in range(4)}, "tilt angle [rad]",
            "Open loop: tilt angles", out / f"tiltquad_{preset}_open_loop_tilt.png", caption=cap,
        ),
        plotting.plot_trajectory_3d(p, R, "Open loop: trajectory", out / f"tiltquad_{preset}_open_loop_3d.png"),
    ]  # fmt: skip
    return {
        "final_position": p[-1].tolist(),
        "final_euler_zyx": euler[-1].tolist(),
        "final_tilt": alpha[-1].tolist(),
        "figures": [str(f) for f in figs],
    }
