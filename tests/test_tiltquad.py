"""Tilting-propeller quadrotor model: allocation geometry, trims, invariants (docs/physics.md §3, §5)."""

import dataclasses

import numpy as np
import pytest

from rwvtol_gym import spatial
from rwvtol_gym.integrators import integrate
from rwvtol_gym.vehicles import tiltquad as tq

PRESET_NAMES = sorted(tq.PRESETS)


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def random_rotations(rng, n):
    return spatial.quat_to_rot(spatial.normalize_quat(rng.normal(size=(n, 4))))


def physics_matrices(alpha, p):
    """F, τ, D_F, D_τ typed in from docs/physics.md §3 (the report's τ with its two typos corrected)."""
    s, c = np.sin(alpha), np.cos(alpha)
    s1, s2, s3, s4 = s
    c1, c2, c3, c4 = c
    kf, km, L = p.thrust_coefficient, p.drag_coefficient, p.arm_length
    F = kf * np.array([[0, -s2, 0, s4], [-s1, 0, s3, 0], [c1, -c2, c3, -c4]])
    tau = np.array(
        [
            [0, -L * kf * c2 - km * s2, 0, L * kf * c4 + km * s4],
            [-L * kf * c1 + km * s1, 0, L * kf * c3 - km * s3, 0],
            [-L * kf * s1 - km * c1, L * kf * s2 - km * c2, -L * kf * s3 - km * c3, L * kf * s4 - km * c4],
        ]
    )
    DF = kf * np.array([[0, -c2, 0, c4], [-c1, 0, c3, 0], [-s1, s2, -s3, s4]])
    Dtau = np.array(
        [
            [0, L * kf * s2 - km * c2, 0, -L * kf * s4 + km * c4],
            [L * kf * s1 + km * c1, 0, -L * kf * s3 - km * c3, 0],
            [-L * kf * c1 + km * s1, L * kf * c2 + km * s2, -L * kf * c3 + km * s3, L * kf * c4 + km * s4],
        ]
    )
    return F, tau, DF, Dtau


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_allocation_matches_physics_literal_matrices(name, rng):
    p = tq.PRESETS[name]
    alpha = rng.uniform(-np.pi, np.pi, size=(25, 4))
    F, tau = tq.force_matrix(alpha, p), tq.torque_matrix(alpha, p)
    DF, Dtau = tq.force_matrix_derivative(alpha, p), tq.torque_matrix_derivative(alpha, p)
    assert F.shape == tau.shape == DF.shape == Dtau.shape == (25, 3, 4)
    for k in range(25):
        expected = physics_matrices(alpha[k], p)
        for got, want in zip((F[k], tau[k], DF[k], Dtau[k]), expected, strict=True):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-15 * max(1.0, np.abs(want).max()))


def test_report_typos_are_really_wrong():
    # The report's τ(α) lacks −k_m·c1 in entry (3, 1): at α = 0 its yaw drag torques would not cancel.
    p = tq.PRESETS["realistic"]
    tau = tq.torque_matrix(np.zeros(4), p)
    assert tau[2, 0] == pytest.approx(-p.drag_coefficient)
    w = tq.hover_inputs(p)[:4]
    report_row3 = tau[2].copy()
    report_row3[0] = 0.0  # "−L k_f s1" only
    assert abs(report_row3 @ w) == pytest.approx(p.drag_coefficient * p.hover_w)


