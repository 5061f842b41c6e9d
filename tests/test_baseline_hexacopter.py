"""The report's hexacopter controller (§4.1) against the closed-loop figures of docs/physics.md §2."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from baselines import hexacopter as bh
from baselines.report import hexacopter as rh
from rwvtol_gym import spatial
from rwvtol_gym.simulate import simulate
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import hexacopter as hx

REPORT = hx.PRESETS["report"]
FIREFLY = hx.PRESETS["firefly"]
FIREFLY_NO_LAG = dataclasses.replace(FIREFLY, motor_time_constant=0.0)
H = 1e-3  # the report's control and RK4 step used in docs/physics.md §2 (zero-order hold)


def _e_z_analytic(t: np.ndarray, e0: float) -> np.ndarray:
    """Height error of ë + Kd_z ė + Kp_z e = 0 from e(0) = e0, ė(0) = 0 (poles λ1, λ2 of the report's gains)."""
    l1, l2 = np.sort(np.real(bh.REPORT_Z_POLES))
    return e0 * (l2 * np.exp(l1 * t) - l1 * np.exp(l2 * t)) / (l2 - l1)


@pytest.fixture(scope="module")
def report_run() -> Any:
    """The report's closed loop, 20 s at 1 ms, as a batch: row 0 from z0 = 1 (report IC), row 1 from z0 = 1.5."""
    x0 = np.stack([rh.report_initial_state(REPORT, 1.0), rh.report_initial_state(REPORT, 1.5)])
    tr = rh.closed_loop(REPORT, bh.report_gains(), x0, 20.0, control_dt=H)
    e_z = rh.REPORT_TRAJECTORY(tr.t).position[:, None, 2] - hx.position(tr.states)[..., 2]
    return tr, spatial.rot_to_euler_zyx(hx.rotation(tr.states)), e_z


# ----------------------------------------------------------------------------------------------------------------
# Gains
def test_report_gains_and_their_poles() -> None:
    g = bh.report_gains()
    assert (g.kp_z, g.kd_z) == (0.1, 1.0)
    assert g.kp_attitude == g.kd_attitude == (0.01, 0.01, 0.01)
    # docs/physics.md §2: height error poles −0.113, −0.887; attitude s² + 1.136 s + 1.136 on I = 8.8e−3.
    np.testing.assert_allclose(np.sort(bh.REPORT_Z_POLES.real), [-0.8873, -0.1127], atol=1e-4)
    np.testing.assert_allclose(np.abs(bh.REPORT_ATTITUDE_POLES) ** 2, 0.01 / 8.8e-3, rtol=1e-12)
    np.testing.assert_allclose(-2 * bh.REPORT_ATTITUDE_POLES.real, 0.01 / 8.8e-3, rtol=1e-12)


def test_design_gains_transplant_the_report_loop() -> None:
    """design_gains(report) = the report's gains; on the Firefly Kp = Kd = 1.136·I_ii (docs/physics.md §2)."""
    g_rep, g_d = bh.report_gains(), bh.design_gains(REPORT)
    np.testing.assert_allclose([g_d.kp_z, g_d.kd_z], [g_rep.kp_z, g_rep.kd_z], rtol=1e-12)
    np.testing.assert_allclose(g_d.kp_attitude, g_rep.kp_attitude, rtol=1e-12)
    np.testing.assert_allclose(g_d.kd_attitude, g_rep.kd_attitude, rtol=1e-12)
    g_ff = bh.design_gains(FIREFLY)
    np.testing.assert_allclose(g_ff.kp_attitude, (0.01 / 8.8e-3) * FIREFLY.inertia_diagonal, rtol=1e-12)
    np.testing.assert_allclose(g_ff.kd_attitude, (0.01 / 8.8e-3) * FIREFLY.inertia_diagonal, rtol=1e-12)
    np.testing.assert_allclose(g_ff.kp_attitude[0], 1.136 * 0.0347563, rtol=5e-4)


@pytest.mark.parametrize("name", ["report", "firefly"])
def test_designed_loops_have_the_requested_poles(name: str) -> None:
    """Each linearised channel's closed-loop eigenvalues equal the poles handed to place_poles."""
    p = hx.PRESETS[name]
    g = bh.hover_gains(p)
    att = np.sort_complex(np.roots([1.0, 2 * 0.8 * 8.0, 64.0]))
    wn_yaw = np.sqrt(bh.yaw_authority(p) / p.inertia_zz)
    assert wn_yaw < 8.0  # the yaw authority, not the roll/pitch bandwidth, limits the yaw loop
    yaw = np.sort_complex(np.roots([1.0, 2 * 0.8 * wn_yaw, wn_yaw**2]))
    outer = np.sort_complex(np.roots([1.0, 2 * 0.9 * 2.0, 4.0]))
    for i, (inertia, poles) in enumerate(zip(p.inertia_diagonal, (att, att, yaw), strict=True)):
        A = np.array([[0.0, 1.0], [-g.kp_attitude[i] / inertia, -g.kd_attitude[i] / inertia]])  # I η̈ = −Kp η − Kd η̇
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)), poles, rtol=1e-10)
    for kp, kd in ((g.kp_z, g.kd_z), (g.kp_position, g.kd_position)):
        np.testing.assert_allclose(np.sort_complex(np.roots([1.0, kd, kp])), outer, rtol=1e-10)


