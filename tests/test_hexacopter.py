"""Known answers for the hexacopter model (docs/physics.md §2 and §5)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rwvtol_gym import spatial
from rwvtol_gym.integrators import integrate
from rwvtol_gym.vehicles import hexacopter as hx

REPORT = hx.PRESETS["report"]
FIREFLY = hx.PRESETS["firefly"]
FIREFLY_NO_LAG = dataclasses.replace(FIREFLY, motor_time_constant=0.0)
REPORT_LAG = dataclasses.replace(REPORT, motor_time_constant=0.02)
ALL_VARIANTS = {"report": REPORT, "report_lag": REPORT_LAG, "firefly": FIREFLY, "firefly_no_lag": FIREFLY_NO_LAG}


def _random_state(rng: np.random.Generator, params: hx.Params, batch: tuple[int, ...] = ()) -> np.ndarray:
    R = spatial.euler_zyx_to_rot(rng.uniform(-1.0, 1.0, batch + (3,)))
    speeds = rng.uniform(300.0, 700.0, batch + (6,))
    return hx.make_state(rng.normal(size=batch + (3,)), rng.normal(size=batch + (3,)), R,
                         rng.normal(size=batch + (3,)), params, rotor_speeds=speeds)  # fmt: skip


# ----------------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(ALL_VARIANTS))
def test_hover_trim(name: str) -> None:
    """docs/physics.md §2: equal ω_i = √(mg/(6k)) hold hover, ‖ẋ‖ ≈ 6e−15 (here < 1e−12), with and without lag."""
    p = ALL_VARIANTS[name]
    x = hx.hover_state(p, position=(1.0, -2.0, 3.0))
    assert x.shape == (hx.state_size(p),)
    assert hx.state_size(p) == (19 if p.has_motor_lag else 13)
    xdot = hx.derivative(x, hx.hover_inputs(p), p)
    assert np.linalg.norm(xdot) < 1e-12
    np.testing.assert_allclose(hx.hover_rotor_speed(p), np.sqrt(p.mass * p.gravity / (6 * p.thrust_coefficient)))


def test_state_size_constant_is_the_no_lag_size() -> None:
    assert hx.STATE_SIZE == 13 == hx.state_size(REPORT) == hx.state_size(FIREFLY_NO_LAG)
    assert hx.state_size(FIREFLY) == 19
    with pytest.raises(ValueError, match="19 entries"):
        hx.derivative(np.zeros(13), np.zeros(6), FIREFLY)


def test_allocation_reproduces_corrected_formulas_report_layout() -> None:
    """docs/physics.md §2 corrected torques, typed out literally, against the geometry-derived mixer."""
    p = REPORT
    k, b, l = p.thrust_coefficient, p.drag_coefficient, p.arm_length  # noqa: E741 - the report’s symbol
    rng = np.random.default_rng(0)
    w = rng.uniform(0.0, p.max_rotor_speed, (20, 6))
    w1, w2, w3, w4, w5, w6 = (w[:, i] ** 2 for i in range(6))
    T = k * (w1 + w2 + w3 + w4 + w5 + w6)
    tau_x = (np.sqrt(3.0) / 2.0) * k * l * (w2 + w3 - w5 - w6)
    tau_y = k * l * (-w1 - 0.5 * w2 + 0.5 * w3 + w4 + 0.5 * w5 - 0.5 * w6)
    tau_z = b * (-w1 + w2 - w3 + w4 - w5 + w6)  # −Σ s_i b ω_i², s = (+1, −1, +1, −1, +1, −1)
    expected = np.stack([T, tau_x, tau_y, tau_z], axis=-1)
    got = (w**2) @ hx.allocation_matrix(p).T
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-14 * np.abs(expected).max())


def test_allocation_firefly_layout() -> None:
    """RotorS Firefly (rotors at 30°, 90°, …, 330°; ccw, cw, …): τ from sin/cos of those angles, literally."""
    p = FIREFLY
    k, b, l = p.thrust_coefficient, p.drag_coefficient, p.arm_length  # noqa: E741 - the report’s symbol
    w = np.random.default_rng(1).uniform(0.0, p.max_rotor_speed, (20, 6))
    w1, w2, w3, w4, w5, w6 = (w[:, i] ** 2 for i in range(6))
    tau_x = k * l * (0.5 * w1 + w2 + 0.5 * w3 - 0.5 * w4 - w5 - 0.5 * w6)
    tau_y = (np.sqrt(3.0) / 2.0) * k * l * (-w1 + w3 + w4 - w6)
    tau_z = b * (-w1 + w2 - w3 + w4 - w5 + w6)
    got = (w**2) @ hx.allocation_matrix(p).T
    np.testing.assert_allclose(got[:, 1:], np.stack([tau_x, tau_y, tau_z], -1), rtol=1e-12, atol=1e-16)


def test_yaw_torque_includes_rotor_acceleration_with_lag() -> None:
    """τ_z = −Σ s_i (b ω_i² + I_r ω̇_i), read back from ν̇ at ν = 0 (no gyroscopic or ν×Iν terms)."""
    p = REPORT_LAG
    rng = np.random.default_rng(2)
    w = rng.uniform(300.0, 700.0, 6)
    cmd = rng.uniform(300.0, 700.0, 6)
    x = hx.make_state(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), p, rotor_speeds=w)
    xdot = hx.derivative(x, cmd, p)
    w_dot = (cmd - w) / p.motor_time_constant
    np.testing.assert_allclose(xdot[13:19], w_dot, rtol=1e-14)
    s = np.array([1, -1, 1, -1, 1, -1])
    tau_z = -np.sum(s * (p.drag_coefficient * w**2 + p.rotor_inertia * w_dot))
    assert xdot[12] * p.inertia_zz == pytest.approx(tau_z, rel=1e-12)


# ----------------------------------------------------------------------------------------------------------------
def _total_angular_momentum(x: np.ndarray, rotors: np.ndarray, p: hx.Params) -> np.ndarray:
    """H = R (I ν + I_r ω_Γ e3), ω_Γ = Σ s_i ω_i: body plus rotors, world frame."""
    omega_gamma = rotors @ p.spins
    h_body = p.inertia_diagonal * hx.body_rates(x) + p.rotor_inertia * omega_gamma * np.array([0.0, 0.0, 1.0])
    return hx.rotation(x) @ h_body


def _flipped_gyro(x: np.ndarray, u: np.ndarray, p: hx.Params) -> np.ndarray:
    """The model with the gyroscopic term's sign flipped (+Γ instead of −Γ): must NOT conserve H."""
    d = hx.derivative(x, u, p)
    rotors = hx.rotor_speeds(x) if p.has_motor_lag else u
    nu = hx.body_rates(x)
    gamma = p.rotor_inertia * (rotors @ p.spins) * np.array([nu[1], -nu[0], 0.0])  # I_r ν × (0, 0, ω_Γ)
    d[10:13] += 2.0 * gamma / p.inertia_diagonal
    return d