def test_allocation_equals_per_propeller_sum(rng):
    p = tq.PRESETS["realistic"]
    alpha = rng.uniform(-1.0, 1.0, size=(10, 4))
    w = rng.normal(size=(10, 4)) * p.hover_w
    R_P = tq.propeller_rotations(alpha)
    O_P = tq.propeller_positions(p)
    np.testing.assert_allclose(O_P, [[p.arm_length, 0, 0], [0, p.arm_length, 0], [-p.arm_length, 0, 0],
                                     [0, -p.arm_length, 0]], atol=1e-15)  # fmt: skip
    for k in range(10):
        force = np.zeros(3)
        torque = np.zeros(3)
        for i in range(4):
            # R_Pi = Rz((i-1)π/2) Rx(α_i), built independently of the module.
            R_Pi = spatial.rot_z(i * np.pi / 2) @ spatial.rot_x(alpha[k, i])
            np.testing.assert_allclose(R_P[k, i], R_Pi, atol=1e-15)
            f_i = tq.SPIN_DIRECTIONS[i] * p.thrust_coefficient * w[k, i] * R_Pi[:, 2]
            force += f_i
            torque += np.cross(O_P[i], f_i) - p.drag_coefficient * w[k, i] * R_Pi[:, 2]
        np.testing.assert_allclose(tq.force_matrix(alpha[k], p) @ w[k], force, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(tq.torque_matrix(alpha[k], p) @ w[k], torque, rtol=1e-13, atol=1e-12)


def test_derivative_matrices_match_finite_differences(rng):
    p = tq.PRESETS["report"]
    alpha = rng.uniform(-1.5, 1.5, size=4)
    h = 1e-6
    for fn, dfn in ((tq.force_matrix, tq.force_matrix_derivative), (tq.torque_matrix, tq.torque_matrix_derivative)):
        D = dfn(alpha, p)
        for i in range(4):
            e = np.zeros(4)
            e[i] = h
            fd = (fn(alpha + e, p) - fn(alpha - e, p)) / (2 * h)
            # Column i depends on α_i only: the other columns have zero derivative.
            np.testing.assert_allclose(fd[:, i], D[:, i], atol=1e-9)
            np.testing.assert_allclose(np.delete(fd, i, axis=1), 0.0, atol=1e-12)


def test_tilt_by_pi_equals_reversed_spin(rng):
    p = tq.PRESETS["realistic"]
    alpha = rng.uniform(-1, 1, size=4)
    w = rng.normal(size=4) * p.hover_w
    for i in range(4):
        a2, w2 = alpha.copy(), w.copy()
        a2[i] += np.pi
        w2[i] = -w2[i]
        np.testing.assert_allclose(tq.force_matrix(a2, p) @ w2, tq.force_matrix(alpha, p) @ w, atol=1e-12)
        np.testing.assert_allclose(tq.torque_matrix(a2, p) @ w2, tq.torque_matrix(alpha, p) @ w, atol=1e-12)


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_hover_trim_exact(name):
    p = tq.PRESETS[name]
    u = tq.hover_inputs(p)
    np.testing.assert_allclose(u[:4], p.hover_w * np.array([1, -1, 1, -1]))
    assert p.hover_w == pytest.approx(p.mass * p.gravity / (4 * p.thrust_coefficient))
    F, tau = tq.force_matrix(np.zeros(4), p), tq.torque_matrix(np.zeros(4), p)
    np.testing.assert_allclose(F @ u[:4], [0, 0, p.mass * p.gravity], rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(tau @ u[:4], 0.0, atol=1e-15 * p.mass * p.gravity)
    x = tq.hover_state(p, position=(1.0, -2.0, 3.0))
    np.testing.assert_allclose(tq.derivative(x, u, p), 0.0, atol=1e-12)


def test_realistic_hover_speed():
    # docs/physics.md §4: hover ω̄ ≈ 604.6 rad/s; the command of hover is that speed on all four rotors.
    p = tq.PRESETS["realistic"]
    assert p.hover_rotor_speed == pytest.approx(604.6, abs=0.05)
    cmd = tq.inputs_to_command(tq.hover_inputs(p), p)
    np.testing.assert_allclose(cmd, np.r_[np.full(4, p.hover_rotor_speed), np.zeros(4)], rtol=1e-14)


def test_tilted_hover_rx01():
    p = tq.PRESETS["realistic"]
    R_d = spatial.rot_x(0.1)
    alpha, u = tq.tilted_hover_inputs(R_d, p)
    # docs/physics.md §3: α ≈ (−0.20, ·, +0.19, ·).
    assert alpha[0] == pytest.approx(-0.20, abs=0.005)
    assert alpha[2] == pytest.approx(0.19, abs=0.005)
    x = tq.make_state(np.zeros(3), np.zeros(3), R_d, np.zeros(3), p, tilt_angles=alpha)
    np.testing.assert_allclose(tq.derivative(x, u, p), 0.0, atol=1e-12)
    assert np.all(tq.SPIN_DIRECTIONS * u[:4] > 0)


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_tilted_hover_general_and_nearest(name):
    p = tq.PRESETS[name]
    R_d = spatial.euler_zyx_to_rot([0.05, -0.08, 1.0])
    alpha, u = tq.tilted_hover_inputs(R_d, p)
    x = tq.make_state(np.zeros(3), np.zeros(3), R_d, np.zeros(3), p, tilt_angles=alpha)
    d = tq.derivative(x, u, p)
    np.testing.assert_allclose(d[:6], 0.0, atol=1e-12)
    # ω̇ = I⁻¹τw: allow round-off amplified by the tiny inertia of the report preset.
    np.testing.assert_allclose(d[15:18], 0.0, atol=1e-15 * p.mass * p.gravity * p.arm_length / p.inertia_zz)
    # Level attitude (any yaw) gives back the level hover trim.
    a0, u0 = tq.tilted_hover_inputs(spatial.rot_z(0.7), p)
    np.testing.assert_allclose(a0, 0.0, atol=1e-12)
    np.testing.assert_allclose(u0, tq.hover_inputs(p), rtol=1e-12, atol=1e-12 * p.hover_w)


def test_tilted_hover_errors():
    p = tq.PRESETS["report"]
    with pytest.raises(ValueError, match="shape"):
        tq.tilted_hover_inputs(np.eye(2), p)
    # The report preset's huge drag ratio k_m/(L k_f) = 3.3 leaves no trim for a 0.5 rad roll.
    with pytest.raises(ValueError, match="no tilted-hover trim"):
        tq.tilted_hover_inputs(spatial.rot_x(0.5), p)


def test_open_loop_tilted_wrench_known_answer():
    # α = (−a, 0, a, 0) with hover w: body force k_f w_h (0, 2 sin a, 2 + 2 cos a), torque
    # (0, −2 k_m w_h sin a, 2 k_m w_h (1 − cos a)) (worked from docs/physics.md §3).
    p = tq.PRESETS["realistic"]
    a = 0.2
    x = tq.make_state(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), p, tilt_angles=[-a, 0, a, 0])
    d = tq.derivative(x, tq.hover_inputs(p), p)
    kw = p.thrust_coefficient * p.hover_w
    expected = [0, 2 * kw * np.sin(a) / p.mass, (2 + 2 * np.cos(a)) * kw / p.mass - p.gravity]
    np.testing.assert_allclose(d[3:6], expected, atol=1e-14)
    mw = p.drag_coefficient * p.hover_w
    np.testing.assert_allclose(
        d[15:18], [0, -2 * mw * np.sin(a) / p.inertia_yy, 2 * mw * (1 - np.cos(a)) / p.inertia_zz], atol=1e-13
    )


def test_free_fall_exact():
    p = tq.PRESETS["realistic"]
    x0 = tq.make_state([0, 0, 10.0], [1.0, 0, 2.0], np.eye(3), np.zeros(3), p)
    x = integrate(tq.derivative, x0, np.zeros(8), p, 0.01, 100, tq.project)
    t = 1.0
    # RK4 integrates a quadratic exactly.
    np.testing.assert_allclose(tq.position(x), [t, 0, 10 + 2 * t - 0.5 * p.gravity * t**2], atol=1e-12)
    np.testing.assert_allclose(tq.velocity(x), [1, 0, 2 - p.gravity * t], atol=1e-12)


def _torque_free_params():
    # docs/physics.md §5 body: I = diag(0.18, 0.34, 0.28), no gravity, rotors off (w = 0).
    return dataclasses.replace(tq.PRESETS["realistic"], inertia_xx=0.18, inertia_yy=0.34, inertia_zz=0.28, gravity=0.0)


def _invariants(states, p):
    R = tq.rotation(states)
    omega = tq.body_rates(states)
    I_omega = omega * np.array([p.inertia_xx, p.inertia_yy, p.inertia_zz])
    H = np.einsum("...ij,...j->...i", R, I_omega)
    E = 0.5 * np.sum(omega * I_omega, axis=-1)
    return H, E


def _wrong_kinematics(state, inputs, params):
    # The report's Ṙ = S(ω)R, wrong for body-frame ω.
    d = tq.derivative(state, inputs, params)
    R, omega = tq.rotation(state), tq.body_rates(state)
    d[..., 6:15] = (spatial.hat(omega) @ R).reshape(d.shape[:-1] + (9,))
    return d


def _max_drift(f, x0, p, dt, n, project=None):
    """Largest relative drift of H = R·Iω and E over n steps, and the final state."""
    H0, E0 = _invariants(x0, p)
    x, dH, dE = x0, 0.0, 0.0
    for _ in range(n):
        x = integrate(f, x, np.zeros(8), p, dt, 1, project)
        H, E = _invariants(x, p)
        dH = max(dH, np.linalg.norm(H - H0) / np.linalg.norm(H0))
        dE = max(dE, abs(E - E0) / E0)
    return dH, dE, x


def test_torque_free_body_conserves_inertial_momentum_and_energy():
    p = _torque_free_params()
    x0 = tq.make_state(np.zeros(3), np.zeros(3), np.eye(3), [0.3, 2.0, 0.4], p)
    # 10 ms for 20 s, no projection, to see RK4 alone. docs/physics.md §5 (a review quoted ΔH 2.7e−10, ΔE 2.7e−12);
    # measured 2.4e−10, 1.3e−12 (and at 1 ms 2.3e−14, 1.0e−14, ‖RᵀR − I‖ 2.7e−14).
    dH, dE, x = _max_drift(tq.derivative, x0, p, 0.01, 2000)
    assert dH < 1e-9
    assert dE < 1e-11
    R = tq.rotation(x)
    assert np.abs(R.T @ R - np.eye(3)).max() < 1e-8  # measured 2.2e−9
    # The report's Ṙ = S(ω)R breaks the conservation of R·Iω (docs/physics.md §0.1, §9: 114.5 % at 1 ms; measured here
    # a peak of 115 % at t = 2.9 s) while its energy is conserved as well as the right one's.
    dHw, dEw, _ = _max_drift(_wrong_kinematics, x0, p, 0.01, 2000, tq.project)
    assert dHw > 0.5
    assert dEw < 1e-11


def test_projection_gives_rotation(rng):
    p = tq.PRESETS["report"]
    R = random_rotations(rng, 20) + 1e-3 * rng.normal(size=(20, 3, 3))
    x = tq.make_state(rng.normal(size=(20, 3)), rng.normal(size=(20, 3)), R, rng.normal(size=(20, 3)), p,
                      tilt_angles=rng.normal(size=(20, 4)))  # fmt: skip
    y = tq.project(x)
    Ry = tq.rotation(y)
    np.testing.assert_allclose(Ry @ np.swapaxes(Ry, -1, -2), np.broadcast_to(np.eye(3), (20, 3, 3)), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(Ry), 1.0, atol=1e-14)
    assert np.abs(Ry - R).max() < 1e-2
    keep = np.r_[0:6, 15:22]
    np.testing.assert_array_equal(y[:, keep], x[:, keep])
    # A reflection-like perturbation still projects to det +1.
    bad = np.diag([1.0, 1.0, -1.0]) + 1e-3
    z = tq.project(tq.make_state(np.zeros(3), np.zeros(3), bad, np.zeros(3), p))
    assert np.linalg.det(tq.rotation(z)) == pytest.approx(1.0)


def test_state_layout_round_trip(rng):
    p = tq.PRESETS["realistic"]
    pos, vel, om, al = rng.normal(size=(4, 3))[0], rng.normal(size=3), rng.normal(size=3), rng.normal(size=4)
    R = random_rotations(rng, 1)[0]
    x = tq.make_state(pos, vel, R, om, p, tilt_angles=al)
    assert x.shape == (tq.STATE_SIZE,) == (22,)
    np.testing.assert_array_equal(x[6:15], R.reshape(9))  # row-major
    for got, want in ((tq.position(x), pos), (tq.velocity(x), vel), (tq.rotation(x), R), (tq.body_rates(x), om),
                      (tq.tilt_angles(x), al)):  # fmt: skip
        np.testing.assert_array_equal(got, want)
    assert len(tq.INPUT_NAMES) == tq.INPUT_SIZE == 8


def test_batch_equals_single(rng):
    p = tq.PRESETS["realistic"]
    n = 6
    x = tq.make_state(rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), random_rotations(rng, n),
                      rng.normal(size=(n, 3)), p, tilt_angles=rng.uniform(-1, 1, size=(n, 4)))  # fmt: skip
    u = np.concatenate([rng.normal(size=(n, 4)) * p.hover_w, rng.normal(size=(n, 4))], axis=1)
    d = tq.derivative(x, u, p)
    for k in range(n):
        np.testing.assert_array_equal(d[k], tq.derivative(x[k], u[k], p))
    # Broadcasting: one input for a batch of states.
    np.testing.assert_array_equal(tq.derivative(x, u[0], p)[3], tq.derivative(x[3], u[0], p))
    xs = x.reshape(2, 3, 22)
    np.testing.assert_array_equal(tq.derivative(xs, u.reshape(2, 3, 8), p).reshape(n, 22), d)
    c = rng.uniform(200, 900, size=(n, 8))
    np.testing.assert_array_equal(tq.command_to_inputs(c, p)[2], tq.command_to_inputs(c[2], p))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("mass", 0.0),
        ("inertia_xx", -1.0),
        ("inertia_zz", 1.0),  # breaks the triangle inequality
        ("arm_length", 0.0),
        ("thrust_coefficient", -1e-5),
        ("drag_coefficient", -1e-7),
        ("rotor_speed_min", 2000.0),
        ("rotor_speed_max", 500.0),  # above rotor_speed_min but below the 604.6 rad/s hover speed
        ("tilt_limit", 4.0),
        ("tilt_rate_limit", 0.0),
        ("gravity", float("nan")),
        ("mass", "2.62"),  # a string: np.isfinite used to raise a bare TypeError
        ("mass", 2.62 + 0.1j),
        ("tilt_limit", True),
    ],
)
def test_invalid_params_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(tq.PRESETS["realistic"], **{field: value})


