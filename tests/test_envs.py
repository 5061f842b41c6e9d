"""The registered environments: API checks, determinism, rewards, bounds, bad input, vector == single."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import rwvtol_gym
from rwvtol_gym import spatial
from rwvtol_gym.envs.core import TERMINATION_REASONS

ENV_IDS = rwvtol_gym.ENV_IDS
REWARD_TERMS = ("reward_tracking", "reward_effort", "reward_smoothness", "reward_termination")


def rollout(env, seed, n, actions=None):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rng = np.random.default_rng(seed)
    for k in range(n):
        a = env.action_space.sample() if actions is None else actions[k]
        a = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32) if actions is None else a
        obs, r, te, tr, info = env.step(a)
        out.append((obs, r, te, tr, info))
        if te or tr:
            break
    return out


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(gym.make(env_id).unwrapped, warn=True)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_rollout_and_different_seeds_differ(env_id):
    a = rollout(gym.make(env_id), 3, 30)
    b = rollout(gym.make(env_id), 3, 30)
    assert data_equivalence(a, b)
    c = rollout(gym.make(env_id), 4, 1)
    assert not np.allclose(a[0], c[0])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickle_round_trip(env_id):
    env = gym.make(env_id)
    env.reset(seed=1)
    env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(env))
    a = np.zeros(env.action_space.shape, np.float32)
    assert data_equivalence(env.step(a), clone.step(a))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reward_is_sum_of_terms_and_observations_stay_in_space(env_id):
    env = gym.make(env_id)
    rng = np.random.default_rng(0)
    reasons = set()
    for episode in range(3):
        obs, _ = env.reset(seed=episode)
        assert env.observation_space.contains(obs)
        for _ in range(400):
            obs, r, te, tr, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
            assert r == sum(info[k] for k in REWARD_TERMS)
            assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
            if te:
                assert info["termination_reason"] in TERMINATION_REASONS
                reasons.add(info["termination_reason"])
                assert info["reward_termination"] < 0
                break
            assert info["termination_reason"] is None
            if tr:
                break
    # random actions crash these vehicles: the termination path must have been exercised
    assert reasons


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_trim_action_holds_hover(env_id):
    """From the exact hover state, the trim action keeps the vehicle in place (to integration round-off)."""
    env = gym.make(env_id)
    sim = env.unwrapped.sim
    v = sim.vehicle
    env.reset(seed=0)
    ref0 = sim.reference(np.zeros(1))
    state = v.hover_state(env.unwrapped.params, position=ref0.position[0])
    env.reset(seed=0, options={"initial_state": state})
    a = sim.trim_action.astype(np.float32)
    for _ in range(100):  # 1 s
        env.step(a)
    drift = np.linalg.norm(v.position(env.unwrapped.state) - ref0.position[0])
    # float32 rounding of the trim action (rel. 6e-8 of thrust) accelerates at most ~1e-6 m/s²: < 1e-5 m in 1 s
    assert drift < 1e-5


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_free_fall_with_zero_thrust(env_id):
    """At the smallest command (zero thrust, or the tilting quad's idle speed) the vehicle falls."""
    env = gym.make(env_id)
    u = env.unwrapped
    v = u.sim.vehicle
    state = v.hover_state(u.params)
    state[v.STATE_SIZE :] = 0.0  # actuator states (the hexacopter's lagged rotor speeds) start at zero too
    env.reset(seed=0, options={"initial_state": state})
    a = -np.ones(env.action_space.shape, np.float32)
    a_z = v.derivative(state, u.action_to_inputs(a), u.params)[5]  # vertical acceleration, level at rest
    # at most an idle thrust opposes gravity: the tilting quad's 10 % speed (3 % of the weight), the
    # hexacopter's lowest commanded speed (19 % of hover thrust; its motor lag delays even that)
    assert -9.81 <= a_z < -0.8 * 9.81
    for _ in range(20):
        env.step(a)
    # z(t) = ½ a_z t²; the helicopter's momentum drag (Q/m ≈ 1.2 /s) and the hexacopter's motors spinning
    # up to the idle speed (τ = 25 ms) change it by < 20 % in 0.2 s
    assert v.position(u.state)[2] == pytest.approx(0.5 * a_z * 0.2**2, rel=0.2)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_rgb_array_frames_change(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    f0 = env.render()
    for _ in range(30):
        env.step(env.action_space.sample())
    f1 = env.render()
    assert f0.shape == f1.shape and f0.ndim == 3 and f0.shape[2] == 3 and f0.dtype == np.uint8
    assert np.any(f0 != f1)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_bad_actions_raise(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    shape = env.action_space.shape
    for bad in (np.full(shape, np.nan), np.full(shape, np.inf)):
        with pytest.raises(ValueError, match="finite"):
            env.step(bad.astype(np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(shape[0] + 1, np.float32))


@pytest.mark.parametrize("env_id", ENV_IDS[:2])
def test_bad_options_and_kwargs_raise(env_id):
    env = gym.make(env_id)
    with pytest.raises(ValueError, match="bogus"):
        env.reset(options={"bogus": 1})
    with pytest.raises(ValueError, match="initial_state"):
        env.reset(options={"initial_state": "somewhere"})
    with pytest.raises(ValueError, match="initial_state"):
        env.reset(options={"initial_state": np.zeros(3)})
    with pytest.raises(ValueError, match="control_hz"):
        gym.make(env_id, control_hz=0.0)
    with pytest.raises(ValueError, match="physics_hz"):
        gym.make(env_id, physics_hz=150.0)
    with pytest.raises(ValueError, match="params"):
        gym.make(env_id, params="no-such-airframe")
    with pytest.raises(ValueError, match="reward_weights"):
        gym.make(env_id, reward_weights={"nonsense": 1.0})
    with pytest.raises(ValueError, match="position"):
        gym.make(env_id, reward_weights={"position": -1.0})


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_divergent_state_terminates_with_finite_observation(env_id):
    """A state that overflows to inf ends the episode as non-finite, never with a NaN observation."""
    env = gym.make(env_id)
    u = env.unwrapped
    v = u.sim.vehicle
    state = v.hover_state(u.params)
    state[3] = 1e300  # a velocity (index 3 in every layout) that overflows within a step
    env.reset(seed=0, options={"initial_state": state})
    obs, r, te, tr, info = env.step(np.zeros(env.action_space.shape, np.float32))
    assert te and info["termination_reason"] in ("non_finite_state", "divergent_speed", "out_of_bounds")
    assert np.all(np.isfinite(obs)) and np.isfinite(r)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_action_map_round_trip(env_id):
    u = gym.make(env_id).unwrapped
    a = np.random.default_rng(0).uniform(-1, 1, (10,) + u.action_space.shape)
    np.testing.assert_allclose(u.command_to_action(u.action_to_command(a)), a, atol=1e-12)
    np.testing.assert_allclose(u.inputs_to_action(u.action_to_inputs(a)), a, atol=1e-9)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_decode_observation_recovers_state(env_id):
    env = gym.make(env_id)
    u = env.unwrapped
    obs, _ = env.reset(seed=5)
    for _ in range(5):
        obs, *_ = env.step(env.action_space.sample())
    d = u.decode_observation(obs)
    v = u.sim.vehicle
    x = u.state
    np.testing.assert_allclose(d["position"][0], v.position(x), atol=1e-5)
    np.testing.assert_allclose(d["velocity"][0], v.velocity(x), atol=1e-5)
    np.testing.assert_allclose(d["rotation"][0], v.rotation(x), atol=1e-6)
    np.testing.assert_allclose(d["body_rates"][0], v.body_rates(x), atol=1e-5)


@pytest.mark.parametrize("mode", ["sync", "async", "vector_entry_point"])
@pytest.mark.parametrize("env_id", ENV_IDS[::2])
def test_make_vec_modes(env_id, mode):
    envs = gym.make_vec(env_id, num_envs=3, vectorization_mode=mode)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (3,) + envs.single_observation_space.shape
    obs, r, te, tr, info = envs.step(envs.action_space.sample())
    assert r.shape == (3,)
    envs.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_vector_env_equals_single_envs_across_autoreset(env_id):
    """Native VectorEnv == SyncVectorEnv of single envs: same seeds and actions, through terminations."""
    n, steps = 3, 120
    native = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=40)
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", max_episode_steps=40)
    o1, _ = native.reset(seed=11)
    o2, _ = sync.reset(seed=11)
    np.testing.assert_allclose(o1, o2, atol=1e-6)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(steps):
        a = rng.uniform(-1, 1, native.action_space.shape).astype(np.float32)
        s1 = native.step(a)
        s2 = sync.step(a)
        for k in range(4):
            np.testing.assert_allclose(s1[k], s2[k], atol=1e-5, rtol=1e-5)
        ended += int(np.sum(s1[2] | s1[3]))
    assert ended >= n  # the comparison went through autoresets (truncation at 40 steps at least)


def test_sb3_vec_env_adapter_trains_a_few_steps():
    from stable_baselines3 import PPO

    from rwvtol_gym.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env("rwvtol/TiltQuad-Hover-v0", n_envs=4, seed=0)
    obs = venv.reset()
    assert obs.shape == (4,) + venv.observation_space.shape
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=128)
    assert model.num_timesteps >= 128


def test_sb3_adapter_crash_on_the_last_step_is_not_a_truncation():
    # A step that both terminates and reaches the time limit is a termination (Gymnasium's rule): flagging it
    # as truncated would make SB3 bootstrap the value of a crash.
    from rwvtol_gym.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env("rwvtol/Hexacopter-Hover-v1", n_envs=2, seed=0, max_episode_steps=1)
    venv.reset()
    far = venv.venv.sim.state.copy()
    far[0, :3] = (4.99, 0.0, 0.0)  # drifts past the 5 m bound in one step
    far[0, 3:6] = (5.0, 0.0, 0.0)
    venv.venv.sim.state[:] = far
    venv.step_async(np.zeros((2, 6), dtype=np.float32))
    _, _, done, infos = venv.step_wait()
    assert done.all()
    assert infos[0]["termination_reason"] == "out_of_bounds"
    assert infos[0]["TimeLimit.truncated"] is False  # crashed on the last step
    assert infos[1]["TimeLimit.truncated"] is True  # only the time limit


# ----------------------------------------------------------------------------------------------------------------
# Bad input is rejected before anything changes (issue 10)
def _vehicle_ids():
    return [i for i in ENV_IDS if i.endswith("Hover-v0")]


def test_rejected_vector_step_leaves_no_trace():
    """A NaN action right after episodes end must not consume the waiting rows' reset draws (NEXT_STEP)."""

    def make():
        envs = gym.make_vec("rwvtol/Hexacopter-Hover-v1", num_envs=2, vectorization_mode="vector_entry_point",
                            max_episode_steps=1)  # fmt: skip
        envs.reset(seed=7)
        envs.step(np.zeros(envs.action_space.shape, np.float32))  # both rows truncate: autoreset is pending
        return envs

    probed, twin = make(), make()
    with pytest.raises(ValueError, match="finite"):
        probed.step(np.full(probed.action_space.shape, np.nan, np.float32))
    with pytest.raises(ValueError, match="action"):
        probed.step(np.zeros(probed.action_space.shape, np.complex128))
    a = np.zeros(twin.action_space.shape, np.float32)
    assert data_equivalence(probed.step(a), twin.step(a))
    np.testing.assert_array_equal(probed.unwrapped.sim.state, twin.unwrapped.sim.state)


@pytest.mark.parametrize("vector", [False, True])
def test_rejected_reset_leaves_no_trace(vector):
    def make():
        if vector:
            envs = gym.make_vec("rwvtol/TiltQuad-Hover-v0", num_envs=2, vectorization_mode="vector_entry_point")
        else:
            envs = gym.make("rwvtol/TiltQuad-Hover-v0")
        envs.reset(seed=3)
        return envs

    probed, twin = make(), make()
    bad = {"initial_state": np.zeros(22)}  # R = 0 is no rotation
    with pytest.raises(ValueError, match="initial_state"):
        probed.reset(seed=99, options=bad)
    if vector:
        with pytest.raises(ValueError, match="reset_mask"):
            probed.reset(seed=99, options={"reset_mask": np.array([True, False, True])})
        with pytest.raises(ValueError, match="seed"):
            probed.reset(seed=[1, -2])
    np.testing.assert_array_equal(probed.unwrapped.sim.state, twin.unwrapped.sim.state)
    assert data_equivalence(probed.reset(), twin.reset())  # the same generators drew the next episode


@pytest.mark.parametrize("env_id", _vehicle_ids())
def test_degenerate_initial_states_raise(env_id):
    env = gym.make(env_id)
    u = env.unwrapped
    v = u.sim.vehicle
    good = v.hover_state(u.params)
    env.reset(seed=0, options={"initial_state": good})  # a valid state is accepted as given
    np.testing.assert_array_equal(u.state, good)
    attitude = slice(6, 10) if hasattr(v, "quaternion") else slice(6, 15)
    zero_attitude, scaled, reflected, nan, complex_ = good.copy(), good.copy(), good.copy(), good.copy(), good + 0j
    zero_attitude[attitude] = 0.0  # the zero quaternion (hexacopter) or R = 0
    scaled[attitude] *= 2.0  # a quaternion of norm 2, or R = 2·R
    reflected[attitude] = -reflected[attitude]  # -q is a rotation: only det R = -1 for a matrix
    nan[3] = np.nan
    complex_[0] = 1j
    cases = [zero_attitude, scaled, nan, complex_, good[:-1], np.r_[good, 0.0], "upside-down", [[1.0, 2.0], [3.0]]]
    if not hasattr(v, "quaternion"):
        cases.append(reflected)
    for bad in cases:
        with pytest.raises(ValueError, match="initial_state"):
            env.reset(options={"initial_state": bad})
        np.testing.assert_array_equal(u.state, good)  # unchanged, and never NaN
    if hasattr(v, "quaternion"):
        env.reset(options={"initial_state": reflected})  # -q is the same rotation as q
        assert np.all(np.isfinite(u.state))


def test_negative_lagged_rotor_speeds_raise():
    env = gym.make("rwvtol/Hexacopter-Hover-v1")  # the firefly preset has motor lag: rotor speeds are states
    state = env.unwrapped.sim.vehicle.hover_state(env.unwrapped.params)
    state[13] = -100.0
    with pytest.raises(ValueError, match="rotor speeds"):
        env.reset(options={"initial_state": state})


@pytest.mark.parametrize("env_id", _vehicle_ids())
def test_complex_actions_raise_instead_of_dropping_the_imaginary_part(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape, np.complex128)
    a[0] = 0.1 + 0.5j
    with pytest.raises(ValueError, match="action must be an array of real numbers"):
        env.step(a)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array(["0.1"] * env.action_space.shape[0]))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"control_hz": "100"}, "control_hz"),
        ({"control_hz": 100 + 0j}, "control_hz"),
        ({"physics_hz": "1000"}, "physics_hz"),
        ({"physics_hz": True}, "physics_hz"),
        ({"reward_weights": {"position": "a"}}, "position"),
        ({"reward_weights": 5.0}, "reward_weights"),
        ({"task": ["Hover"]}, "task"),
    ],
)
def test_constructor_arguments_of_the_wrong_type_raise_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        gym.make("rwvtol/Helicopter-Hover-v0", **kwargs)
    with pytest.raises(ValueError, match=name):
        gym.make_vec("rwvtol/Helicopter-Hover-v0", num_envs=2, vectorization_mode="vector_entry_point", **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"num_envs": 2.5}, "num_envs"),
        ({"num_envs": 0}, "num_envs"),
        ({"max_episode_steps": 2.5}, "max_episode_steps"),
        ({"autoreset_mode": "sometimes"}, "autoreset_mode"),
    ],
)
def test_vector_arguments_of_the_wrong_type_raise_naming_them(kwargs, name):
    from rwvtol_gym.envs.hexacopter_env import HexacopterEnv
    from rwvtol_gym.envs.vector import RotorcraftVectorEnv

    with pytest.raises(ValueError, match=name):
        RotorcraftVectorEnv(HexacopterEnv, **{"num_envs": 2, **kwargs})


