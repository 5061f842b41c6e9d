"""Disturbances and model mismatch (rwvtol_gym.disturbances): off means nominal, seeds reproduce, models hold."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import rwvtol_gym  # noqa: F401  (registers the envs)
from rwvtol_gym.disturbances import (
    CONDITIONS,
    DEFAULT_DRAG_AREA,
    Disturbances,
    DrydenFilter,
    dryden_low_altitude,
    randomise_params,
)
from rwvtol_gym.vehicles import helicopter, hexacopter, tiltquad

HOVER = ("rwvtol/Hexacopter-Hover-v1", "rwvtol/TiltQuad-Hover-v0", "rwvtol/Helicopter-Hover-v0")


def _rollout(env, seed, steps=60, action_seed=0):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    out_obs, out_rew, winds = [obs], [], []
    for _ in range(steps):
        a = 0.1 * rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        out_obs.append(obs)
        out_rew.append(r)
        winds.append(info.get("wind"))
        if term or trunc:
            break
    return np.array(out_obs), np.array(out_rew), winds


@pytest.mark.parametrize("env_id", HOVER)
def test_zero_intensity_reproduces_the_nominal_env_bit_for_bit(env_id):
    nominal = _rollout(gym.make(env_id), seed=5)
    zero = dict.fromkeys(["mass_range", "inertia_range", "noise_position", "actuator_time_constant"], 0.0)
    for dist in (Disturbances(), zero, "nominal", Disturbances(impulse_rate=5.0)):
        # The last one runs the external-wrench path with zero-magnitude impulses: x + 0 is exact.
        got = _rollout(gym.make(env_id, disturbances=dist), seed=5)
        np.testing.assert_array_equal(got[0], nominal[0])
        np.testing.assert_array_equal(got[1], nominal[1])


@pytest.mark.parametrize("condition", [c for c in CONDITIONS if c != "nominal"])
def test_every_condition_changes_the_episode(condition):
    nominal = _rollout(gym.make("rwvtol/Hexacopter-Hover-v1"), seed=5)
    got = _rollout(gym.make("rwvtol/Hexacopter-Hover-v1", disturbances=condition), seed=5)
    n = min(len(got[0]), len(nominal[0]))
    assert np.max(np.abs(got[0][1:n] - nominal[0][1:n])) > 1e-4


def test_same_seed_same_wind_and_parameters_other_seed_differs():
    dist = dataclasses.replace(CONDITIONS["gusts"], mass_range=0.2, inertia_range=0.2)
    env = gym.make("rwvtol/Hexacopter-Hover-v1", disturbances=dist)
    a, b, c = (_rollout(env, seed=s)[2] for s in (3, 3, 4))
    np.testing.assert_array_equal(np.array(a), np.array(b))
    assert np.max(np.abs(np.array(a) - np.array(c))) > 0.1
    params = []
    for s in (3, 3, 4):
        _, info = env.reset(seed=s)
        params.append(info["true_params"])
    assert params[0] == params[1] and params[0] != params[2]
    assert env.unwrapped.params == hexacopter.PRESETS["firefly"]  # the controller's view stays nominal


def test_wind_heading_is_random_with_the_configured_speed():
    env = gym.make("rwvtol/TiltQuad-Hover-v0", disturbances="wind")
    winds = np.array([env.reset(seed=s)[1]["wind"] for s in range(50)])
    np.testing.assert_allclose(np.linalg.norm(winds, axis=1), 3.0, rtol=1e-12)
    assert np.all(winds[:, 2] == 0.0)
    assert np.ptp(np.arctan2(winds[:, 1], winds[:, 0])) > 5.0  # headings spread over the circle


def test_dryden_low_altitude_numbers():
    # MIL-HDBK-1797 at h = 10 m (32.8 ft), W20 = 15 kt: σ_w = 0.1 W20, σ_u = σ_w/(0.177 + 0.000823 h)^0.4.
    (su, sv, sw), (Lu, Lv, Lw) = dryden_low_altitude(10.0, 15 * 0.514444)
    assert sw == pytest.approx(0.7717, rel=1e-3)
    assert su == sv == pytest.approx(0.7717 / 0.20400**0.4, rel=1e-3)  # ≈ 1.457 m/s
    assert Lu == Lv == pytest.approx(10.0 / 0.20400**1.2, rel=1e-3)  # ≈ 67.3 m
    assert Lw == 10.0
    with pytest.raises(ValueError, match="altitude"):
        dryden_low_altitude(400.0, 5.0)


def test_dryden_gust_variance_and_correlation_match_the_specification():
    """Stationary variance σ² and autocorrelations ρ_u = e^{−Vτ/L}, ρ_v = (1 − Vτ/2L) e^{−Vτ/L}."""
    sigma, L, V, dt = (1.5, 1.2, 0.8), (60.0, 40.0, 10.0), 5.0, 0.01
    f = DrydenFilter(sigma, L, V, dt)
    np.testing.assert_allclose(np.diag(f.C @ f.stationary_cov @ f.C.T), np.square(sigma), rtol=1e-10)
    # The discretised process has exactly the continuous autocorrelation at every lag k·dt: C Φᵏ P Cᵀ.
    for k in (50, 200, 800):
        tau = k * dt
        rho = np.diag(f.C @ np.linalg.matrix_power(f.transition, k) @ f.stationary_cov @ f.C.T) / np.square(sigma)
        T = np.array(L) / V
        expected = [np.exp(-tau / T[0]), *((1 - tau / (2 * T[1:])) * np.exp(-tau / T[1:]))]
        np.testing.assert_allclose(rho, expected, rtol=1e-9, atol=1e-12)
    # An ensemble of M independent gust processes from the stationary distribution, stepped with the exact
    # discretisation (the same matrices DrydenFilter.step uses).
    M = 20000
    rng = np.random.default_rng(0)
    x = rng.standard_normal((M, 5)) @ f.stationary_chol.T
    y0 = f.output(x)
    lags = {int(round(Li / V / dt)): i for i, Li in enumerate(L)}  # τ = L/V per axis
    corr = {}
    for k in range(1, max(lags) + 1):
        x = x @ f.transition.T + rng.standard_normal((M, 5)) @ f.noise_chol.T
        if k in lags:
            i = lags[k]
            y = f.output(x)
            corr[i] = np.mean(y0[:, i] * y[:, i]) / sigma[i] ** 2
    var = np.var(f.output(x), axis=0)
    # Sampling error of a variance from M Gaussian samples: σ²·√(2/M) ≈ 1 %; 4 standard errors.
    np.testing.assert_allclose(var, np.square(sigma), rtol=4 * np.sqrt(2 / M))
    # At τ = L/V: ρ_u = e^{−1} = 0.368, ρ_v = ρ_w = ½ e^{−1} = 0.184; standard error ≈ 1/√M = 0.007.
    assert corr[0] == pytest.approx(np.exp(-1.0), abs=0.03)
    assert corr[1] == pytest.approx(0.5 * np.exp(-1.0), abs=0.03)
    assert corr[2] == pytest.approx(0.5 * np.exp(-1.0), abs=0.03)


@pytest.mark.parametrize(
    "module,preset",
    [(hexacopter, "firefly"), (hexacopter, "report"), (tiltquad, "realistic"), (helicopter, "xcell60"),
     (helicopter, "report")],
)  # fmt: skip
def test_randomised_parameters_stay_in_range_and_physical(module, preset):
    nominal = module.PRESETS[preset]
    options = CONDITIONS["mismatch"]
    rng = np.random.default_rng(1)
    I0 = np.array([nominal.inertia_xx, nominal.inertia_yy, nominal.inertia_zz])
    triangle = I0[0] + I0[1] >= I0[2] and I0[1] + I0[2] >= I0[0] and I0[0] + I0[2] >= I0[1]
    ratios = []
    for _ in range(200):
        p = randomise_params(nominal, options, rng)
        I = np.array([p.inertia_xx, p.inertia_yy, p.inertia_zz])  # noqa: E741
        assert p.mass > 0 and np.all(I > 0)
        if triangle:
            assert I[0] + I[1] >= I[2] and I[1] + I[2] >= I[0] and I[0] + I[2] >= I[1]
        for name in ("mass", "inertia_xx", "inertia_yy", "inertia_zz", "thrust_coefficient", "drag_coefficient",
                     "arm_length"):  # fmt: skip
            if hasattr(p, name):
                ratios.append(getattr(p, name) / getattr(nominal, name))
        if module is helicopter:
            ratios.append(p.Q / nominal.Q)
        module.hover_inputs(p)  # a trim exists
    ratios = np.array(ratios)
    assert ratios.min() >= 0.8 and ratios.max() <= 1.2
    assert ratios.min() < 0.85 and ratios.max() > 1.15  # the range is used


@pytest.mark.parametrize("env_id", HOVER)
def test_hover_trim_holds_with_actuator_and_motor_lag(env_id):
    env = gym.make(env_id, disturbances={"actuator_time_constant": 0.05})
    sim = env.unwrapped.sim
    hover = sim.vehicle.hover_state(env.unwrapped.params)
    env.reset(seed=0, options={"initial_state": hover})
    for _ in range(200):
        _, _, term, _, info = env.step(sim.trim_action.astype(np.float32))
        assert not term
    # float32 trim action → command round trip: ~1e-7 relative; the vehicle stays put to well under 1 mm.
    assert info["position_error"] < 1e-3 and info["velocity_error"] < 1e-3


def test_wind_drag_has_the_documented_magnitude_multirotor():
    """At rest in a 3 m/s wind: a = ½ ρ C_dA |w| w / m (= 0.184 m/s² for the 1.5 kg Firefly)."""
    env = gym.make("rwvtol/Hexacopter-Hover-v1", disturbances={"wind": (3.0, 0.0, 0.0)})
    sim = env.unwrapped.sim
    p = env.unwrapped.params
    env.reset(seed=0, options={"initial_state": sim.vehicle.hover_state(p)})
    env.step(sim.trim_action.astype(np.float32))
    expected = 0.5 * 1.225 * DEFAULT_DRAG_AREA["Hexacopter"] * 3.0 * 3.0 / p.mass
    accel = sim.state[0, 3:6] / sim.control_dt  # the drag is held over the period, the attitude stays level
    assert accel[0] == pytest.approx(expected, rel=1e-5)
    assert abs(accel[1]) < 1e-6 and abs(accel[2]) < 1e-4


def test_wind_drag_has_the_documented_magnitude_helicopter():
    """The momentum drag −Q(v − w): at rest, an extra world force Q w and the moment r_Q × (Q Rᵀ w)."""
    env = gym.make("rwvtol/Helicopter-Hover-v0", disturbances={"wind": (2.0, -1.0, 0.5)})
    sim = env.unwrapped.sim
    p = env.unwrapped.params
    state = helicopter.hover_state(p)
    env.reset(seed=0, options={"initial_state": state})
    e = sim.dist.external(helicopter.kinematics(state[None]), np.ones(1, bool))[0]
    w = np.array([2.0, -1.0, 0.5])
    np.testing.assert_allclose(e[:3], p.Q * w, rtol=1e-12)
    R = helicopter.rotation(state)
    f_body = p.Q * R.T @ w
    np.testing.assert_allclose(e[3:], np.cross([0.0, 0.0, p.drag_height], f_body), rtol=1e-12, atol=1e-12)
    # Through the model: the initial world acceleration equals Q w / m.
    xdot = helicopter.derivative(state, helicopter.hover_inputs(p), p, external=e)
    np.testing.assert_allclose(R @ xdot[3:6], p.Q * w / p.mass, atol=1e-9)


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"wind": (1.0, 2.0)}, "wind"),
        ({"gust_intensity": (-1.0, 0.0, 0.0)}, "gust_intensity"),
        ({"gust_length_scale": (0.0, 1.0, 1.0)}, "gust_length_scale"),
        ({"mass_range": 0.6}, "mass_range"),
        ({"inertia_range": -0.1}, "inertia_range"),
        ({"noise_position": float("nan")}, "noise_position"),
        ({"observation_delay": -1}, "observation_delay"),
        ({"observation_delay": 1.5}, "observation_delay"),
        ({"actuator_time_constant": -0.01}, "actuator_time_constant"),
        ({"impulse_duration": 0.0}, "impulse_duration"),
        ({"drag_area": -1.0}, "drag_area"),
        ({"wind_random_heading": "yes"}, "wind_random_heading"),
    ],
)
def test_invalid_options_raise_naming_the_option(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Disturbances(**kwargs)
    with pytest.raises(ValueError, match=name):
        gym.make("rwvtol/Hexacopter-Hover-v1", disturbances=kwargs)


def test_unknown_condition_or_key_raises():
    with pytest.raises(ValueError, match="unknown condition"):
        gym.make("rwvtol/Hexacopter-Hover-v1", disturbances="hurricane")
    with pytest.raises(ValueError, match="windd"):
        gym.make("rwvtol/Hexacopter-Hover-v1", disturbances={"windd": (1.0, 0.0, 0.0)})


def test_observation_delay_and_noise():
    delayed = gym.make("rwvtol/Hexacopter-Hover-v1", disturbances={"observation_delay": 3})
    obs_d, _, _ = _rollout(delayed, seed=2, steps=20)
    obs_n, _, _ = _rollout(gym.make("rwvtol/Hexacopter-Hover-v1"), seed=2, steps=20)
    np.testing.assert_array_equal(obs_d[3:], obs_n[:-3])  # the observation of 3 steps ago
    np.testing.assert_array_equal(obs_d[:4], np.repeat(obs_n[:1], 4, axis=0))  # the reset one at first
    noisy = gym.make("rwvtol/Hexacopter-Hover-v1", disturbances={"noise_position": 0.05})
    layout = noisy.unwrapped.observation_layout["position_error"]
    diffs = []
    for s in range(40):
        o_noisy, _, _ = _rollout(noisy, seed=s, steps=1)
        o_true, _, _ = _rollout(gym.make("rwvtol/Hexacopter-Hover-v1"), seed=s, steps=1)
        diffs.append(o_noisy[:, layout] - o_true[:, layout])
    d = np.concatenate(diffs).ravel()
    assert np.std(d) == pytest.approx(0.05, rel=0.2)  # 240 samples: ±20 % is > 4 standard errors


def test_vector_env_equals_single_envs_with_disturbances():
    dist = dataclasses.replace(
        CONDITIONS["gusts"], mass_range=0.2, noise_position=0.02, observation_delay=2, actuator_time_constant=0.03,
        impulse_rate=2.0, impulse_force=3.0, impulse_torque=0.05,
    )  # fmt: skip
    env_id, n = "rwvtol/Hexacopter-Hover-v1", 3
    native = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=30,
                          disturbances=dist)  # fmt: skip
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", max_episode_steps=30, disturbances=dist)
    o1, _ = native.reset(seed=11)
    o2, _ = sync.reset(seed=11)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(80):
        a = rng.uniform(-1, 1, native.action_space.shape).astype(np.float32)
        s1, s2 = native.step(a), sync.step(a)
        for k in range(4):
            np.testing.assert_allclose(s1[k], s2[k], atol=1e-6, rtol=1e-6)
        ended += int(np.sum(s1[2] | s1[3]))
    assert ended >= n  # through autoresets


@pytest.mark.parametrize("env_id", HOVER)
def test_vector_rows_equal_single_envs_bit_for_bit_with_every_disturbance(env_id):
    """Every per-row computation is independent of the batch size: row i == the single env, exactly.

    The Dryden output ``x @ Cᵀ`` rounded differently for 1 and N rows (BLAS gemv against gemm), so gusty
    VectorEnv rows drifted from the single env (issue 10).
    """
    dist = dataclasses.replace(
        CONDITIONS["gusts"], mass_range=0.2, inertia_range=0.2, noise_position=0.02, noise_attitude=0.01,
        noise_body_rates=0.01, observation_delay=2, actuator_time_constant=0.03, impulse_rate=2.0,
        impulse_force=3.0, impulse_torque=0.05,
    )  # fmt: skip
    n = 4
    native = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=40,
                          disturbances=dist)  # fmt: skip
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", max_episode_steps=40, disturbances=dist)
    np.testing.assert_array_equal(native.reset(seed=5)[0], sync.reset(seed=5)[0])
    rng = np.random.default_rng(0)
    trim = native.unwrapped.sim.trim_action
    ended = 0
    for _ in range(100):
        a = np.clip(trim + 0.2 * rng.uniform(-1, 1, native.action_space.shape), -1, 1).astype(np.float32)
        s1, s2 = native.step(a), sync.step(a)
        for k in range(4):
            np.testing.assert_array_equal(s1[k], s2[k])
        np.testing.assert_array_equal(s1[4]["wind"], s2[4]["wind"])
        ended += int(np.sum(s1[2] | s1[3]))
    assert ended >= n  # through autoresets


def _integrate_row_by_row(sim, inputs, external):
    """The route before issue 14: one compiled call per row, each with that row's randomised ``Params``."""
    state = np.empty_like(sim.state)
    diverged = np.empty(sim.num_envs, dtype=bool)
    for i in range(sim.num_envs):
        e = None if external is None else external[i : i + 1]
        state[i : i + 1], diverged[i : i + 1] = sim.vehicle.integrate_rows(
            sim.state[i : i + 1], inputs[i : i + 1], sim.dist.true_params[i], sim.physics_dt, sim.substeps, e
        )
    sim.state, sim._diverged = state, diverged


