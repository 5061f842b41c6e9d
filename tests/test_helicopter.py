"""Helicopter model: trim, frame change vs the report's NED equations, linear model, invariants, API."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg

from baselines import helicopter as baseline
from rwvtol_gym.integrators import integrate
from rwvtol_gym.spatial import euler_zyx_rate_matrix, euler_zyx_to_rot, hat, rot_to_euler_zyx
from rwvtol_gym.vehicles import helicopter as heli

P = np.diag([1.0, -1.0, -1.0])
E3 = np.array([0.0, 0.0, 1.0])

# NED/FRD geometry of each case, written from the report's symbols (not from the module's properties):
# (params, r_M = (l_m, y_m, h_m), r_t = (l_t, y_t, h_t), ε_m).
NED_CASES = {
    "report": (heli.PRESETS["report"], (0.0, 0.0, 0.001), (-0.75, 0.0, 0.001), 0.01),
    "xcell60": (heli.PRESETS["xcell60"], (0.0, 0.0, -0.235), (-0.91, 0.0, -0.08), -0.235),
    "xcell60_offsets": (
        dataclasses.replace(
            heli.PRESETS["xcell60"], main_rotor_x=0.03, main_rotor_y=0.02, tail_rotor_y=-0.04, rotor_spin=1
        ),
        (0.03, -0.02, -0.235),
        (-0.91, 0.04, -0.08),
        -0.235,
    ),
}


def ned_rotor_torque(T: float, p: heli.Params) -> float:
    """Rotor torque from the coefficient form: C_Q = C_T^{3/2}/√2 + σ C_D0/8, Q = C_Q ρ A (ΩR)² R."""
    A = math.pi * p.rotor_radius**2
    tip = p.rotor_speed * p.rotor_radius
    C_T = abs(T) / (p.air_density * A * tip**2)
    C_Q = C_T**1.5 / math.sqrt(2.0) + p.blade_solidity * p.profile_drag_coefficient / 8.0
    return C_Q * p.air_density * A * tip**2 * p.rotor_radius


def ned_derivative(x: np.ndarray, u: np.ndarray, case: str) -> np.ndarray:
    """The report's §3.2 model in NED/FRD, per rotor, with Ṙ = R S(ω) (independent of the module)."""
    p, r_M, r_t, eps = NED_CASES[case]
    r_M, r_t = np.asarray(r_M), np.asarray(r_t)
    v, R, w = x[3:6], x[6:15].reshape(3, 3), x[15:18]
    T, a, b, T_t = u
    f_M = T * np.array([-a, b, -1.0])
    f_t = np.array([0.0, -T_t, 0.0])
    F = f_M + f_t + p.mass * p.g * R.T @ E3 - p.Q * v
    tau = np.cross(r_M, f_M) + np.cross(r_t, f_t) - eps * p.Q * hat(E3) @ v
    if p.reaction_torque:
        # A rotor spinning anticlockwise seen from above (spin +1) turns the fuselage clockwise: +z in NED.
        tau = tau + p.rotor_spin * ned_rotor_torque(T, p) * E3
    J = p.J
    return np.concatenate(
        [R @ v, -np.cross(w, v) + F / p.mass, (R @ hat(w)).ravel(), np.linalg.solve(J, tau - np.cross(w, J @ w))]
    )


def ned_to_zup(x: np.ndarray) -> np.ndarray:
    R = x[6:15].reshape(3, 3)
    return np.concatenate([P @ x[0:3], P @ x[3:6], (P @ R @ P).ravel(), P @ x[15:18]])


def random_ned_state(rng: np.random.Generator) -> np.ndarray:
    R = euler_zyx_to_rot(rng.uniform(-1.0, 1.0, 3))
    return np.concatenate([rng.normal(size=3), rng.normal(size=3), R.ravel(), rng.normal(size=3)])