def test_get_params():
    assert tq.get_params("report") is tq.PRESETS["report"]
    p = tq.PRESETS["realistic"]
    assert tq.get_params(p) is p
    with pytest.raises(ValueError, match="realistic"):
        tq.get_params("nope")


def test_command_maps():
    p = tq.PRESETS["realistic"]
    low, high = tq.command_bounds(p)
    np.testing.assert_allclose(low, [104.7] * 4 + [-6.0] * 4)
    np.testing.assert_allclose(high, [1047.0] * 4 + [6.0] * 4)
    cmd = np.array([500.0, 600.0, 700.0, 800.0, -1.0, 0.5, 2.0, -6.0])
    u = tq.command_to_inputs(cmd, p)
    # Each propeller spins its own way: w_i = σ_i ω̄_i².
    np.testing.assert_allclose(u[:4], [500.0**2, -(600.0**2), 700.0**2, -(800.0**2)])
    np.testing.assert_allclose(tq.inputs_to_command(u, p), cmd)
    # Out-of-range commands saturate.
    u2 = tq.command_to_inputs(np.array([5000.0, 0.0, 600, 600, 9.0, -9.0, 0, 0]), p)
    np.testing.assert_allclose(u2, [1047.0**2, -(104.7**2), 600.0**2, -(600.0**2), 6.0, -6.0, 0, 0])
    # A wrong-way spin maps to speed 0.
    assert tq.inputs_to_command(np.array([-4.0, 0, 0, 0, 0, 0, 0, 0]), p)[0] == 0.0