@pytest.mark.parametrize("name", ["report", "firefly"])
def test_yaw_authority(name: str) -> None:
    """Alternating layout at hover: one spin triple to 0 or ω_max gives τ_z = 3 b min(2ω_h², 2(ω_max² − ω_h²))."""
    p = hx.PRESETS[name]
    wh2 = p.mass * p.gravity / (6 * p.thrust_coefficient)
    expected = 3 * p.drag_coefficient * min(2 * wh2, 2 * (p.max_rotor_speed**2 - wh2))
    assert bh.yaw_authority(p) == pytest.approx(expected, rel=1e-12)  # Firefly 0.2354 N·m, report 0.1756 N·m
    w = bh.allocate_with_priority(p.mass * p.gravity, np.array([0.0, 0.0, expected]), p)
    np.testing.assert_allclose(hx.allocation_matrix(p) @ w**2, [p.mass * p.gravity, 0, 0, expected], atol=1e-9)
    # A triple at zero is ω² ≈ 0 up to the rounding of ω_h²-sized sums (1e-10 here): its square root is then
    # ~1e-5 rad/s, and how far from 0 differs between machines, so the check is on ω².
    at_zero = np.min(w**2) == pytest.approx(0.0, abs=1e-9 * p.max_rotor_speed**2)
    assert at_zero or np.max(w) == pytest.approx(p.max_rotor_speed)


def test_report_position_loop_is_stable_around_the_report_attitude_loop() -> None:
    """The addition's gains for the slow report attitude loop: the cascade x⁽⁴⁾ + a x⁽³⁾ + a ẍ + a Kd ẋ + a Kp x
    (a = Kp/I of the attitude loop, ẍ = g θ, θ_d = a_x/g) has all poles in the left half plane."""
    g = bh.report_gains()
    a = g.kp_attitude[0] / REPORT.inertia_xx
    poles = np.roots([1.0, a, a, a * g.kd_position, a * g.kp_position])
    assert np.all(poles.real < -0.2)  # the best any PD achieves on this cascade is −0.28


# ----------------------------------------------------------------------------------------------------------------
# The report's closed loop
def test_report_euler_angles_converge(report_run: Any) -> None:
    """docs/physics.md §2: η 0.5 → (−0.018, −0.028, −0.016) at 5 s, ~1.6e−3 (θ, largest) at 10 s, ~0 by 20 s."""
    tr, eta, _ = report_run
    k5, k10 = int(round(5.0 / H)), int(round(10.0 / H))
    np.testing.assert_allclose(eta[k5, 0], [-0.018, -0.028, -0.016], atol=1.5e-3)  # measured −0.0189, −0.0274, −0.0161
    assert np.argmax(np.abs(eta[k10, 0])) == 1
    assert 1.4e-3 < abs(eta[k10, 0, 1]) < 1.8e-3  # measured 1.57e−3
    assert np.max(np.abs(eta[k10:, 0])) < 2e-3  # measured 1.72e−3
    assert np.max(np.abs(eta[-1, 0])) < 1e-5  # measured 2.3e−6


