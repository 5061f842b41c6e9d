"""DFL tracking controller of the tilting quadrotor (report §4.3, docs/physics.md §3 Baseline)."""

import numpy as np
import pytest
from scipy.linalg import expm

from baselines import tiltquad as bt
from baselines.report import tiltquad as rt
from rwvtol_gym import spatial
from rwvtol_gym.integrators import rk4_step
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import tiltquad as tq

REALISTIC = tq.PRESETS["realistic"]
REPORT = tq.PRESETS["report"]


@pytest.fixture
def rng():
    return np.random.default_rng(3)


@pytest.fixture(scope="module")
def realistic_continuous():
    # The report task, stable gains, continuous closed loop (RK4 10 ms on (x, w)); ~5 s.
    p = REALISTIC
    return rt.simulate_continuous(p, rt.report_initial_state(p), rt.report_reference, bt.Gains(), 30.0, 0.01)


@pytest.fixture(scope="module")
def realistic_zoh():
    # As the env runs it: law every 10 ms, inputs held, w by forward Euler; one RK4 plant step per period.
    p = REALISTIC
    return rt.simulate_zoh(p, rt.report_initial_state(p), rt.report_reference, bt.Gains(), 30.0, 0.01, 1)


def random_state(rng, p):
    R = spatial.quat_to_rot(spatial.normalize_quat(rng.normal(size=4)))
    return tq.make_state(
        rng.normal(size=3), rng.normal(size=3), R, 0.5 * rng.normal(size=3), p, tilt_angles=rng.uniform(-0.5, 0.5, 4)
    )