def _flipped_rotor_reaction(x: np.ndarray, u: np.ndarray, p: hx.Params) -> np.ndarray:
    """The model with +Σ s_i I_r ω̇_i in τ_z (the report's all-plus rotor-inertia sum is another error)."""
    d = hx.derivative(x, u, p)
    w_dot = d[13:19]
    d[12] += 2.0 * p.rotor_inertia * (w_dot @ p.spins) / p.inertia_zz
    return d


def test_angular_momentum_with_spinning_rotors() -> None:
    """docs/physics.md §5: ω_Γ = 600 rad/s, no aerodynamic torque: H conserved ~3e−14; flipped Γ sign ~1e−1.

    Zero drag and gravity; the three ccw rotors at 700 rad/s and the three cw at 500 rad/s sit on two
    equilateral triangles, so τ_x = τ_y = 0 and (b = 0) τ_z = 0, while ω_Γ = 3·(700 − 500) = 600 rad/s.
    The thrust only accelerates the centre of mass.
    """
    p = dataclasses.replace(FIREFLY_NO_LAG, drag_coefficient=0.0, gravity=0.0)
    u = np.array([700.0, 500.0, 700.0, 500.0, 700.0, 500.0])
    assert u @ p.spins == pytest.approx(600.0)
    x0 = hx.make_state(np.zeros(3), np.zeros(3), np.eye(3), np.array([0.3, 2.0, 0.4]), p)
    H0 = _total_angular_momentum(x0, u, p)
    errors = {}
    for label, f in (("right", hx.derivative), ("flipped", _flipped_gyro)):
        x = integrate(f, x0, u, p, 1e-3, 1000, hx.project)
        errors[label] = np.linalg.norm(_total_angular_momentum(x, u, p) - H0) / np.linalg.norm(H0)
    assert errors["right"] < 1e-12  # measured 2.8e−14
    assert errors["flipped"] > 1e-2  # measured 8.2e−2