def random_inputs(rng: np.random.Generator, p: heli.Params) -> np.ndarray:
    return np.array(
        [rng.uniform(0.2, 1.8) * p.weight, rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-5, 5)]
    )


# ----- trim -----
@pytest.mark.parametrize("name", ["report", "xcell60"])
def test_hover_trim_has_zero_derivative(name):
    p = heli.PRESETS[name]
    positions = np.array([[0.0, 0.0, 0.0], [1.0, -2.0, 3.0]])
    xdot = heli.derivative(heli.hover_state(p, positions), heli.hover_inputs(p), p)
    assert np.max(np.abs(xdot)) <= 1e-12


def test_trim_values():
    # Report: no reaction torque, hub above the CoM: T = m g, no flapping, no tail thrust, level.
    rp = heli.PRESETS["report"]
    np.testing.assert_array_equal(heli.hover_inputs(rp), [rp.weight, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(heli.hover_rotation(rp), np.eye(3))
    # X-Cell: momentum drag from momentum theory (docs/physics.md §4: Q ≈ 9.56 kg/s).
    xp = heli.PRESETS["xcell60"]
    assert abs(xp.Q - 9.56) <= 0.005
    T, a, b, T_t = heli.hover_inputs(xp)
    # The tail cancels the reaction torque exactly: x_t·T_t = −(reaction) with the clockwise rotor.
    assert -xp.tail_rotor_x * T_t == pytest.approx(ned_rotor_torque(T, xp), rel=1e-12)
    assert T_t > 0.0 and a == 0.0
    # The lateral flapping balances the tail's roll moment; the leftover side force is carried by a roll.
    assert b * T * xp.main_rotor_z == pytest.approx(xp.tail_rotor_z * T_t, rel=1e-12)
    phi, theta, psi = rot_to_euler_zyx(heli.hover_rotation(xp))
    assert phi == pytest.approx(math.atan2(T_t - b * T, T), rel=1e-12)
    assert theta == 0.0 and psi == 0.0
    assert math.hypot(T, T_t - b * T) == pytest.approx(xp.weight, rel=1e-14)


# ----- frames -----
def test_report_symbols_follow_ned_signs():
    xp = heli.PRESETS["xcell60"]
    assert (xp.l_m, xp.y_m, xp.h_m) == (0.0, -0.0, -0.235)
    assert (xp.l_t, xp.y_t, xp.h_t) == (-0.91, -0.0, -0.08)
    assert xp.epsilon_m == xp.h_m  # momentum drag at the hub: ε_m = h_m
    rp = heli.PRESETS["report"]
    assert rp.h_m == rp.h_t == 0.001 and rp.epsilon_m == 0.01 and rp.J.tolist() == (1e-3 * np.eye(3)).tolist()
    author_Q = 0.1 * math.sqrt(4.5 * 9.81)  # ke5·√(m g)
    np.testing.assert_equal(rp.Q, author_Q)


@pytest.mark.parametrize("case", sorted(NED_CASES))
def test_zup_model_equals_report_ned_model(case):
    p = NED_CASES[case][0]
    rng = np.random.default_rng(7)
    for _ in range(20):
        x_ned = random_ned_state(rng)
        u = random_inputs(rng, p)
        expected = ned_to_zup(ned_derivative(x_ned, u, case))  # derivatives map like the states
        got = heli.derivative(ned_to_zup(x_ned), u, p)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * np.max(np.abs(expected)))


def test_report_lumped_form_equals_per_rotor_form():
    """The report's F_B = −T e3 + Σ_R Γ + m g Rᵀe3, τ_B = Γ + T Σ_T (NED, h_m = h_t = h, y_m = 0)."""
    p = heli.PRESETS["report"]
    h, l_m, l_t = 0.001, 0.0, -0.75
    M = np.array([[-h, 0, h], [0, -h, 0], [l_m, 0, -l_t]])
    Sigma_R = -(1.0 / h) * hat(E3)
    Sigma_T = np.array([0.0, l_m, 0.0])
    rng = np.random.default_rng(3)
    for _ in range(10):
        x = random_ned_state(rng)
        T, a, b, T_t = random_inputs(rng, p)
        R = x[6:15].reshape(3, 3)
        Gamma = M @ np.array([b * T, a * T, T_t])
        F = -T * E3 + Sigma_R @ Gamma + p.mass * p.g * R.T @ E3
        tau = Gamma + T * Sigma_T
        force, torque = heli.body_wrench(
            ned_to_zup(x), np.array([T, a, b, T_t]), dataclasses.replace(p, momentum_drag=0.0)
        )
        np.testing.assert_allclose(force, P @ F, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(torque, P @ tau, rtol=1e-12, atol=1e-15)
        # The mixer in FLU is P·M (the report's M maps to FRD torques).
        np.testing.assert_allclose(heli.wrench_from_inputs(np.array([T, a, b, T_t]), p)[1:], P @ Gamma, atol=1e-15)


def test_euler_angles_change_sign_as_documented():
    rng = np.random.default_rng(5)
    for _ in range(10):
        eta = rng.uniform(-0.5, 0.5, 3)
        eta_zup = rot_to_euler_zyx(P @ euler_zyx_to_rot(eta) @ P)
        np.testing.assert_allclose(eta_zup, eta * np.array([1.0, -1.0, -1.0]), atol=1e-14)


# ----- linear model -----
def ned_linear_table(p: heli.Params) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """docs/physics.md §1 table (NED, z down), with the report's symbols h = h_m and ε_m."""
    m, g, Q, h, eps = p.mass, p.g, p.Q, p.h_m, p.epsilon_m
    Jx, Jy, Jz = p.inertia_xx, p.inertia_yy, p.inertia_zz
    return {
        "longitudinal": (
            np.array([[0, 1, 0, 0], [0, -Q / m, -g, 0], [0, 0, 0, 1], [0, -eps * Q / Jy, 0, 0]]),
            np.array([[0], [1 / (m * h)], [0], [1 / Jy]]),
        ),
        "lateral": (
            np.array([[0, 1, 0, 0], [0, -Q / m, g, 0], [0, 0, 0, 1], [0, eps * Q / Jx, 0, 0]]),
            np.array([[0], [-1 / (m * h)], [0], [1 / Jx]]),
        ),
        "altitude": (np.array([[0, 1], [0, -Q / m]]), np.array([[0], [-1 / m]])),
        "yaw": (np.array([[0, 1], [0, 0]]), np.array([[0], [1 / Jz]])),
    }


# Sign of each channel's states and input from the frame change: x, y, z → P; (φ, θ, ψ) → (φ, −θ, −ψ);
# ω and Γ → P; the thrust is a scalar.
EXPECTED_SIGNS = {
    "longitudinal": ((P[0, 0], P[0, 0], -1.0, P[1, 1]), P[1, 1]),
    "lateral": ((P[1, 1], P[1, 1], 1.0, P[0, 0]), P[0, 0]),
    "altitude": ((P[2, 2], P[2, 2]), 1.0),
    "yaw": ((-1.0, P[2, 2]), P[2, 2]),
}


@pytest.mark.parametrize("name", ["report", "xcell60"])
def test_linear_model_is_ned_table_under_frame_change(name):
    p = heli.PRESETS[name]
    zup, ned = heli.linear_model(p), ned_linear_table(p)
    assert heli.NED_CHANNEL_SIGNS == EXPECTED_SIGNS
    for ch, (signs, s_u) in EXPECTED_SIGNS.items():
        S = np.diag(signs)
        A, B = zup[ch]
        np.testing.assert_allclose(A, S @ ned[ch][0] @ S, rtol=1e-15)
        np.testing.assert_allclose(B, s_u * S @ ned[ch][1], rtol=1e-15)


def minimal_dynamics(delta: np.ndarray, mu: np.ndarray, p: heli.Params) -> np.ndarray:
    """(p, v_world, η, ω) and (δT, Γ) → their rates through the nonlinear model."""
    R = euler_zyx_to_rot(delta[6:9])
    x = heli.make_state(delta[0:3], delta[3:6], R, delta[9:12], p)
    u = heli.inputs_from_wrench(np.concatenate([[heli.hover_inputs(p)[0] + mu[0]], mu[1:]]), p)
    xd = heli.derivative(x, u, p)
    vb, w = heli.body_velocity(x), heli.body_rates(x)
    v_world_dot = R @ (xd[3:6] + np.cross(w, vb))
    eta_dot = euler_zyx_rate_matrix(delta[6:9]) @ w
    return np.concatenate([xd[0:3], v_world_dot, eta_dot, xd[15:18]])


CHANNEL_INDEX = {"longitudinal": (0, 3, 7, 10), "lateral": (1, 4, 6, 9), "altitude": (2, 5), "yaw": (8, 11)}
INPUT_INDEX = {"altitude": 0, "lateral": 1, "longitudinal": 2, "yaw": 3}


def test_linear_model_is_jacobian_at_hover_report_preset():
    """Exact for h_m = h_t, l_m = y_m = 0, reaction torque off (the report preset), drag −Qv and ε_m moment
    included: the whole 12×12 / 12×4 Jacobian is block diagonal and equals the four channels."""
    p = heli.PRESETS["report"]
    A_full, B_full = np.zeros((12, 12)), np.zeros((12, 4))
    for ch, (A, B) in heli.linear_model(p).items():
        idx = CHANNEL_INDEX[ch]
        A_full[np.ix_(idx, idx)] = A
        B_full[idx, INPUT_INDEX[ch]] = B[:, 0]
    eps = 1e-6
    zero12, zero4 = np.zeros(12), np.zeros(4)
    J_x = np.stack(
        [(minimal_dynamics(eps * e, zero4, p) - minimal_dynamics(-eps * e, zero4, p)) / (2 * eps) for e in np.eye(12)],
        axis=1,
    )
    J_u = np.stack(
        [(minimal_dynamics(zero12, eps * e, p) - minimal_dynamics(zero12, -eps * e, p)) / (2 * eps) for e in np.eye(4)],
        axis=1,
    )
    np.testing.assert_allclose(J_x, A_full, atol=1e-6)
    np.testing.assert_allclose(J_u, B_full, atol=1e-6 * np.max(np.abs(B_full)))


def test_linear_closed_loop_rk4_equals_expm():
    p = heli.PRESETS["report"]
    x0 = {"longitudinal": [0.1, 0.0, -0.2, 0.0], "lateral": [-0.2, 0.0, 0.0, 0.0], "altitude": [-0.3, 0.0]}
    for ch, A_cl in baseline.closed_loop_matrices(p, baseline.report_gains()).items():
        if ch == "yaw":
            continue
        x = integrate(lambda x, u, _p, A=A_cl: x @ A.T, np.array(x0[ch]), np.zeros(0), None, 1e-3, 1000)
        exact = scipy.linalg.expm(A_cl * 1.0) @ np.array(x0[ch])
        assert np.max(np.abs(x - exact)) <= 3e-12 * np.max(np.abs(exact))
    # Open loop with a constant input: expm of the augmented matrix [[A, B], [0, 0]], one 1 ms step.
    for A, B in heli.linear_model(p).values():
        n = A.shape[0]
        Z = np.zeros((n + 1, n + 1))
        Z[:n, :n], Z[:n, n:] = A, B
        x0c, u = np.linspace(0.1, 0.3, n), np.array([1e-3])
        x = integrate(lambda x, u, _p, A=A, B=B: x @ A.T + u @ B.T, x0c, u, None, 1e-3, 1)
        exact = (scipy.linalg.expm(Z * 1e-3) @ np.r_[x0c, u])[:n]
        assert np.max(np.abs(x - exact)) <= 1e-13 * np.max(np.abs(exact))


def test_stiff_yaw_channel_with_report_k4():
    """Yaw poles −0.0667 and −299.93: RK4 is exact to its stability function R(z) = Σ z^k/k!, k ≤ 4, and
    is unstable beyond |λ| h = 2.785 (h ≈ 9.3 ms)."""
    A_cl = baseline.closed_loop_matrices(heli.PRESETS["report"], baseline.report_gains())["yaw"]
    lam, V = np.linalg.eig(A_cl)
    x0 = np.array([-0.2, 0.0])
    for h in (1e-3, 9e-3, 9.6e-3):
        z = lam * h
        stab = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
        predicted = (V @ np.diag(stab**200) @ np.linalg.solve(V, x0)).real
        x = integrate(lambda x, u, _p: x @ A_cl.T, x0, np.zeros(0), None, h, 200)
        np.testing.assert_allclose(x, predicted, rtol=1e-9, atol=1e-15)
    fast = np.min(lam.real)
    assert 2.785 / abs(fast) == pytest.approx(9.29e-3, abs=0.01e-3)
    x_unstable = integrate(lambda x, u, _p: x @ A_cl.T, x0, np.zeros(0), None, 10e-3, 200)
    assert np.max(np.abs(x_unstable)) > 1e3


# ----- rigid body invariants -----
def _free_params() -> heli.Params:
    return dataclasses.replace(heli.PRESETS["xcell60"], g=0.0, momentum_drag=0.0, reaction_torque=False)


def test_torque_free_body_conserves_momentum_and_energy_and_wrong_kinematics_does_not():
    """docs/physics.md §5: I = diag(0.18, 0.34, 0.28), ω0 = (0.3, 2, 0.4), RK4 1 ms, 20 s, no projection.

    Row 0 integrates the model (Ṙ = R S(ω)); row 1 the report's printed Ṙ = S(ω) R. Energy cannot tell
    them apart (ω evolves the same); the inertial angular momentum R J ω can.
    """
    p = _free_params()
    w0 = np.array([0.3, 2.0, 0.4])
    x0 = heli.make_state(np.zeros(3), np.zeros(3), np.eye(3), w0, p)
    x0 = np.stack([x0, x0])
    u = np.zeros(4)

    def f(x, u, params):
        xd = heli.derivative(x, u, params)
        R, w = heli.rotation(x[1]), heli.body_rates(x[1])
        xd[1, 6:15] = (hat(w) @ R).ravel()  # the report's wrong kinematics
        return xd

    J = p.J
    H0 = J @ w0
    E0 = 0.5 * w0 @ J @ w0
    x = x0
    dH_max, dE_max, ortho_max = np.zeros(2), np.zeros(2), np.zeros(2)
    for _ in range(200):  # 20 s, sampled every 0.1 s
        x = integrate(f, x, u, p, 1e-3, 100)
        R, w = heli.rotation(x), heli.body_rates(x)
        H = np.einsum("nij,jk,nk->ni", R, J, w)
        E = 0.5 * np.einsum("ni,ij,nj->n", w, J, w)
        dH_max = np.maximum(dH_max, np.linalg.norm(H - H0, axis=-1) / np.linalg.norm(H0))
        dE_max = np.maximum(dE_max, np.abs(E - E0) / E0)
        ortho = np.linalg.norm(np.swapaxes(R, -1, -2) @ R - np.eye(3), axis=(-2, -1))
        ortho_max = np.maximum(ortho_max, ortho)
    dH, dE = dH_max, dE_max
    assert dH[0] <= 1e-12 and dE[0] <= 1e-12 and ortho_max[0] <= 1e-12
    assert dE[1] <= 1e-12  # energy does not see the bug
    assert dH[1] > 1.0  # angular momentum does (docs/physics.md §0.1: 114.5 %)


def test_rk4_is_fourth_order_and_euler_first_order():
    p = heli.PRESETS["xcell60"]
    x0 = heli.make_state([0.1, -0.2, 0.3], [1.0, -0.5, 0.3], euler_zyx_to_rot([0.2, -0.3, 0.5]), [0.5, -0.8, 0.6], p)
    u = heli.hover_inputs(p) + np.array([5.0, 0.02, -0.03, 1.0])
    t = 0.4
    reference = integrate(heli.derivative, x0, u, p, t / 640, 640)

    def error(method, n):
        return np.max(np.abs(integrate(heli.derivative, x0, u, p, t / n, n, method=method) - reference))

    rk4_ratio = error("rk4", 20) / error("rk4", 40)
    euler_ratio = error("euler", 80) / error("euler", 160)
    assert math.log2(rk4_ratio) == pytest.approx(4.0, abs=0.25)
    assert math.log2(euler_ratio) == pytest.approx(1.0, abs=0.1)


# ----- API -----
def test_batch_equals_single_calls():
    p = NED_CASES["xcell60_offsets"][0]
    rng = np.random.default_rng(11)
    X = np.stack([ned_to_zup(random_ned_state(rng)) for _ in range(6)]).reshape(2, 3, 18)
    U = np.stack([random_inputs(rng, p) for _ in range(6)]).reshape(2, 3, 4)
    batch = heli.derivative(X, U, p)
    single = np.array([[heli.derivative(X[i, j], U[i, j], p) for j in range(3)] for i in range(2)])
    np.testing.assert_array_equal(batch, single)
    # One input broadcast over a batch of states.
    np.testing.assert_array_equal(heli.derivative(X, U[0, 0], p)[1, 2], heli.derivative(X[1, 2], U[0, 0], p))
    np.testing.assert_array_equal(heli.wrench_from_inputs(U, p)[1, 2], heli.wrench_from_inputs(U[1, 2], p))
    np.testing.assert_array_equal(heli.project(X)[0, 1], heli.project(X[0, 1]))
    np.testing.assert_allclose(heli.velocity(X)[1, 0], heli.rotation(X[1, 0]) @ heli.body_velocity(X[1, 0]))


def test_make_state_takes_world_velocity_and_project_restores_so3():
    p = heli.PRESETS["xcell60"]
    R = euler_zyx_to_rot([0.3, -0.2, 1.0])
    x = heli.make_state([1.0, 2.0, 3.0], [0.5, -1.0, 2.0], R, [0.1, 0.2, 0.3], p)
    assert x.shape == (heli.STATE_SIZE,)
    np.testing.assert_allclose(heli.velocity(x), [0.5, -1.0, 2.0], atol=1e-15)
    np.testing.assert_allclose(heli.body_velocity(x), R.T @ [0.5, -1.0, 2.0], atol=1e-15)
    x_bad = x.copy()
    x_bad[6:15] += 1e-3 * np.arange(9)
    Rp = heli.rotation(heli.project(x_bad))
    np.testing.assert_allclose(Rp.T @ Rp, np.eye(3), atol=1e-14)
    assert np.linalg.det(Rp) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_array_equal(heli.project(x_bad)[15:18], x[15:18])


@pytest.mark.parametrize(
    "field, value",
    [
        ("mass", 0.0),
        ("mass", float("nan")),
        ("inertia_xx", -1.0),
        ("inertia_zz", 1.0),  # violates the triangle inequality
        ("momentum_drag", -0.1),
        ("rotor_spin", 0),
        ("rotor_speed", 0.0),
        ("rotor_radius", -1.0),
        ("blade_solidity", 1.5),
        ("profile_drag_coefficient", -0.01),
        ("air_density", 0.0),
        ("tail_thrust_max", 0.0),
        ("flapping_max", 0.0),
        ("g", -9.81),
        ("reaction_torque", "yes"),
        ("main_rotor_z", float("inf")),
        ("mass", True),  # a bool is not a mass
        ("mass", 8.2 + 0j),
    ],
)
def test_invalid_params_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(heli.PRESETS["xcell60"], **{field: value})


def test_get_params():
    assert heli.get_params("report") is heli.PRESETS["report"]
    p = heli.PRESETS["xcell60"]
    assert heli.get_params(p) is p
    with pytest.raises(ValueError, match="report.*xcell60"):
        heli.get_params("apache")


def test_mixer_round_trip_and_singular_cases():
    rng = np.random.default_rng(2)
    for name in ("report", "xcell60"):
        p = heli.PRESETS[name]
        U = np.stack([random_inputs(rng, p) for _ in range(8)])
        np.testing.assert_allclose(heli.inputs_from_wrench(heli.wrench_from_inputs(U, p), p), U, rtol=1e-10, atol=1e-13)
    # det M = h²(l_m − l_t) for h_m = h_t = h (docs/physics.md §1; P has det +1).
    rp = heli.PRESETS["report"]
    assert np.linalg.det(heli.mixer_matrix(rp)) == pytest.approx(0.001**2 * (0.0 + 0.75), rel=1e-12)
    w = np.array([rp.weight, 1e-3, -1e-3, 1e-4])
    with pytest.raises(ValueError, match="singular"):
        heli.inputs_from_wrench(w, dataclasses.replace(rp, main_rotor_z=0.0))
    with pytest.raises(ValueError, match="singular"):
        heli.inputs_from_wrench(w, dataclasses.replace(rp, main_rotor_x=-0.75))  # l_m = l_t
    for T in (0.0, -1.0):
        with pytest.raises(ValueError, match="T must be > 0"):
            heli.inputs_from_wrench(np.array([T, 0.0, 0.0, 0.0]), rp)


def test_mixer_torque_is_the_controlled_part_of_the_body_moment():
    """Γ = M (bT, aT, T_t) plus T·Σ_T and y_m·aT (and reaction, drag) is the full moment τ_B at v = 0."""
    p = NED_CASES["xcell60_offsets"][0]
    rng = np.random.default_rng(4)
    x = heli.hover_state(p)
    for _ in range(5):
        u = random_inputs(rng, p)
        T, a = u[0], u[1]
        Gamma = heli.wrench_from_inputs(u, p)[1:]
        thrust_offset = np.cross(p.r_main, [0.0, 0.0, T])  # T·Σ_T in FLU
        dropped = np.array([0.0, 0.0, -p.y_m * a * T])  # the report's dropped y_m·aT, in FLU (z flips)
        reaction = np.array([0.0, 0.0, heli.reaction_yaw_torque(T, p)])
        _, torque = heli.body_wrench(x, u, p)
        np.testing.assert_allclose(torque, Gamma + thrust_offset + dropped + reaction, atol=1e-12)


def test_command_bounds_and_identity_maps():
    for name in ("report", "xcell60"):
        p = heli.PRESETS[name]
        low, high = heli.command_bounds(p)
        np.testing.assert_array_equal(low, [0.0, -0.2, -0.2, -p.tail_thrust_max])
        np.testing.assert_array_equal(high, [2 * p.weight, 0.2, 0.2, p.tail_thrust_max])
        u0 = heli.hover_inputs(p)
        assert np.all(u0 > low) and np.all(u0 < high)
        U = np.random.default_rng(0).uniform(low, high, (5, 4))
        np.testing.assert_array_equal(heli.command_to_inputs(U, p), U)
        np.testing.assert_array_equal(heli.inputs_to_command(heli.command_to_inputs(U, p), p), U)
    assert heli.INPUT_SIZE == len(heli.INPUT_NAMES) == 4 and heli.STATE_SIZE == 18