@pytest.mark.parametrize("p", [REPORT, REALISTIC], ids=["report", "realistic"])
def test_A_b_match_finite_differences_of_the_model(p, rng):
    for _ in range(3):
        x = random_state(rng, p)
        w = tq.SPIN_DIRECTIONS * p.hover_w * (1.0 + 0.2 * rng.normal(size=4))
        w_dot = p.hover_w * rng.normal(size=4)
        w_alpha = rng.normal(size=4)
        A, b = bt.dfl_matrices(x, w, p)
        assert A.shape == (6, 8) and b.shape == (6,)
        x_dot = tq.derivative(x, np.r_[w, w_alpha], p)

        def outputs(eps, x=x, w=w, x_dot=x_dot, w_dot=w_dot):
            return np.concatenate(bt.model_accelerations(x + eps * x_dot, w + eps * w_dot, p))

        h = 1e-6
        fd = (outputs(h) - outputs(-h)) / (2 * h)
        got = A @ np.r_[w_dot, w_alpha] + b
        np.testing.assert_allclose(got, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_A_blocks_use_the_vehicle_allocation(rng):
    p = REALISTIC
    x = random_state(rng, p)
    w = tq.SPIN_DIRECTIONS * p.hover_w
    A, _ = bt.dfl_matrices(x, w, p)
    R, alpha = tq.rotation(x), tq.tilt_angles(x)
    np.testing.assert_allclose(A[:3, :4], R @ tq.force_matrix(alpha, p) / p.mass, rtol=1e-14)
    np.testing.assert_allclose(A[:3, 4:], R @ tq.force_matrix_derivative(alpha, p) @ np.diag(w) / p.mass, rtol=1e-13)
    np.testing.assert_allclose(A[3:, :4], np.linalg.inv(p.inertia) @ tq.torque_matrix(alpha, p), rtol=1e-13)
    np.testing.assert_allclose(
        A[3:, 4:], np.linalg.inv(p.inertia) @ tq.torque_matrix_derivative(alpha, p) @ np.diag(w), rtol=1e-13
    )


def test_position_error_follows_the_linear_error_dynamics_exactly():
    # With exact linearisation e = p_d − p obeys e⃛ + K1 ë + K2 ė + K3 e = 0. Report task: e(0) = ė(0) = 0,
    # ë(0) = p̈_d(0) − p̈(0) = (−1, 0, 0) − 0, so e_x = [1 0 0]·expm(M t)·(0, 0, −1) and e_y = e_z = 0.
    p = REPORT
    run = rt.simulate_continuous(p, rt.report_initial_state(p), rt.report_reference, bt.Gains(), 6.0, 0.01)
    k1, k2, k3 = bt.Gains().position
    M = np.array([[0, 1, 0], [0, 0, 1], [-k3, -k2, -k1]])
    step = expm(M * 0.01)
    z = np.array([0, 0, -1.0])
    e_x = []
    for _ in run.t:
        e_x.append(z[0])
        z = step @ z
    e_x = np.array(e_x)
    e = rt.report_reference(run.t).position - tq.position(run.states)
    assert np.abs(e_x).max() > 0.03  # a real transient (peak 0.036 m), not a trivially zero error
    # RK4 at 10 ms on the closed loop: measured deviations 1e−8 (the report preset's fast zero dynamics).
    np.testing.assert_allclose(e[:, 0], e_x, atol=5e-8)
    np.testing.assert_allclose(e[:, 1:], 0.0, atol=5e-8)


def test_tracking_converges_with_stable_gains(realistic_continuous):
    run = realistic_continuous
    last = run.t >= 20.0
    assert run.position_error[last].max() < 1e-3  # measured 3.5e−8 m
    assert run.attitude_error[last].max() < 1e-3  # measured 4.6e−6 rad
    # docs/physics.md §3 at 1 ms: 2.64e−11 m / 2.59e−8 rad at 30 s; measured at 10 ms: 1.7e−10 m / 2.6e−8 rad.
    assert run.position_error[-1] < 1e-9
    assert run.attitude_error[-1] < 1e-7
    assert not np.any(run.saturated)


def test_realistic_actuation_envelope(realistic_continuous):
    run = realistic_continuous
    alpha = tq.tilt_angles(run.states)
    speeds = np.sqrt(np.abs(run.w))
    # docs/physics.md §3, §9: |Δα| ≤ 0.55 rad (0.24 with the column-scaled pseudo-inverse), |α̇| ≤ 1.67 rad/s,
    # ω̄ ∈ [560, 650]. Measured: 0.244 rad, 1.53 rad/s, ω̄ ∈ [568.2, 652.4] rad/s.
    assert np.abs(alpha).max() == pytest.approx(0.24, abs=0.01)
    assert np.abs(run.tilt_rates).max() <= 1.67
    assert speeds.min() >= 560.0 and speeds.max() <= 655.0
    assert np.all(tq.SPIN_DIRECTIONS * run.w > 0)


def test_printed_report_gains_are_unstable():
    printed = bt.report_gains_as_printed()
    assert printed.attitude == (3.0, 3.0, 10.0) and printed.position == bt.Gains().position
    assert not printed.is_stable()
    poles = printed.poles()["attitude"]
    unstable = poles[poles.real > 0]
    # s³ + 3s² + 3s + 10: Routh 3·3 < 10, roots 0.040 ± 1.80j (docs/physics.md §0.6).
    np.testing.assert_allclose(np.sort_complex(unstable), [0.04004 - 1.80141j, 0.04004 + 1.80141j], atol=1e-4)
    stable = bt.Gains()
    assert stable.is_stable()
    assert np.all(stable.poles()["attitude"].real < 0)
    np.testing.assert_allclose(np.sort(stable.poles()["position"].real), [-3.3908, -3.3908, -0.7185], atol=1e-4)
    # In closed loop the attitude error grows: docs/physics.md §0.6: 0.1 → 0.27 rad in 30 s; measured 0.0998 → 0.2694.
    p = REALISTIC
    run = rt.simulate_continuous(p, rt.report_initial_state(p), rt.report_reference, printed, 30.0, 0.02)
    assert run.attitude_error[-1] == pytest.approx(0.27, abs=0.01)
    assert run.attitude_error[-1] > 2.5 * run.attitude_error[0]


def test_gains_from_poles_reproduce_the_report_gains():
    g = bt.Gains()
    designed = bt.gains_from_poles(g.poles()["position"], g.poles()["attitude"])
    np.testing.assert_allclose(designed.position, g.position, rtol=1e-12)
    np.testing.assert_allclose(designed.attitude, g.attitude, rtol=1e-12)
    with pytest.raises(ValueError, match="position_poles"):
        bt.gains_from_poles([-1, -2, 0.5], [-1, -2, -3])
    with pytest.raises(ValueError, match="conjugation"):
        bt.gains_from_poles([-1, -2, -3], [-1 + 1j, -1 + 2j, -3])


def test_zero_w_is_rank_deficient_and_raises_not_nan():
    p = REALISTIC
    x = tq.hover_state(p)
    ref = Reference.setpoint(np.zeros(3))
    A, b = bt.dfl_matrices(x, np.zeros(4), p)
    assert np.all(np.isfinite(A)) and np.linalg.matrix_rank(A) == 4
    with pytest.raises(ValueError, match="rank 4"):
        bt.control_law(x, np.zeros(4), ref, p)
    out = bt.control_law(x, np.zeros(4), ref, p, singular="lstsq")
    assert out.rank_deficient and np.all(np.isfinite(out.w_dot)) and np.all(np.isfinite(out.tilt_rates))
    # At hover w the matrix has full rank and the hover setpoint needs nothing.
    out = bt.control_law(x, tq.hover_inputs(p)[:4], ref, p)
    assert not out.rank_deficient and not out.saturated
    np.testing.assert_allclose(out.w_dot, 0.0, atol=1e-9 * p.hover_w)
    np.testing.assert_allclose(out.tilt_rates, 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="singular"):
        bt.control_law(x, tq.hover_inputs(p)[:4], ref, p, singular="nope")


def test_limits_are_respected_and_reported():
    p = REALISTIC
    dt = 0.01
    x = tq.make_state(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), p, tilt_angles=[p.tilt_limit - 1e-3, 0, 0, 0])
    far = Reference.setpoint(np.array([20.0, -20.0, -20.0]), spatial.rot_y(0.8))
    w = tq.SPIN_DIRECTIONS * (p.rotor_speed_min**2 + 1.0)  # just above the rotor floor
    out = bt.control_law(x, w, far, p, dt=dt)
    assert out.saturated
    alpha_next = tq.tilt_angles(x) + dt * out.tilt_rates
    assert np.all(np.abs(out.tilt_rates) <= p.tilt_rate_limit)
    assert np.all(np.abs(alpha_next) <= p.tilt_limit + 1e-12)
    sw_next = tq.SPIN_DIRECTIONS * (w + dt * out.w_dot)
    assert np.all(sw_next >= p.rotor_speed_min**2 - 1e-6) and np.all(sw_next <= p.rotor_speed_max**2 + 1e-6)
    unclipped = bt.control_law(x, w, far, p)  # continuous-time mode: rate clip and stops only
    assert np.abs(unclipped.tilt_rates).max() == pytest.approx(p.tilt_rate_limit)