def test_angular_momentum_with_motor_lag_and_accelerating_rotors() -> None:
    """With lag the rotors spin up and down; the I_r ω̇ reaction in τ_z keeps H = R(Iν + I_r ω_Γ e3) constant."""
    p = dataclasses.replace(FIREFLY, drag_coefficient=0.0, gravity=0.0)
    cmd = np.array([700.0, 300.0, 700.0, 300.0, 700.0, 300.0])
    x0 = hx.make_state(
        np.zeros(3), np.zeros(3), np.eye(3), np.array([0.3, 2.0, 0.4]), p, rotor_speeds=np.full(6, 500.0)
    )
    H0 = _total_angular_momentum(x0, hx.rotor_speeds(x0), p)
    errors = {}
    for label, f in (
        ("right", hx.derivative),
        ("flipped_gyro", _flipped_gyro),
        ("flipped_reaction", _flipped_rotor_reaction),
    ):
        x = integrate(f, x0, cmd, p, 1e-3, 500, hx.project)
        assert hx.rotor_speeds(x)[0] > 690.0  # the rotors really did spin up (5 time constants)
        errors[label] = np.linalg.norm(_total_angular_momentum(x, hx.rotor_speeds(x), p) - H0) / np.linalg.norm(H0)
    assert errors["right"] < 1e-12  # measured ~5e−14
    assert errors["flipped_gyro"] > 1e-2
    assert errors["flipped_reaction"] > 1e-2


@pytest.mark.parametrize(("dt", "tol_h", "tol_e"), [(1e-2, 5e-5, 3e-6), (1e-3, 5e-9, 1e-10)])
def test_torque_free_rigid_body(dt: float, tol_h: float, tol_e: float) -> None:
    """Quaternion body, |ν| ≈ 16 rad/s, 10 s: RK4's fourth order in the momentum and energy drift.

    Firefly inertia (I_zz = I_xx + I_yy since the triangle-inequality correction), ν0 = 8·(0.3, 2, 0.4)
    (|ν0| = 16.5), rotors stopped: measured ΔH 1.8e−5 / 1.8e−9 and ΔE 6.4e−7 / 1.1e−11 at 10 ms / 1 ms (maxima
    over the run); the ratio ≈ 1e4 for a 10× step is RK4's fourth order.
    """
    p = FIREFLY_NO_LAG
    u = np.zeros(6)
    x = hx.make_state(np.zeros(3), np.zeros(3), np.eye(3), 8.0 * np.array([0.3, 2.0, 0.4]), p)
    H0 = _total_angular_momentum(x, u, p)
    E0 = 0.5 * np.sum(p.inertia_diagonal * hx.body_rates(x) ** 2)
    chunk = int(round(0.1 / dt))
    dH = dE = 0.0
    for _ in range(100):
        x = integrate(hx.derivative, x, u, p, dt, chunk, hx.project)
        dH = max(dH, np.linalg.norm(_total_angular_momentum(x, u, p) - H0) / np.linalg.norm(H0))
        dE = max(dE, abs(0.5 * np.sum(p.inertia_diagonal * hx.body_rates(x) ** 2) - E0) / E0)
    assert dH < tol_h
    assert dE < tol_e
    assert dH > 1e-3 * tol_h  # the check has resolution: the error is not trivially zero