EVERY_DISTURBANCE = dataclasses.replace(
    CONDITIONS["all"], impulse_rate=2.0, noise_attitude=0.01, noise_body_rates=0.01, actuator_time_constant=0.03
)


@pytest.mark.parametrize("condition", ["mismatch", "every"])
@pytest.mark.parametrize("env_id", HOVER)
def test_batched_randomisation_equals_per_row_randomisation_and_the_single_env(env_id, condition):
    """All rows' own parameters in one compiled call == one call per row == the single env, bit for bit.

    ``mismatch`` alone keeps the fused one-call step (randomisation acts at reset only); with every disturbance
    on the step takes the general path. The per-row route runs the general path with one call per row.
    """
    dist = CONDITIONS["mismatch"] if condition == "mismatch" else EVERY_DISTURBANCE
    n, kwargs = 4, {"max_episode_steps": 40, "disturbances": dist}
    batched = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    per_row = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    single = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", **kwargs)
    sim, old = batched.unwrapped.sim, per_row.unwrapped.sim
    assert sim.fused == (condition == "mismatch")
    old.fused = False
    old._integrate_disturbed = lambda inputs, external: _integrate_row_by_row(old, inputs, external)
    first = [e.reset(seed=5)[0] for e in (batched, per_row, single)]
    for obs in first[1:]:
        np.testing.assert_array_equal(first[0], obs)
    assert len({p.mass for p in sim.dist.true_params}) == n  # every row its own vehicle
    rng = np.random.default_rng(0)
    trim = sim.trim_action
    ended = 0
    for _ in range(100):
        a = np.clip(trim + 0.3 * rng.uniform(-1, 1, batched.action_space.shape), -1, 1).astype(np.float32)
        s1, s2, s3 = batched.step(a), per_row.step(a), single.step(a)
        for k in range(4):
            np.testing.assert_array_equal(s1[k], s2[k])
            np.testing.assert_array_equal(s1[k], s3[k])
        for key in ("reward_tracking", "position_error", "termination_reason"):
            np.testing.assert_array_equal(s1[4][key], s2[4][key])
        if dist.has_wind:
            np.testing.assert_array_equal(s1[4]["wind"], s3[4]["wind"])
        ended += int(np.sum(s1[2] | s1[3]))
    assert ended >= n  # through autoresets: new parameter draws in the rows that reset
    np.testing.assert_array_equal(sim.state, old.state)