def test_report_rotor_speeds(report_run: Any) -> None:
    """docs/physics.md §2: rotor speeds ≤ 556 rad/s (peak at the start, from the 0.5 rad attitude error)."""
    tr, _, _ = report_run
    assert 550.0 < np.max(tr.inputs[:, 0]) < 556.5  # measured 556.07
    assert np.min(tr.inputs[:, 0]) > 0.0  # never saturated at 0 either
    assert np.max(tr.inputs) < REPORT.max_rotor_speed


def test_report_z_error_is_at_discretisation_level(report_run: Any) -> None:
    """z(0) = z_d(0): the exact inversion leaves only the zero-order-hold error, max |e_z| ≈ 0.86·h.

    The hold is the only error source, so the error must scale with h: a 4 ms run gives the same 0.86·h.
    The bounds 0.80–0.92·h accept RK4 and rounding but reject an O(1) error or one that does not scale.
    """
    _, _, e_z = report_run
    assert 0.80 * H < np.max(np.abs(e_z[:, 0])) < 0.92 * H  # measured 0.861·h
    h4 = 4e-3
    tr4 = rh.closed_loop(REPORT, bh.report_gains(), rh.report_initial_state(REPORT), 8.0, control_dt=h4)
    e4 = np.cos(tr4.t) - hx.position(tr4.states)[:, 2]
    assert 0.80 * h4 < np.max(np.abs(e4)) < 0.92 * h4  # measured 0.861·h


def test_report_z_error_poles_first_20s(report_run: Any) -> None:
    """From z0 = 1.5: e_z(10, 20 s) ≈ 0.1855, 0.0601 analytically (docs/physics.md §2: simulated 0.1855, 0.0606).

    Tolerance 1e−3 ≈ the 0.86·h zero-order-hold error at h = 1 ms that rides on the exponential decay.
    """
    tr, _, e_z = report_run
    np.testing.assert_allclose(np.abs(_e_z_analytic(np.array([10.0, 20.0]), -0.5)), [0.1855, 0.0601], atol=1e-4)
    for t, physics_sim in ((10.0, 0.1855), (20.0, 0.0606)):
        k = int(round(t / H))
        assert abs(e_z[k, 1]) == pytest.approx(abs(_e_z_analytic(t, -0.5)), abs=1e-3)
        assert abs(e_z[k, 1]) == pytest.approx(physics_sim, abs=2e-4)  # measured 0.18553, 0.06058


def test_report_z_error_poles_20_to_40s(report_run: Any) -> None:
    """Continuing the z0 = 1.5 run to 40 s: e_z(30, 40 s) ≈ 0.0195, 0.0063 (simulated 0.0193, 0.0063)."""
    tr, _, _ = report_run
    x20 = tr.states[-1, 1]
    tr2 = rh.closed_loop(REPORT, bh.report_gains(), x20, 20.0, control_dt=H,
                         trajectory=lambda t: rh.REPORT_TRAJECTORY(np.asarray(t) + 20.0))  # fmt: skip
    e_z = np.cos(tr2.t + 20.0) - hx.position(tr2.states)[:, 2]
    np.testing.assert_allclose(np.abs(_e_z_analytic(np.array([30.0, 40.0]), -0.5)), [0.0195, 0.0063], atol=1e-4)
    for t, physics_sim in ((30.0, 0.0193), (40.0, 0.0063)):
        k = int(round((t - 20.0) / H))
        assert abs(e_z[k]) == pytest.approx(abs(_e_z_analytic(t, -0.5)), abs=1e-3)
        assert abs(e_z[k]) == pytest.approx(physics_sim, abs=2e-4)  # measured 0.01931, 0.00632


def test_firefly_with_scaled_gains() -> None:
    """docs/physics.md §2: the Firefly with Kp = Kd = 1.136·I_ii brings η from 0.5 to |η| < 1.4e−3 by 10 s.

    Measured 1.406e−3 (φ) at exactly 10 s, the lightly damped (ζ = 0.53) decay e^(−0.568 t) being at a crest
    there; the 1.45e−3 bound rejects the unscaled gains (ψ ≈ 0.02 at 60 s).
    """
    tr = rh.closed_loop(FIREFLY_NO_LAG, bh.design_gains(FIREFLY_NO_LAG), rh.report_initial_state(FIREFLY_NO_LAG), 10.0)
    eta = spatial.rot_to_euler_zyx(hx.rotation(tr.states))
    assert np.max(np.abs(eta[-1])) < 1.45e-3
    assert np.max(np.abs(eta[-1])) > 5e-4  # and it is the designed, not a faster, loop
    assert np.max(tr.inputs) < FIREFLY.max_rotor_speed  # measured 637 rad/s: no saturation