def test_project_renormalises_quaternion_only() -> None:
    rng = np.random.default_rng(3)
    x = _random_state(rng, FIREFLY, (5,))
    x[:, 6:10] *= rng.uniform(0.5, 2.0, (5, 1))
    y = hx.project(x)
    np.testing.assert_allclose(np.linalg.norm(y[:, 6:10], axis=-1), 1.0, atol=1e-15)
    np.testing.assert_array_equal(np.delete(y, np.s_[6:10], axis=1), np.delete(x, np.s_[6:10], axis=1))
    # One RK4 step leaves ‖q‖ off 1; project puts it back.
    z = integrate(hx.derivative, x, np.full((5, 6), 500.0), FIREFLY, 1e-2, 3, hx.project)
    np.testing.assert_allclose(np.linalg.norm(hx.quaternion(z), axis=-1), 1.0, atol=1e-15)


def test_free_fall_with_zero_rotor_speeds() -> None:
    """ω = 0: ξ̈ = −g e3 whatever the attitude; ν̇ = −I⁻¹ ν×Iν (no torque)."""
    rng = np.random.default_rng(4)
    for p in (REPORT, FIREFLY_NO_LAG):
        x = _random_state(rng, p, (4,))
        d = hx.derivative(x, np.zeros((4, 6)), p)
        np.testing.assert_array_equal(d[:, 3:6], np.broadcast_to([0.0, 0.0, -p.gravity], (4, 3)))
        np.testing.assert_allclose(d[:, 0:3], hx.velocity(x))
        nu = hx.body_rates(x)
        expected = -np.cross(nu, p.inertia_diagonal * nu) / p.inertia_diagonal
        np.testing.assert_allclose(d[:, 10:13], expected, rtol=1e-13, atol=1e-15)
    # An exact free-fall trajectory: z = z0 − g t²/2 (RK4 is exact on a quadratic).
    p = REPORT
    x = hx.make_state(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), p)
    x = integrate(hx.derivative, x, np.zeros(6), p, 1e-2, 100, hx.project)
    assert hx.position(x)[2] == pytest.approx(-0.5 * p.gravity, rel=1e-12)


def test_thrust_direction_and_magnitude() -> None:
    """m ξ̈ = −m g e3 + R(q)(0, 0, T): equal speeds at a tilt push along body z."""
    p = REPORT
    R = spatial.euler_zyx_to_rot(np.array([0.3, -0.2, 1.0]))
    x = hx.make_state(np.zeros(3), np.zeros(3), R, np.zeros(3), p)
    w = np.full(6, 600.0)
    T = 6 * p.thrust_coefficient * 600.0**2
    d = hx.derivative(x, w, p)
    np.testing.assert_allclose(d[3:6], R[:, 2] * T / p.mass - np.array([0.0, 0.0, p.gravity]), rtol=1e-13)
    np.testing.assert_allclose(d[10:13], 0.0, atol=1e-12)  # cos 90° ≈ 6e−17 in the mixer


def test_quaternion_kinematics_match_rotation_kinematics() -> None:
    """q̇ = E(q) ν is Ṙ = R S(ν) (body rates), the corrected kinematics of docs/physics.md §0.1."""
    rng = np.random.default_rng(5)
    x = _random_state(rng, REPORT)
    d = hx.derivative(x, np.full(6, 400.0), REPORT)
    q, qdot = hx.quaternion(x), d[6:10]
    eps = 1e-7
    R_dot = (spatial.quat_to_rot(q + eps * qdot) - spatial.quat_to_rot(q - eps * qdot)) / (2 * eps)
    np.testing.assert_allclose(R_dot, hx.rotation(x) @ spatial.hat(hx.body_rates(x)), atol=1e-7)


