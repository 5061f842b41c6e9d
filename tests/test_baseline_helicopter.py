"""Helicopter baseline (report §4.2): gains, closed-loop poles, the report's runs, the policy wrapper."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import helicopter as hb
from baselines.report import helicopter as rh
from rwvtol_gym.spatial import euler_zyx_to_rot, rot_to_euler_zyx
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import helicopter as heli

REPORT = heli.PRESETS["report"]
XCELL = heli.PRESETS["xcell60"]


def poles(A_cl: np.ndarray) -> np.ndarray:
    lam = np.linalg.eigvals(A_cl)
    return lam[np.lexsort((lam.imag, lam.real))]


def to_ned(gains: hb.HelicopterGains) -> dict[str, np.ndarray]:
    """Inverse of hb.gains_from_ned (signs are ±1, so the map is its own inverse)."""
    out = {}
    for ch in hb.CHANNELS:
        signs, s_u = heli.NED_CHANNEL_SIGNS[ch]
        out[ch] = s_u * gains[ch] * np.asarray(signs)
    return out


# ----- gains and poles -----
@pytest.mark.parametrize("name", ["report", "xcell60"])
def test_designed_gains_place_documented_poles(name):
    p = heli.PRESETS[name]
    for ch, A_cl in hb.closed_loop_matrices(p, hb.design_gains(p)).items():
        np.testing.assert_allclose(poles(A_cl).real, sorted(hb.DEFAULT_POLES[ch]), rtol=1e-9)
        np.testing.assert_allclose(poles(A_cl).imag, 0.0, atol=1e-9)


def test_xcell60_designed_gains_equal_physics_md_figures():
    """docs/physics.md §1 (NED): K1 = (−0.8318, 0.5135, 11.7532, 3.0942), K2 = (0.4404, −1.329, 6.2589, 1.7143),
    K3 = (−16.4, −15.04), K4 = J_zz·(2, 3) for Q = 9.56, hub 0.235 m above, drag at the hub."""
    K = to_ned(hb.design_gains(XCELL))
    np.testing.assert_allclose(K["longitudinal"], [-0.8318, 0.5135, 11.7532, 3.0942], atol=3e-4)
    np.testing.assert_allclose(K["lateral"], [0.4404, -1.329, 6.2589, 1.7143], atol=6e-4)
    np.testing.assert_allclose(K["altitude"], [-16.4, -15.04], atol=6e-3)
    np.testing.assert_allclose(K["yaw"], [2 * 0.28, 3 * 0.28], rtol=1e-12)


def test_report_gains_reproduce_physics_md_poles():
    cl = hb.closed_loop_matrices(REPORT, hb.report_gains())
    for ch in ("longitudinal", "lateral"):
        np.testing.assert_allclose(poles(cl[ch]).real, [-4.049, -2.764, -2.259, -0.931], atol=6e-4)
    np.testing.assert_allclose(poles(cl["altitude"]).real, [-0.4356, -0.0120], atol=6e-5)
    np.testing.assert_allclose(poles(cl["yaw"]).real, [-299.93, -0.0667], atol=6e-3)


def test_report_k1_k2_are_rounded_pole_placement():
    designed, printed = hb.design_gains(REPORT), hb.report_gains()
    for ch in ("longitudinal", "lateral"):
        np.testing.assert_allclose(designed[ch], printed[ch], atol=5e-5)  # printed to 4 decimals


def test_report_k3_stabilises_only_in_the_ned_reading():
    m, Q = REPORT.mass, REPORT.Q
    K3 = np.array(hb.REPORT_GAINS_NED["altitude"])
    # As printed: drag on z and +1/m input with z down, u = −K3 x: unstable, poles 0.15 ± 0.346j.
    A = np.array([[0.0, 1.0], [-Q / m, 0.0]])
    B = np.array([[0.0], [1.0 / m]])
    lam = poles(A - B @ K3[None, :])
    np.testing.assert_allclose(lam, [0.15 - 0.346j, 0.15 + 0.346j], atol=6e-4)
    # Read literally in z-up (drag on v_z, +1/m): unstable too.
    A_up, B_up = heli.linear_model(REPORT)["altitude"]
    assert np.max(poles(A_up - B_up @ K3[None, :]).real) > 0.0
    # Converted to z-up (K3' = −K3): the stable NED poles.
    np.testing.assert_allclose(hb.report_gains().altitude, [0.0236, 1.35], rtol=1e-15)


# ----- the report's linear closed loop -----
def test_linear_closed_loop_from_report_ic():
    """docs/physics.md §1: x, y, θ, φ < 3e−4 by 10 s; z(10 s) = 0.273, z(60 s) = 0.150 (NED sign).

    The altitude closed loop is the two-pole system with poles λ1, λ2, so from (z0, 0):
    z(t) = z0 (λ1 e^{λ2 t} − λ2 e^{λ1 t}) / (λ1 − λ2); the run must equal it to rounding, and the 3-figure
    values of docs/physics.md §1 to half a unit in the last figure.
    """
    t, lin = rh.simulate_linear(REPORT, hb.report_gains(), 60.0)  # 1 ms exact discretisation
    k10 = round(10.0 / 1e-3)
    for ch, i in (("longitudinal", 0), ("lateral", 0), ("longitudinal", 2), ("lateral", 2)):
        assert np.max(np.abs(lin[ch][k10:, i])) < 3e-4
    z_ned = -lin["altitude"][:, 0]
    assert abs(z_ned[k10] - 0.273) <= 5e-4
    assert abs(z_ned[-1] - 0.150) <= 5e-4
    l1, l2 = np.linalg.eigvals(hb.closed_loop_matrices(REPORT, hb.report_gains())["altitude"]).real
    z_exact = 0.3 * (l1 * np.exp(l2 * t) - l2 * np.exp(l1 * t)) / (l1 - l2)
    np.testing.assert_allclose(z_ned, z_exact, atol=1e-12)


# ----- the control law -----
def _random_states(rng: np.random.Generator, p: heli.Params, n: int) -> np.ndarray:
    R = euler_zyx_to_rot(rng.uniform(-0.3, 0.3, (n, 3)))
    return heli.make_state(rng.normal(0, 0.5, (n, 3)), rng.normal(0, 0.3, (n, 3)), R, rng.normal(0, 0.2, (n, 3)), p)


@pytest.mark.parametrize("name", ["report", "xcell60"])
def test_control_law_returns_trim_at_hover(name):
    p = heli.PRESETS[name]
    target = np.array([1.0, -2.0, 3.0])
    u = hb.control_law(heli.hover_state(p, target), Reference.setpoint(target), p, hb.default_gains(p))
    np.testing.assert_allclose(u, heli.hover_inputs(p), rtol=1e-12, atol=1e-15)


def test_control_law_is_the_report_law_on_the_report_preset():
    rng = np.random.default_rng(1)
    x = _random_states(rng, REPORT, 1)[0]
    x[6:15] = euler_zyx_to_rot(np.array([0.05, -0.1, 0.0])).ravel()  # ψ = 0: heading frame = world
    g = hb.report_gains()
    eta, p, v, w = rot_to_euler_zyx(heli.rotation(x)), heli.position(x), heli.velocity(x), heli.body_rates(x)
    wrench = heli.wrench_from_inputs(hb.control_law(x, Reference.setpoint(np.zeros(3)), REPORT, g), REPORT)
    expected = [
        REPORT.weight - g.altitude @ [p[2], v[2]],
        -g.lateral @ [p[1], v[1], eta[0], w[0]],
        -g.longitudinal @ [p[0], v[0], eta[1], w[1]],
        -g.yaw @ [eta[2], w[2]],
    ]
    np.testing.assert_allclose(wrench, expected, rtol=1e-12, atol=1e-15)


def test_control_law_batch_equals_single():
    rng = np.random.default_rng(9)
    X = _random_states(rng, XCELL, 5)
    ref = Reference.setpoint(rng.normal(size=(5, 3)), euler_zyx_to_rot(rng.uniform(-1, 1, (5, 3))))
    g = hb.design_gains(XCELL)
    batch = hb.control_law(X, ref, XCELL, g)
    for i in range(5):
        ref_i = Reference.setpoint(ref.position[i], ref.rotation[i])
        np.testing.assert_array_equal(batch[i], hb.control_law(X[i], ref_i, XCELL, g))


def test_control_law_is_yaw_invariant():
    """Rotating the whole problem about world z (state and setpoint) leaves the inputs unchanged."""
    rng = np.random.default_rng(12)
    x = _random_states(rng, XCELL, 1)[0]
    target = np.array([0.3, -0.2, 0.1])
    Rz = euler_zyx_to_rot(np.array([0.0, 0.0, 1.2]))
    x_rot = heli.make_state(Rz @ heli.position(x), Rz @ heli.velocity(x), Rz @ heli.rotation(x), heli.body_rates(x))
    g = hb.design_gains(XCELL)
    u = hb.control_law(x, Reference.setpoint(target), XCELL, g)
    u_rot = hb.control_law(x_rot, Reference.setpoint(Rz @ target, Rz), XCELL, g)
    np.testing.assert_allclose(u_rot, u, rtol=1e-10, atol=1e-12)


# ----- the report's runs (one nonlinear run shared by the checks below) -----
@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("heli_report")
    return out, rh.reproduce_report(out)


def test_reproduce_report_numbers_and_figures(reproduction):
    out, r = reproduction
    for name in ("fig4_6_position", "fig4_6_altitude_120s", "fig4_7_euler", "fig4_8_trajectory",
                 "fig4_9_orientation", "xcell60_position", "xcell60_euler", "xcell60_flapping"):  # fmt: skip
        assert (out / f"{name}.png").stat().st_size > 10_000
    for key in ("linear_abs_x_10s", "linear_abs_y_10s", "linear_abs_theta_10s", "linear_abs_phi_10s"):
        assert r[key] < 3e-4
    assert abs(r["linear_z_ned_10s"] - 0.273) <= 5e-4
    assert abs(r["linear_z_ned_60s"] - 0.150) <= 5e-4
    assert abs(r["linear_z_ned_120s"] - 0.073) <= 5e-4


def test_nonlinear_xcell60_converges_from_report_ic(reproduction):
    """A review (docs/physics.md §9): < 1e−4 by 10 s, peak flapping 0.113 rad (a model without reaction torque,
    tail side force or trim roll). Here: position 2.2e−4 m, attitude 1.7e−5 rad, peak flapping 0.112 rad."""
    _, r = reproduction
    assert r["xcell60_position_error_10s"] < 1e-3
    assert r["xcell60_attitude_error_10s"] < 1e-3
    assert abs(r["xcell60_peak_flapping"] - 0.113) < 0.005  # below the 0.2 rad limit: never saturates
    assert r["xcell60_peak_tail_thrust"] < XCELL.tail_thrust_max


def test_open_loop_diverges_from_a_pulse_and_keeps_so3(tmp_path):
    r = rh.open_loop(tmp_path)
    assert (tmp_path / "open_loop_trajectory.png").exists()
    assert r["orthonormality_error"] < 1e-14
    assert 0.1 < abs(r["final_theta"]) < 0.3  # unstable pitch-speed oscillation, still small at 2 s


# ----- the policy wrapper -----
class FakeHelicopterEnv:
    """The env interface the policy relies on: params, control_dt, decode_observation, command_to_action."""

    def __init__(self, params: heli.Params) -> None:
        self.params = params
        self.control_dt = 0.01
        self.unwrapped = self

    def decode_observation(self, obs: np.ndarray) -> dict:
        return {
            "position": obs[:, 0:3],
            "velocity": obs[:, 3:6],
            "rotation": obs[:, 6:15].reshape(-1, 3, 3),
            "body_rates": obs[:, 15:18],
            "reference": Reference.setpoint(obs[:, 18:21]),
        }

    def command_to_action(self, command: np.ndarray) -> np.ndarray:
        low, high = heli.command_bounds(self.params)
        return 2.0 * (command - low) / (high - low) - 1.0


def test_policy_decodes_observation_and_saturates():
    env = FakeHelicopterEnv(XCELL)
    policy = hb.HelicopterStateFeedback.from_env(env)
    rng = np.random.default_rng(4)
    X = _random_states(rng, XCELL, 3)
    X[2, 0:3] = [30.0, 0.0, 0.0]  # far away: the flapping command saturates
    ref = rng.normal(size=(3, 3))
    obs = np.concatenate([heli.position(X), heli.velocity(X), X[:, 6:15], heli.body_rates(X), ref], axis=1)
    action, state = policy.predict(obs)
    assert state is None and action.shape == (3, 4) and action.dtype == np.float32
    assert np.all(np.abs(action) <= 1.0) and np.any(np.abs(action[2]) == 1.0)
    u = hb.saturate(hb.control_law(X, Reference.setpoint(ref), XCELL, hb.design_gains(XCELL)), XCELL)
    np.testing.assert_allclose(action, env.command_to_action(u), rtol=1e-6, atol=1e-6)
    single, _ = policy.predict(obs[0])
    assert single.shape == (4,)
    np.testing.assert_allclose(single, action[0], rtol=1e-6, atol=1e-7)


def test_policy_uses_report_gains_on_report_preset():
    assert np.array_equal(hb.HelicopterStateFeedback(FakeHelicopterEnv(REPORT)).gains.altitude, [0.0236, 1.35])
    assert np.allclose(hb.HelicopterStateFeedback(FakeHelicopterEnv(XCELL)).gains.yaw, [0.56, 0.84])