def test_position_loop_holds_hover_from_an_offset() -> None:
    """Addition to the report: from a 1 m offset in x, y, z the Firefly (with its 25 ms motor lag) is back
    within 5 cm on every axis by 10 s at the env's 100 Hz control (measured 1.3e−7 m; peak tilt 0.34 rad)."""
    r = rh.hover_from_offset(FIREFLY, offset=(1.0, -1.0, 1.0), t_final=10.5)
    assert max(r["max_abs_error_after_10s"]) < 0.05
    assert r["position_error_5s"] < 0.05
    assert r["max_tilt"] < bh.hover_gains(FIREFLY).max_tilt + 0.05
    assert r["max_rotor_speed"] <= FIREFLY.max_rotor_speed


# ----------------------------------------------------------------------------------------------------------------
# The law itself
def _random_inputs(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    p = rng.normal(size=(n, 3))
    v = rng.normal(size=(n, 3))
    R = spatial.euler_zyx_to_rot(rng.uniform(-0.6, 0.6, (n, 3)) + np.array([0.0, 0.0, 2.5]))
    w = rng.normal(size=(n, 3))
    return p, v, R, w


@pytest.mark.parametrize("position_loop", [False, True])
def test_control_law_batch_equals_single(position_loop: bool) -> None:
    rng = np.random.default_rng(0)
    p, v, R, w = _random_inputs(rng, 6)
    ref = rh.REPORT_TRAJECTORY(rng.uniform(0.0, 10.0, 6))
    ref = dataclasses.replace(ref, rotation=spatial.euler_zyx_to_rot(rng.uniform(-0.3, 0.3, (6, 3))),
                              body_rates=rng.normal(size=(6, 3)))  # fmt: skip
    g = bh.hover_gains(FIREFLY)
    batch = bh.control_law(p, v, R, w, ref, FIREFLY, g, position_loop)
    assert batch.shape == (6, 6)
    for i in range(6):
        ref_i = Reference(*(getattr(ref, f.name)[i] for f in dataclasses.fields(Reference)))
        np.testing.assert_array_equal(
            batch[i], bh.control_law(p[i], v[i], R[i], w[i], ref_i, FIREFLY, g, position_loop)
        )


def test_control_law_reproduces_the_wrench() -> None:
    """Inside the rotor limits the mixer meets T = m(z̈_d + ... + g)/R33 and τ = Kp e + Kd ė exactly."""
    p = REPORT
    g = bh.report_gains()
    eta = np.array([0.2, -0.1, 0.3])
    R = spatial.euler_zyx_to_rot(eta)
    nu = np.array([0.1, -0.2, 0.05])
    ref = rh.REPORT_TRAJECTORY(np.asarray(0.7))
    pos, vel = np.array([0.0, 0.0, 0.9]), np.array([0.0, 0.0, 0.1])
    w = bh.control_law(pos, vel, R, nu, ref, p, g)
    wrench = hx.allocation_matrix(p) @ w**2
    z_dd = -np.cos(0.7) + 0.1 * (np.cos(0.7) - 0.9) + 1.0 * (-np.sin(0.7) - 0.1)
    assert wrench[0] == pytest.approx(p.mass * (z_dd + p.gravity) / (np.cos(0.2) * np.cos(-0.1)), rel=1e-12)
    eta_dot = spatial.euler_zyx_rate_matrix(eta) @ nu
    np.testing.assert_allclose(wrench[1:], 0.01 * (0.0 - eta) + 0.01 * (0.0 - eta_dot), rtol=1e-10)


def test_yaw_error_is_wrapped() -> None:
    """ψ = π − 0.05 towards ψ_d = −π + 0.05 is +0.1 rad the short way, not −2π + 0.1."""
    p = REPORT
    g = bh.report_gains()
    R = spatial.euler_zyx_to_rot(np.array([0.0, 0.0, np.pi - 0.05]))
    ref = Reference.setpoint(np.zeros(3), spatial.euler_zyx_to_rot(np.array([0.0, 0.0, -np.pi + 0.05])))
    w = bh.control_law(np.zeros(3), np.zeros(3), R, np.zeros(3), ref, p, g)
    tau = (hx.allocation_matrix(p) @ w**2)[1:]
    np.testing.assert_allclose(tau, [0.0, 0.0, 0.01 * 0.1], atol=1e-12)


def test_guards_near_and_past_ninety_degrees() -> None:
    """R33 → 0 or < 0 must not divide by ~0: the thrust stays finite and the speeds stay in [0, ω_max]."""
    p = FIREFLY
    g = bh.design_gains(p)
    ref = Reference.setpoint(np.zeros(3))
    for tilt in (np.pi / 2 - 1e-9, np.pi / 2, 2.0, np.pi - 1e-3):
        R = spatial.euler_zyx_to_rot(np.array([0.0, tilt, 0.0]))
        w = bh.control_law(np.zeros(3), np.zeros(3), R, np.array([0.3, -0.2, 0.1]), ref, p, g, position_loop=True)
        assert np.all(np.isfinite(w))
        assert np.all((w >= 0.0) & (w <= p.max_rotor_speed))
        assert hx.allocation_matrix(p)[0] @ w**2 <= p.mass * 9.81 / g.r33_min * 1.0001
    # A wild height error saturates every rotor, never more.
    w = bh.control_law(np.array([0.0, 0.0, -1e3]), np.zeros(3), np.eye(3), np.zeros(3), ref, p, g)
    np.testing.assert_allclose(w, p.max_rotor_speed)


def test_position_loop_tilts_towards_the_target_with_yaw() -> None:
    """At yaw 90° a target on world +x is a roll: body −y points to world +x, so φ_d = atan(a_x/g) > 0."""
    p = REPORT
    g = bh.hover_gains(p)
    R = spatial.euler_zyx_to_rot(np.array([0.0, 0.0, np.pi / 2]))
    ref = Reference.setpoint(np.array([0.1, 0.0, 0.0]), R)
    w = bh.control_law(np.zeros(3), np.zeros(3), R, np.zeros(3), ref, p, g, position_loop=True)
    tau = (hx.allocation_matrix(p) @ w**2)[1:]
    # R e3 = Rz(90°)·(0, −sin φ, cos φ) = (sin φ, 0, cos φ): θ_d = 0, ψ error 0, so τ = (Kp_φ φ_d, 0, 0).
    a_x = g.kp_position * 0.1
    phi_d = np.arctan2(a_x, np.hypot(0.0, p.gravity))
    np.testing.assert_allclose(tau, [g.kp_attitude[0] * phi_d, 0.0, 0.0], atol=1e-9)


def test_priority_allocation() -> None:
    """Unsaturated: the report's A⁺(T, τ). Saturated: thrust and roll/pitch kept, yaw cut to what is left."""
    p = FIREFLY
    A = hx.allocation_matrix(p)
    rng = np.random.default_rng(3)
    T = rng.uniform(0.8, 1.2, 5) * p.mass * p.gravity
    tau = rng.uniform(-0.05, 0.05, (5, 3))
    np.testing.assert_allclose(bh.allocate_with_priority(T, tau, p), hx.rotor_speeds_from_wrench(T, tau, p), rtol=1e-12)
    # An unreachable yaw torque: priority keeps T, τ_x, τ_y and gives the largest feasible τ_z; the clip loses T.
    T0, tau0 = p.mass * p.gravity, np.array([0.3, -0.2, 2.0])
    w = bh.allocate_with_priority(T0, tau0, p)
    wrench = A @ w**2
    np.testing.assert_allclose(wrench[:3], [T0, 0.3, -0.2], rtol=1e-9)
    assert 0.0 < wrench[3] < 2.0 and np.all(w <= p.max_rotor_speed) and np.all(w >= 0.0)
    assert np.isclose(w.min(), 0.0, atol=1e-6) or np.isclose(w.max(), p.max_rotor_speed)  # yaw used to the limit
    clipped = A @ hx.rotor_speeds_from_wrench(T0, tau0, p) ** 2
    assert abs(clipped[0] - T0) > 0.05 * T0
    # With an idle speed the bounds move, thrust and roll/pitch are still met.
    bounds = (np.full(6, 250.0), np.full(6, p.max_rotor_speed))
    w_idle = bh.allocate_with_priority(T0, tau0, p, bounds)
    assert np.all(w_idle >= 250.0 - 1e-9)
    np.testing.assert_allclose((A @ w_idle**2)[:3], [T0, 0.3, -0.2], rtol=1e-9)
    # Batch-first and consistent with single calls.
    Tb, taub = np.array([T0, T[0]]), np.stack([tau0, tau[0]])
    np.testing.assert_array_equal(bh.allocate_with_priority(Tb, taub, p)[0], w)
    with pytest.raises(ValueError, match="saturation"):
        bh.control_law(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), Reference.setpoint(np.zeros(3)), p,
                       bh.report_gains(), saturation="nope")  # fmt: skip