@pytest.mark.parametrize("name", sorted(ALL_VARIANTS))
def test_batch_equals_single(name: str) -> None:
    p = ALL_VARIANTS[name]
    rng = np.random.default_rng(6)
    x = _random_state(rng, p, (7,))
    u = rng.uniform(0.0, p.max_rotor_speed, (7, 6))
    batch = hx.derivative(x, u, p)
    single = np.stack([hx.derivative(x[i], u[i], p) for i in range(7)])
    np.testing.assert_array_equal(batch, single)
    # Leading dimensions broadcast: one input for a (2, 7) batch of states.
    x2 = np.stack([x, x])
    np.testing.assert_array_equal(hx.derivative(x2, u[0], p)[1, 3], hx.derivative(x[3], u[0], p))


def test_motor_lag_first_order_response() -> None:
    """ω̇ = (ω_cmd − ω)/τ_m: a step of the command gives ω(t) = ω_cmd + (ω0 − ω_cmd)·exp(−t/τ_m)."""
    p = FIREFLY
    w0 = np.full(6, 400.0)
    cmd = np.array([800.0, 100.0, 500.0, 400.0, 0.0, 838.0])
    x = hx.make_state(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), p, rotor_speeds=w0)
    dt = 1e-3
    for k in range(1, 101):
        x = integrate(hx.derivative, x, cmd, p, dt, 1, hx.project)
        if k in (10, 25, 50, 100):
            t = k * dt
            exact = cmd + (w0 - cmd) * np.exp(-t / p.motor_time_constant)
            # RK4 on ω̇ = −(ω − ω_cmd)/τ multiplies the deviation by R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 per step,
            # z = −h/τ = −0.04: exactly, up to rounding ...
            z = -dt / p.motor_time_constant
            rk4 = cmd + (w0 - cmd) * (1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) ** k
            np.testing.assert_allclose(hx.rotor_speeds(x), rk4, rtol=0, atol=1e-9)
            # ... and within k·|z|⁵/120 (RK4's local error) of the exact exponential response.
            bound = k * abs(z) ** 5 / 120 * np.abs(w0 - cmd)
            assert np.all(np.abs(hx.rotor_speeds(x) - exact) <= 1.1 * bound + 1e-9)
    # Once the motors have settled (ω = ω_cmd) the lag model is the lag-free model.
    x_settled = hx.make_state(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), p, rotor_speeds=cmd)
    d_lag = hx.derivative(x_settled, cmd, p)
    d_nolag = hx.derivative(x_settled[:13], cmd, FIREFLY_NO_LAG)
    np.testing.assert_array_equal(d_lag[:13], d_nolag)
    np.testing.assert_array_equal(d_lag[13:], 0.0)


def test_make_state_round_trip_and_accessors() -> None:
    rng = np.random.default_rng(7)
    R = spatial.euler_zyx_to_rot(rng.uniform(-1, 1, (3, 3)))
    p_, v_, w_ = rng.normal(size=(3, 3)), rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    for p in (REPORT, FIREFLY):
        x = hx.make_state(p_, v_, R, w_, p)
        assert x.shape == (3, hx.state_size(p))
        np.testing.assert_allclose(hx.rotation(x), R, atol=1e-14)
        np.testing.assert_array_equal(hx.position(x), p_)
        np.testing.assert_array_equal(hx.velocity(x), v_)
        np.testing.assert_array_equal(hx.body_rates(x), w_)
    # With lag the rotor speeds default to hover (motors spun up).
    x = hx.make_state(p_, v_, R, w_, FIREFLY)
    np.testing.assert_allclose(hx.rotor_speeds(x, FIREFLY), np.broadcast_to(hx.hover_rotor_speed(FIREFLY), (3, 6)))
    with pytest.raises(ValueError, match="motor lag"):
        hx.rotor_speeds(hx.hover_state(REPORT))