def test_tilt_limit_respected():
    p = tq.PRESETS["realistic"]
    dt = 1e-3
    x0 = tq.make_state(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), p, tilt_angles=[0.9, -0.9, 0, 0])
    u = np.r_[np.zeros(4), 6.0, -6.0, 6.0, 0.0]  # rotors off: only the tilt block matters
    x = x0
    history = []
    for _ in range(300):
        x = integrate(tq.derivative, x, u, p, dt, 1, tq.project)
        history.append(tq.tilt_angles(x).copy())
    history = np.array(history)
    lim = p.tilt_limit
    # Never more than one step's travel past the stop, and stuck there while pushed.
    assert np.all(np.abs(history) <= lim + dt * p.tilt_rate_limit + 1e-12)
    assert history[-1, 0] == pytest.approx(history[-100, 0]) and history[-1, 0] >= lim
    assert history[-1, 1] <= -lim and history[-1, 2] >= lim
    # A rate back towards the centre moves off the stop.
    x = integrate(tq.derivative, x, np.r_[np.zeros(4), -1.0, 1.0, 0, 0], p, dt, 100, tq.project)
    np.testing.assert_allclose(tq.tilt_angles(x)[:2], [history[-1, 0] - 0.1, history[-1, 1] + 0.1], atol=1e-12)
    np.testing.assert_array_equal(
        tq.effective_tilt_rates(np.array([lim, -lim, lim, 0.0]), np.array([1.0, -1.0, -1.0, 1.0]), p),
        [0.0, 0.0, -1.0, 1.0],
    )