def test_priority_allocation_protects_thrust_from_an_unreachable_yaw_demand() -> None:
    """Firefly, report IC (ψ0 = 0.5), position loop with yaw as fast as roll/pitch (ω_n = 8): the yaw PD asks
    ~13× the yaw authority. The plain clip then trades away thrust and roll/pitch and the vehicle is thrown
    metres off (measured 4.6 m); the priority allocation keeps them and recovers as with the designed yaw."""
    p = FIREFLY
    outer = np.roots([1.0, 2 * 0.9 * 2.0, 4.0])
    g8 = bh.design_gains(p, attitude_poles=np.roots([1.0, 2 * 0.8 * 8.0, 64.0]), z_poles=outer, position_poles=outer)
    x0 = rh.report_initial_state(p)
    drift = {}
    for saturation in ("priority", "clip"):

        def controller(t: float, x: np.ndarray, saturation: str = saturation) -> np.ndarray:
            ref = rh.REPORT_TRAJECTORY(np.asarray(t))
            return bh.control_law(hx.position(x), hx.velocity(x), hx.rotation(x), hx.body_rates(x), ref, p, g8,
                                  True, saturation)  # fmt: skip

        tr = simulate(hx, x0, controller, p, 2.5, 0.01, 10)
        drift[saturation] = np.max(np.abs(hx.position(tr.states)[:, :2]))
    assert drift["priority"] < 0.5  # measured 0.43 m
    assert drift["clip"] > 2.0  # measured 4.6 m