def test_dryden_output_does_not_depend_on_the_batch_size():
    f = DrydenFilter(*dryden_low_altitude(10.0, 7.7), 3.0, 0.01)
    x = np.random.default_rng(0).standard_normal((64, 5))
    batched = f.output(x)
    for i in range(64):
        np.testing.assert_array_equal(f.output(x[i : i + 1])[0], batched[i])
        np.testing.assert_array_equal(f.output(x[i]), batched[i])
    np.testing.assert_allclose(batched, x @ f.C.T, rtol=1e-14, atol=1e-15)


def test_dryden_step_of_a_batch_equals_each_row_stepped_alone():
    f = DrydenFilter(*dryden_low_altitude(10.0, 7.7), 3.0, 0.01)
    rng = np.random.default_rng(1)
    x = rng.standard_normal((64, 5)) * 10.0 ** rng.uniform(-3, 3, (64, 1))
    noise = rng.standard_normal((64, 5))
    batched = f.step_rows(x, noise)
    for i in range(64):
        np.testing.assert_array_equal(f.step_rows(x[i : i + 1], noise[i : i + 1])[0], batched[i])
        np.testing.assert_array_equal(f.transition @ x[i] + f.noise_chol @ noise[i], batched[i])  # as before
    # step (one state, its own generator) draws the noise and steps the same way.
    n0 = np.random.default_rng(2).standard_normal(5)
    np.testing.assert_array_equal(f.step(x[0], np.random.default_rng(2)), f.step_rows(x[:1], n0[None])[0])


def test_numpy_scalars_are_accepted_and_non_real_values_rejected():
    d = Disturbances(drag_area=np.float32(0.1), impulse_rate=np.float64(1.0), observation_delay=np.int64(2))
    assert d.drag_area == pytest.approx(0.1)
    gym.make("rwvtol/Hexacopter-Hover-v1", disturbances={"wind": (1.0, 0.0, 0.0), "drag_area": np.float32(0.1)})
    for bad in ({"wind": (1j, 0.0, 0.0)}, {"wind": ("1", "2", "3")}, {"gust_intensity": (1.0, 1.0, 1.0 + 0.5j)}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            Disturbances(**bad)
    with pytest.raises(ValueError, match="drag_area"):
        Disturbances(drag_area="0.1")
    with pytest.raises(ValueError, match="impulse_rate"):
        Disturbances(impulse_rate=1.0 + 0j)