def test_motor_lag_faster_than_the_physics_step_raises():
    """RK4 on ω̇ = (ω_cmd − ω)/τ diverges for h ≫ τ: τ = 0.1 ms at a 1 ms step is rejected, not integrated."""
    import dataclasses

    from rwvtol_gym.vehicles import hexacopter

    fast = dataclasses.replace(hexacopter.PRESETS["firefly"], motor_time_constant=1e-4)
    with pytest.raises(ValueError, match=r"motor_time_constant.*physics step.*0.001"):
        gym.make("rwvtol/Hexacopter-Hover-v1", params=fast)
    with pytest.raises(ValueError, match="motor_time_constant"):
        gym.make_vec("rwvtol/Hexacopter-Hover-v1", num_envs=2, vectorization_mode="vector_entry_point", params=fast)
    # Resolved by a finer physics step (τ >= h), the same lag flies: hover holds for 0.5 s.
    for params, physics_hz in ((fast, 10_000.0), (dataclasses.replace(fast, motor_time_constant=1e-3), 1000.0)):
        env = gym.make("rwvtol/Hexacopter-Hover-v1", params=params, physics_hz=physics_hz)
        sim = env.unwrapped.sim
        env.reset(seed=0, options={"initial_state": sim.vehicle.hover_state(params)})
        for _ in range(50):
            obs, r, term, _, info = env.step(sim.trim_action.astype(np.float32))
            assert not term
        assert info["position_error"] < 1e-3