def test_gains_validation() -> None:
    g = bh.report_gains()
    with pytest.raises(ValueError, match="kp_z"):
        dataclasses.replace(g, kp_z=-1.0)
    with pytest.raises(ValueError, match="kd_attitude"):
        dataclasses.replace(g, kd_attitude=(0.01, 0.01))
    with pytest.raises(ValueError, match="r33_min"):
        dataclasses.replace(g, r33_min=0.0)
    with pytest.raises(ValueError, match="max_tilt"):
        dataclasses.replace(g, max_tilt=2.0)


# ----------------------------------------------------------------------------------------------------------------
# Policy wrapper (against a minimal env exposing the documented interface)
class _StubEnv:
    """What BaselinePolicy reads from an env: params, control_dt, decode_observation, command_to_action."""

    def __init__(self, params: hx.Params) -> None:
        self.params = params
        self.control_dt = 0.01
        self.unwrapped = self
        self.ref = Reference.setpoint(np.array([[0.5, -0.5, 1.0]]))
        self.idle = 200.0

    def encode(self, p: np.ndarray, v: np.ndarray, R: np.ndarray, w: np.ndarray) -> np.ndarray:
        return np.concatenate([p, v, R.reshape(-1, 9), w], axis=-1)

    def decode_observation(self, obs: np.ndarray) -> dict[str, Any]:
        obs = np.asarray(obs).reshape(-1, 18)
        n = obs.shape[0]
        ref = Reference(*(np.repeat(getattr(self.ref, f.name), n, axis=0) for f in dataclasses.fields(Reference)))
        return {"position": obs[:, :3], "velocity": obs[:, 3:6], "rotation": obs[:, 6:15].reshape(-1, 3, 3),
                "body_rates": obs[:, 15:18], "reference": ref}  # fmt: skip

    # Actions map affinely onto [idle, ω_max] like the hexacopter envs (idle speed above 0).
    def command_to_action(self, command: np.ndarray) -> np.ndarray:
        lo, hi = self.idle, self.params.max_rotor_speed
        return 2.0 * (np.asarray(command) - lo) / (hi - lo) - 1.0

    def action_to_command(self, action: np.ndarray) -> np.ndarray:
        lo, hi = self.idle, self.params.max_rotor_speed
        return lo + 0.5 * (np.asarray(action) + 1.0) * (hi - lo)