def test_rotor_speeds_from_wrench_inverts_allocation_and_clips() -> None:
    p = FIREFLY
    rng = np.random.default_rng(8)
    w = rng.uniform(300.0, 800.0, (10, 6))
    wrench = (w**2) @ hx.allocation_matrix(p).T
    # A rank-4 mixer: the wrench is met exactly (the six speeds themselves are not unique).
    w_back = hx.rotor_speeds_from_wrench(wrench[:, 0], wrench[:, 1:], p)
    np.testing.assert_allclose((w_back**2) @ hx.allocation_matrix(p).T, wrench, rtol=1e-10)
    np.testing.assert_array_equal(w_back[4], hx.rotor_speeds_from_wrench(wrench[4, 0], wrench[4, 1:], p))
    # Saturation: a huge thrust clips every rotor at ω_max; a negative one at 0.
    np.testing.assert_allclose(hx.rotor_speeds_from_wrench(1e4, np.zeros(3), p), p.max_rotor_speed)
    np.testing.assert_array_equal(hx.rotor_speeds_from_wrench(-1.0, np.zeros(3), p), 0.0)


def test_command_maps() -> None:
    for p in (REPORT, FIREFLY):
        low, high = hx.command_bounds(p)
        np.testing.assert_array_equal(low, np.zeros(6))
        np.testing.assert_array_equal(high, np.full(6, p.max_rotor_speed))
        c = np.random.default_rng(9).uniform(low, high, (4, 6))
        np.testing.assert_array_equal(hx.command_to_inputs(c, p), c)
        np.testing.assert_array_equal(hx.inputs_to_command(hx.command_to_inputs(c, p), p), c)
        assert np.all(hx.hover_inputs(p) < high)
    assert len(hx.INPUT_NAMES) == hx.INPUT_SIZE == 6


def test_presets_and_get_params() -> None:
    assert hx.get_params("report") is REPORT
    assert hx.get_params(FIREFLY) is FIREFLY
    with pytest.raises(ValueError, match="firefly"):
        hx.get_params("nope")
    assert REPORT.motor_time_constant == 0.0 and FIREFLY.motor_time_constant == 0.025
    assert FIREFLY.drag_coefficient == pytest.approx(0.016 * FIREFLY.thrust_coefficient)
    np.testing.assert_allclose(np.rad2deg(FIREFLY.rotor_angles), [30, 90, 150, 210, 270, 330])
    np.testing.assert_allclose(np.rad2deg(REPORT.rotor_angles), [0, 60, 120, 180, 240, 300])
    np.testing.assert_allclose(hx.rotor_positions(REPORT)[1], 0.225 * np.array([0.5, np.sqrt(3) / 2, 0.0]))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("mass", 0.0),
        ("mass", float("nan")),
        ("inertia_xx", -1.0),
        ("inertia_zz", 0.0),
        ("rotor_inertia", -1e-6),
        ("thrust_coefficient", 0.0),
        ("drag_coefficient", -1e-9),
        ("arm_length", 0.0),
        ("max_rotor_speed", -5.0),
        ("motor_time_constant", -0.01),
        ("gravity", -9.81),
        ("rotor_angles", (0.0, 1.0)),
        ("spin_directions", (1, 1, 1, -1, -1, 2)),
        ("spin_directions", (1, 1, 1, 1, 1, 1)),  # no yaw authority: rank 3
        ("rotor_angles", (0.0,) * 6),  # all rotors on one arm: no roll authority
        ("inertia_zz", 0.02),  # > I_xx + I_yy = 0.0176: violates the triangle inequality
        ("inertia_xx", 0.02),  # > I_yy + I_zz
        ("mass", "0.468"),  # a string is not parsed as a number
        ("mass", 0.468 + 1e-3j),  # a complex value is not silently made real
        ("rotor_angles", (0.0, 1.0, 2.0, 3.0, 4.0, "5")),
    ],
)
def test_invalid_params_raise_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(REPORT, **{field: value})


def test_firefly_inertia_obeys_the_triangle_inequality() -> None:
    # RotorS's I_zz = 0.0977 > I_xx + I_yy = 0.0806492 is no rigid body; the preset uses the flat-body limit.
    p = FIREFLY
    assert p.inertia_zz == pytest.approx(p.inertia_xx + p.inertia_yy, rel=1e-12)
    assert (p.inertia_xx, p.inertia_yy) == (0.0347563, 0.0458929)  # RotorS's roll and pitch moments, kept
    with pytest.raises(ValueError, match="inertia_zz.*triangle"):
        dataclasses.replace(p, inertia_zz=0.0977)