@pytest.mark.parametrize("vector", [False, True])
def test_decode_observation_checks_the_width(vector):
    """A (45, 51) batch of Hexacopter observations is not 51 Helicopter observations."""
    if vector:
        env = gym.make_vec("rwvtol/Helicopter-Hover-v0", num_envs=2, vectorization_mode="vector_entry_point")
    else:
        env = gym.make("rwvtol/Helicopter-Hover-v0").unwrapped
    with pytest.raises(ValueError, match=r"\(45,\) or \(N, 45\)"):
        env.decode_observation(np.zeros((45, 51), np.float32))
    assert env.decode_observation(np.zeros((3, 45), np.float32))["position"].shape == (3, 3)


@pytest.mark.parametrize("env_id", ["rwvtol/Hexacopter-Hover-v1", "rwvtol/Helicopter-Track-v0"])
def test_initial_state_scale_scales_the_random_offsets(env_id):
    def initial_position(scale):
        env = gym.make(env_id)
        env.unwrapped.initial_state_scale = scale
        env.reset(seed=3)
        return env.unwrapped.state[:3]

    nominal = np.asarray(gym.make(env_id).unwrapped.task.nominal.position)
    full, half, none = initial_position(1.0), initial_position(0.5), initial_position(0.0)
    default = gym.make(env_id)
    default.reset(seed=3)
    np.testing.assert_array_equal(full, default.unwrapped.state[:3])  # 1 is the task's own draw, bit for bit
    np.testing.assert_allclose(half - nominal, 0.5 * (full - nominal), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(none, nominal, atol=1e-15)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("scale", [1.0, 0.37])
def test_reset_draws_the_documented_uniform_offsets_bit_for_bit(env_id, scale):
    # The distribution of the docstrings, drawn with rng.uniform from the reset's generator in the documented
    # order (setpoint angles, then p, v, ZYX angles, ω offsets): the env's one-draw shortcut must give the same bits.
    env = gym.make(env_id)
    core = env.unwrapped
    core.initial_state_scale = scale
    task, vehicle = core.task, core.sim.vehicle
    half = np.asarray(task.setpoint_euler_range, dtype=float)
    for seed in range(20):
        env.reset(seed=seed)
        rng = np.random.Generator(np.random.PCG64(seed))  # what gymnasium seeds np_random with
        setpoint = spatial.euler_zyx_to_rot(rng.uniform(-half, half)) if np.any(half > 0) else np.eye(3)
        ranges = task.ranges
        p, v, e, w = (rng.uniform(-scale * np.asarray(r), scale * np.asarray(r))
                      for r in (ranges.position, ranges.velocity, ranges.euler, ranges.body_rates))  # fmt: skip
        p = np.asarray(task.nominal.position) + p
        if task.name == "Hover":
            p = p + task.trajectory(np.zeros(1)).position[0]
        state = vehicle.make_state(p, np.asarray(task.nominal.velocity) + v,
                                   spatial.euler_zyx_to_rot(np.asarray(task.nominal.euler) + e),
                                   np.asarray(task.nominal.body_rates) + w, core.params)  # fmt: skip
        np.testing.assert_array_equal(core.sim.state[0], state)
        base = np.eye(3) if task.setpoint_rotation is None else task.setpoint_rotation
        np.testing.assert_array_equal(core.sim.setpoint_rotation[0], base @ setpoint)


def test_reset_rows_needs_one_generator_per_row():
    # The rows are built in one batch from the generators' draws: a missing generator must not leave a row unset.
    envs = gym.make_vec("rwvtol/Hexacopter-Hover-v1", num_envs=3, vectorization_mode="vector_entry_point")
    envs.reset(seed=0)
    before = envs.unwrapped.sim.state.copy()
    with pytest.raises(ValueError, match="one generator per row: 2 rows, 1 generators"):
        envs.unwrapped.sim.reset_rows(np.array([0, 2]), [np.random.default_rng(0)], None)
    np.testing.assert_array_equal(envs.unwrapped.sim.state, before)


@pytest.mark.parametrize("value", [-0.1, 1.5, "0.5", True, np.nan])
def test_initial_state_scale_outside_the_unit_interval_raises(value):
    envs = gym.make_vec("rwvtol/TiltQuad-Hover-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="initial_state_scale"):
        envs.unwrapped.initial_state_scale = value
    assert envs.unwrapped.initial_state_scale == 1.0


def test_precision_kernel_adds_a_narrow_term_to_the_tracking_reward():
    weights = {"precision": 0.5, "precision_scale": 10.0}
    env = gym.make("rwvtol/Hexacopter-Hover-v1", reward_weights=weights)
    plain = gym.make("rwvtol/Hexacopter-Hover-v1", reward_weights={"precision": 0.0})
    default = gym.make("rwvtol/Hexacopter-Hover-v1")
    for e in (env, plain, default):
        e.reset(seed=5)
    w = env.unwrapped.sim.weights
    for _ in range(20):
        action = np.full(6, 0.05, dtype=np.float32)
        _, _, _, _, info = env.step(action)
        _, r_plain, _, _, info_plain = plain.step(action)
        _, r_default, _, _, _ = default.step(action)
        cost = (w.position * info["position_error"] + w.attitude * info["attitude_error"]
                + w.velocity * info["velocity_error"] + w.rates * info["rate_error"])  # fmt: skip
        expected = 0.5 * np.exp(-cost) + 0.5 * np.exp(-10.0 * cost)
        assert info["reward_tracking"] == pytest.approx(expected, rel=1e-12)
        assert info["reward_tracking"] < info_plain["reward_tracking"]  # away from the target the narrow term is small
        assert r_plain == r_default  # precision 0 is the default reward, bit for bit


@pytest.mark.parametrize(
    ("weights", "match"), [({"precision": 1.5}, "precision"), ({"precision_scale": 0.5}, "precision_scale")]
)
def test_precision_weights_out_of_range_raise(weights, match):
    with pytest.raises(ValueError, match=match):
        gym.make("rwvtol/Hexacopter-Hover-v1", reward_weights=weights)


def test_tilt_weight_costs_the_tilt_angles_as_a_fraction_of_the_stop():
    from rwvtol_gym.vehicles import tiltquad

    env = gym.make("rwvtol/TiltQuad-Hover-v0", reward_weights={"tilt": 0.2})
    plain = gym.make("rwvtol/TiltQuad-Hover-v0")
    for e in (env, plain):
        e.reset(seed=3)
    stop = env.unwrapped.params.tilt_limit
    action = np.zeros(8, dtype=np.float32)
    action[4:] = (0.5, -0.25, 0.1, 0.0)  # tilt rates: the tilts move away from 0 at different speeds
    for _ in range(15):
        _, r, _, _, info = env.step(action)
        _, r_plain, _, _, info_plain = plain.step(action)
        alpha = tiltquad.tilt_angles(env.unwrapped.sim.state[0])
        assert np.any(alpha != 0.0)
        assert info["reward_tilt"] == pytest.approx(-0.2 * np.mean((alpha / stop) ** 2), rel=1e-12)
        assert r == pytest.approx(r_plain + info["reward_tilt"], rel=1e-12)  # the only change to the reward
        assert r == sum(info[k] for k in (*REWARD_TERMS, "reward_tilt"))
    assert "reward_tilt" not in info_plain  # off (0) by default: the default reward is untouched


def test_tilt_weight_vector_rows_equal_single_envs():
    n, kwargs = 2, {"reward_weights": {"tilt": 0.5}, "integral_observation": True}
    envs = gym.make_vec("rwvtol/TiltQuad-Hover-v0", num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    singles = [gym.make("rwvtol/TiltQuad-Hover-v0", **kwargs) for _ in range(n)]
    envs.reset(seed=4)
    for i, e in enumerate(singles):
        e.reset(seed=4 + i)
    rng = np.random.default_rng(2)
    for _ in range(10):
        actions = rng.uniform(-0.3, 0.3, size=(n, 8)).astype(np.float32)
        _, reward, _, _, info = envs.step(actions)
        for i, e in enumerate(singles):
            _, r, _, _, single_info = e.step(actions[i])
            assert reward[i] == r and info["reward_tilt"][i] == single_info["reward_tilt"] < 0.0


@pytest.mark.parametrize("env_id", ["rwvtol/Helicopter-Hover-v0", "rwvtol/Hexacopter-Hover-v1"])
def test_tilt_weight_on_a_vehicle_without_tilting_rotors_raises(env_id):
    with pytest.raises(ValueError, match="'tilt' applies to vehicles with tilting rotors"):
        gym.make(env_id, reward_weights={"tilt": 0.1})
    gym.make(env_id, reward_weights={"tilt": 0.0})  # 0 (the default) is every vehicle's


def test_integral_observation_accumulates_the_observed_position_error():
    from rwvtol_gym.envs.core import INTEGRAL_LIMIT

    env = gym.make("rwvtol/Hexacopter-Hover-v1", integral_observation=True)
    plain = gym.make("rwvtol/Hexacopter-Hover-v1")
    layout = env.unwrapped.observation_layout
    block, pos = layout["position_error_integral"], layout["position_error"]
    assert env.observation_space.shape == (plain.observation_space.shape[0] + 3,)
    obs, _ = env.reset(seed=1)
    obs_plain, _ = plain.reset(seed=1)
    np.testing.assert_array_equal(obs[block], 0.0)
    expected = np.zeros(3)
    for _ in range(30):
        action = np.full(6, 0.02, dtype=np.float32)
        obs, *_ = env.step(action)
        obs_plain, *_ = plain.step(action)
        expected = np.clip(expected + obs_plain[pos].astype(float) * 0.01, -INTEGRAL_LIMIT, INTEGRAL_LIMIT)
        np.testing.assert_array_equal(obs[: block.start], obs_plain)  # the other blocks are untouched
        np.testing.assert_allclose(obs[block], expected, rtol=1e-6, atol=1e-7)
    assert np.abs(obs[block]).max() > 0.01
    obs, _ = env.reset(seed=2)
    np.testing.assert_array_equal(obs[block], 0.0)  # reset per episode


def test_integral_observation_is_clipped_and_vector_rows_equal_single_envs():
    n, steps = 3, 25
    envs = gym.make_vec("rwvtol/TiltQuad-Hover-v0", num_envs=n, vectorization_mode="vector_entry_point",
                        max_episode_steps=10, integral_observation=True)  # fmt: skip
    singles = [gym.make("rwvtol/TiltQuad-Hover-v0", max_episode_steps=10, integral_observation=True) for _ in range(n)]
    obs, _ = envs.reset(seed=7)
    single_obs = [e.reset(seed=7 + i)[0] for i, e in enumerate(singles)]
    rng = np.random.default_rng(0)
    done_before = np.zeros(n, dtype=bool)
    for _ in range(steps):  # through NEXT_STEP autoresets at 10 steps
        actions = rng.uniform(-1, 1, size=(n, 8)).astype(np.float32)
        obs, _, terminated, truncated, _ = envs.step(actions)
        for i, e in enumerate(singles):
            if done_before[i]:
                single_obs[i], _ = e.reset()
            else:
                single_obs[i], _, te, tr, _ = e.step(actions[i])
            np.testing.assert_array_equal(obs[i], single_obs[i])
        done_before = terminated | truncated
    from rwvtol_gym.envs.core import INTEGRAL_LIMIT

    envs.reset(seed=3)
    sim = envs.unwrapped.sim
    sim.state[:, :3] = (2.0, 0.0, 0.0)  # 2 m off in x, inside the flight volume
    sim.position_error_integral[:] = (INTEGRAL_LIMIT - 0.01, 0.0, 0.0)
    for _ in range(3):
        obs, *_ = envs.step(np.zeros((n, 8), np.float32))
    np.testing.assert_array_equal(sim.position_error_integral[:, 0], INTEGRAL_LIMIT)  # anti-wind-up
    np.testing.assert_array_equal(obs[:, -3], np.float32(INTEGRAL_LIMIT))


def test_position_error_limit_appends_the_saturated_error_and_integrates_it():
    limit = 0.3
    env = gym.make("rwvtol/TiltQuad-Hover-v0", position_error_limit=limit, integral_observation=True)
    plain = gym.make("rwvtol/TiltQuad-Hover-v0", integral_observation=True)
    layout = env.unwrapped.observation_layout
    pos, block, sat = layout["position_error"], layout["position_error_integral"], layout["position_error_saturated"]
    assert env.observation_space.shape == (plain.observation_space.shape[0] + 3,)
    assert (sat.start, sat.stop) == (block.stop, env.observation_space.shape[0])  # after the integral, last
    obs, _ = env.reset(seed=4)
    raw, _ = plain.reset(seed=4)
    assert np.linalg.norm(raw[pos]) > 2 * limit  # this episode starts outside the limit
    expected_integral = np.zeros(3)
    action = env.unwrapped.sim.trim_action.astype(np.float32)
    for _ in range(100):
        obs, _, terminated, _, _ = env.step(action)
        raw, *_ = plain.step(action)
        np.testing.assert_array_equal(obs[pos], raw[pos])  # the raw error stays, for a critic
        error = raw[pos].astype(float)
        saturated = error * min(1.0, limit / np.linalg.norm(error))
        np.testing.assert_allclose(obs[sat], saturated, rtol=1e-6, atol=1e-7)  # same direction, norm <= limit
        assert np.linalg.norm(obs[sat]) <= limit * (1 + 1e-6)
        assert env.observation_space.contains(obs)
        np.testing.assert_array_equal(obs[: block.start], raw[: block.start])  # the other blocks are untouched
        expected_integral = expected_integral + saturated * 0.01  # the integral integrates the saturated error
        np.testing.assert_allclose(obs[block], expected_integral, rtol=1e-5, atol=1e-6)
        assert not terminated


@pytest.mark.parametrize(
    ("option", "block"),
    [("position_error_limit", "position_error_saturated"), ("attitude_error_limit", "attitude_error_saturated")],
)
def test_error_limit_vector_rows_equal_single_envs(option, block):
    n = 3
    kwargs = {"max_episode_steps": 10, option: 0.4}
    envs = gym.make_vec("rwvtol/Hexacopter-Hover-v1", num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    singles = [gym.make("rwvtol/Hexacopter-Hover-v1", **kwargs) for _ in range(n)]
    obs, _ = envs.reset(seed=11)
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(obs[i], e.reset(seed=11 + i)[0])
    rng = np.random.default_rng(1)
    done_before = np.zeros(n, dtype=bool)
    for _ in range(15):  # through a NEXT_STEP autoreset
        actions = rng.uniform(-1, 1, size=(n, 6)).astype(np.float32)
        obs, _, terminated, truncated, _ = envs.step(actions)
        for i, e in enumerate(singles):
            single = e.reset()[0] if done_before[i] else e.step(actions[i])[0]
            np.testing.assert_array_equal(obs[i], single)
        done_before = terminated | truncated
    layout = envs.unwrapped.observation_layout
    assert np.linalg.norm(obs[:, layout[block]], axis=1).max() <= 0.4 * (1 + 1e-6)


def test_attitude_error_limit_appends_the_saturated_attitude_error_last():
    limit = 0.05
    kwargs = {"position_error_limit": 0.3, "integral_observation": True}
    env = gym.make("rwvtol/Helicopter-Hover-v0", attitude_error_limit=limit, **kwargs)
    plain = gym.make("rwvtol/Helicopter-Hover-v0", **kwargs)
    layout = env.unwrapped.observation_layout
    att, sat = layout["attitude_error"], layout["attitude_error_saturated"]
    width = plain.observation_space.shape[0]
    assert (sat.start, sat.stop) == (width, width + 3) == (width, env.observation_space.shape[0])
    obs, _ = env.reset(seed=4)
    raw, _ = plain.reset(seed=4)
    saturated_seen = False
    rng = np.random.default_rng(0)
    for _ in range(60):
        np.testing.assert_array_equal(obs[:width], raw)  # every other block as without the option
        error = raw[att].astype(float)
        norm = np.linalg.norm(error)
        np.testing.assert_allclose(obs[sat], error * min(1.0, limit / norm), rtol=1e-6, atol=1e-7)
        saturated_seen |= norm > limit
        assert env.observation_space.contains(obs)
        action = rng.uniform(-0.2, 0.2, size=4).astype(np.float32)
        obs, _, terminated, _, _ = env.step(action)
        raw, *_ = plain.step(action)
        if terminated:
            break
    assert saturated_seen
    # within the limit the block is the attitude error itself
    wide = gym.make("rwvtol/Helicopter-Hover-v0", attitude_error_limit=10.0)
    obs, _ = wide.reset(seed=4)
    np.testing.assert_array_equal(obs[wide.unwrapped.observation_layout["attitude_error_saturated"]], obs[att])


@pytest.mark.parametrize("name", ["position_error_limit", "attitude_error_limit"])
@pytest.mark.parametrize("value", [0.0, -0.5, float("nan"), float("inf"), "0.5", True])
def test_error_limits_out_of_range_raise(name, value):
    with pytest.raises(ValueError, match=name):
        gym.make("rwvtol/Hexacopter-Hover-v1", **{name: value})


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_integral_observation_must_be_a_bool(value):
    with pytest.raises(ValueError, match="integral_observation"):
        gym.make("rwvtol/Hexacopter-Hover-v1", integral_observation=value)