def test_null_space_term_leaves_outputs_unchanged(rng):
    p = REALISTIC
    x = random_state(rng, p)
    w = tq.SPIN_DIRECTIONS * p.hover_w * (1.0 + 0.1 * rng.normal(size=4))
    # A reference near the state, so that no limit clips (clipping would break the linearisation).
    ref = Reference.setpoint(tq.position(x) + 0.1, tq.rotation(x) @ spatial.rot_x(0.05))
    base = bt.control_law(x, w, ref, p, bt.Gains())
    pulled = bt.control_law(x, w, ref, p, bt.Gains(null_space=2.0))
    assert not base.saturated and not pulled.saturated
    A, _ = bt.dfl_matrices(x, w, p)
    u0, u1 = np.r_[base.w_dot, base.tilt_rates], np.r_[pulled.w_dot, pulled.tilt_rates]
    np.testing.assert_allclose(A @ u1, A @ u0, rtol=1e-9, atol=1e-9 * np.abs(A @ u0).max())
    assert np.linalg.norm(u1[4:] - u0[4:]) > 1e-3
    # The added tilt motion points against α: it pulls the angles towards 0.
    assert (u1[4:] - u0[4:]) @ tq.tilt_angles(x) < 0


def test_control_law_batch_equals_single(rng):
    p = REALISTIC
    xs = np.stack([random_state(rng, p) for _ in range(4)])
    ws = tq.SPIN_DIRECTIONS * p.hover_w * (1.0 + 0.1 * rng.normal(size=(4, 4)))
    t = np.array([0.0, 0.5, 1.0, 7.0])
    out = bt.control_law(xs, ws, rt.report_reference(t), p, dt=0.01)
    for k in range(4):
        single = bt.control_law(xs[k], ws[k], rt.report_reference(t[k]), p, dt=0.01)
        np.testing.assert_allclose(out.w_dot[k], single.w_dot, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(out.tilt_rates[k], single.tilt_rates, rtol=1e-12, atol=1e-12)
        assert out.saturated[k] == single.saturated


def test_zoh_10ms_errors_against_physics(realistic_zoh):
    # The review's figures (docs/physics.md §9), realistic, t ∈ [20, 30] s, 10 ms: 3.8e−4 m / 2.9e−3 rad. They
    # come from the UNSCALED A⁺ with a midpoint (ramp-mean) hold: measured 3.76e−4 / 2.76e−3. The default column-scaled
    # law does better: 2.4e−4 / 1.8e−4.
    p = REALISTIC
    e_p, e_R = rt._window_max(realistic_zoh, 20.0, 30.0)
    assert e_p <= 3.8e-4 and e_R <= 2.9e-3
    assert e_p > 3.8e-4 / 4  # the hold really costs accuracy: O(dt), not the continuous loop's 1e−8
    unscaled = rt.simulate_zoh(
        p, rt.report_initial_state(p), rt.report_reference, bt.Gains(), 30.0, 0.01, 1, column_scaling=False
    )
    e_p_u, e_R_u = rt._window_max(unscaled, 20.0, 30.0)
    assert 3.8e-4 / 2 <= e_p_u <= 3.8e-4 * 2
    assert 2.9e-3 / 2 <= e_R_u <= 2.9e-3 * 2
    # And the unscaled law tilts about twice as far (quoted 0.55 vs 0.24 rad, docs/physics.md §9; measured 0.565).
    assert np.abs(tq.tilt_angles(unscaled.states)).max() == pytest.approx(0.55, abs=0.03)


class _FakeTiltQuadEnv:
    """The slice of the env interface a baseline uses; the observation here is (state, t) unencoded."""

    def __init__(self, params, control_dt):
        self.params = params
        self.control_dt = control_dt

    @property
    def unwrapped(self):
        return self

    def decode_observation(self, obs):
        x, t = obs[:, :22], obs[:, 22]
        return {
            "position": tq.position(x),
            "velocity": tq.velocity(x),
            "rotation": tq.rotation(x),
            "body_rates": tq.body_rates(x),
            "tilt_angles": tq.tilt_angles(x),
            "reference": rt.report_reference(t),
        }

    def command_to_action(self, command):
        low, high = tq.command_bounds(self.params)
        return 2.0 * (command - low) / (high - low) - 1.0


def test_policy_matches_the_zoh_simulation(realistic_zoh):
    p = REALISTIC
    env = _FakeTiltQuadEnv(p, 0.01)
    policy = bt.TiltQuadDFL.from_env(env)
    policy.reset_state(1)
    np.testing.assert_array_equal(policy._ctrl_state, tq.hover_inputs(p)[None, :4])
    x = rt.report_initial_state(p)
    for k in range(100):
        obs = env.decode_observation(np.r_[x, k * 0.01][None])
        u = tq.command_to_inputs(policy.control(obs), p)
        x = tq.project(rk4_step(tq.derivative, x, u[0], p, 0.01))
    np.testing.assert_allclose(x, realistic_zoh.states[100], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(policy._ctrl_state[0], realistic_zoh.w[100], rtol=1e-9)
    assert policy.saturation_count[0] == 0


def test_policy_predict_resets_per_episode():
    p = REALISTIC
    env = _FakeTiltQuadEnv(p, 0.01)
    policy = bt.TiltQuadDFL(env)
    x = rt.report_initial_state(p)
    obs = np.stack([np.r_[x, 0.0], np.r_[x, 0.0]])
    action, state = policy.predict(obs)
    assert state is None and action.shape == (2, 8) and action.dtype == np.float32
    assert np.all(np.abs(action) <= 1.0)
    policy.predict(obs)
    moved = policy._ctrl_state.copy()
    assert not np.allclose(moved, tq.hover_inputs(p)[:4])
    policy.predict(obs, episode_start=np.array([True, False]))
    # Row 0 restarted from hover (then took one step), row 1 kept integrating.
    fresh = bt.TiltQuadDFL(env)
    fresh.predict(obs)
    np.testing.assert_allclose(policy._ctrl_state[0], fresh._ctrl_state[0])
    assert not np.allclose(policy._ctrl_state[1], fresh._ctrl_state[1])
    single, _ = fresh.predict(obs[0])
    assert single.shape == (8,)


def test_hold_choice():
    w, w_dot = np.array([1.0, -1.0, 1.0, -1.0]), np.array([2.0, 0.0, -2.0, 4.0])
    np.testing.assert_allclose(bt.hold_w(w, w_dot, 0.1), [1.1, -1.0, 0.9, -0.8])
    np.testing.assert_allclose(bt.hold_w(w, w_dot, 0.1, "start"), w)
    with pytest.raises(ValueError, match="hold"):
        bt.hold_w(w, w_dot, 0.1, "end")


def test_report_reference_derivatives():
    t = np.linspace(0, 6, 7)
    h = 1e-5
    r, rp, rm = rt.report_reference(t), rt.report_reference(t + h), rt.report_reference(t - h)
    np.testing.assert_allclose(r.position, np.stack([np.cos(t), 0 * t, np.sin(t)], -1))
    for f, df in (("position", "velocity"), ("velocity", "acceleration"), ("acceleration", "jerk")):
        fd = (getattr(rp, f) - getattr(rm, f)) / (2 * h)
        np.testing.assert_allclose(getattr(r, df), fd, atol=1e-8)
    # R_d = Rx(+0.1) as the report's text says (its printed matrix is Rx(−0.1)).
    np.testing.assert_allclose(r.rotation[0], spatial.rot_x(0.1))
    assert r.rotation[0][2, 1] == pytest.approx(np.sin(0.1))


def test_open_loop_figures(tmp_path):
    ol = rt.open_loop(tmp_path, t_final=2.0)
    assert all((tmp_path / f).exists() for f in ol["figures"])
    np.testing.assert_allclose(ol["final_tilt"], [-0.2, 0.0, 0.2, 0.0], atol=1e-9)
    assert ol["final_position"][1] > 0.0  # pushed along +y by the opposite tilts


def test_report_reproduction_figures(tmp_path):
    out = rt.reproduce_report(tmp_path, dt=0.05, t_final=3.0, presets=("report",), extra_runs=False)
    assert set(out) == {"report"}
    assert len(out["report"]["figures"]) == 9
    assert len(list(tmp_path.glob("tiltquad_report_fig4_1*.png"))) == 9
    assert all(np.isfinite(v) for k, v in out["report"].items() if k != "figures")
    assert out["report"]["hover_rotor_speed"] == pytest.approx(np.sqrt(0.65 * 9.81 / 1.2))