def test_policy_predict_matches_control_law() -> None:
    env = _StubEnv(FIREFLY)
    policy = bh.HexacopterFeedbackLinearization.from_env(env)
    assert policy.position_loop and policy.gains == bh.hover_gains(FIREFLY)
    np.testing.assert_allclose(policy.rotor_speed_bounds[0], 200.0)
    np.testing.assert_allclose(policy.rotor_speed_bounds[1], FIREFLY.max_rotor_speed)
    rng = np.random.default_rng(1)
    p, v, R, w = _random_inputs(rng, 4)
    obs = env.encode(p, v, R, w)
    action, state = policy.predict(obs)
    assert state is None and action.shape == (4, 6) and action.dtype == np.float32
    assert policy._ctrl_state.shape == (4, 0)
    # Some of these random states saturate the rotors: the commands stay within [idle, ω_max], i.e. [−1, 1].
    assert np.all(np.abs(action) <= 1.0 + 1e-6)
    expected = bh.control_law(p, v, R, w, env.decode_observation(obs)["reference"], FIREFLY, policy.gains, True,
                              rotor_speed_bounds=policy.rotor_speed_bounds)  # fmt: skip
    np.testing.assert_allclose(action, env.command_to_action(expected), rtol=1e-6, atol=1e-6)
    single, _ = policy.predict(obs[2])
    assert single.shape == (6,)
    np.testing.assert_allclose(single, action[2], atol=1e-6)
    report_policy = bh.HexacopterFeedbackLinearization(_StubEnv(REPORT), position_loop=False)
    np.testing.assert_allclose(report_policy.gains.kp_attitude, bh.report_gains().kp_attitude, rtol=1e-12)


# ----------------------------------------------------------------------------------------------------------------
def test_open_loop_matches_the_torque_formula(tmp_path: Any) -> None:
    """Report §3.3.2: hover speeds with a roll differential; ṗ(0) = (√3/2)kl ω_h²·8δ / I_xx; φ grows, y < 0."""
    r = rh.open_loop(tmp_path, t_final=1.0)
    assert r["initial_roll_acceleration_model"] == pytest.approx(r["initial_roll_acceleration_formula"], rel=1e-10)
    assert r["euler_end"][0] > 0.0 and r["position_end"][1] < 0.0
    # Constant torque on a symmetric body from rest: φ(1 s) ≈ ṗ(0)·t²/2 while the tilt is small.
    assert r["euler_end"][0] == pytest.approx(0.5 * r["initial_roll_acceleration_formula"], rel=1e-2)
    for path in r["figures"].values():
        assert (tmp_path / path.split("/")[-1]).stat().st_size > 0


@pytest.mark.slow
def test_reproduce_report_writes_figures_and_numbers(tmp_path: Any) -> None:
    """The full reproduction (about a minute): figures 4.1–4.5, Firefly runs and the hover figure."""
    r = rh.reproduce_report(tmp_path)
    assert set(r["figures"]) >= {"fig4_1_z", "fig4_2_error", "fig4_3_euler", "fig4_4_trajectory", "fig4_5_orientation",
                                 "hover_position_loop"}  # fmt: skip
    for path in r["figures"].values():
        assert (tmp_path / path.split("/")[-1]).stat().st_size > 0
    np.testing.assert_allclose(r["report"]["euler_5s"], [-0.018, -0.028, -0.016], atol=1.5e-3)
    assert r["report"]["max_rotor_speed"] < 556.5
    assert r["report"]["max_abs_ez"] < 0.92e-3
    assert max(abs(e) for e in r["firefly_no_lag"]["euler_10s"]) < 1.45e-3
    # The unscaled gains are far slower: after 60 s their yaw error is still over twice the designed gains' at
    # 10 s (measured 2.1e−3 against 6.2e−4 rad with I_zz = I_xx + I_yy; 2.1e−2 with RotorS's invalid I_zz).
    assert abs(r["firefly_report_gains_psi_60s"]) > 2.0 * abs(r["firefly_no_lag"]["euler_10s"][2])
    assert r["hover"]["position_error_10s"] < 0.05
