"""TiltQuad's body-wrench actions and setpoint-frame observation: allocation, closed loop, frame, errors, harness."""

import dataclasses
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rwvtol_gym  # noqa: F401  (registers the ids)
from rwvtol_gym import evaluation, spatial
from rwvtol_gym.envs.wrench import FORCE_SCALE, TORQUE_SCALE, BodyWrenchActions, PrioritisedWrenchActions
from rwvtol_gym.vehicles import tiltquad

HOVER = "rwvtol/TiltQuad-Hover-v0"
WRENCH = {"action_interface": "wrench"}
SETPOINT = {"action_interface": "wrench", "observation_frame": "setpoint"}
PARAMS = tiltquad.get_params("realistic")


def test_static_allocation_realises_the_wrench_at_the_desired_tilts():
    rng = np.random.default_rng(0)
    weight = PARAMS.mass * PARAMS.gravity
    force = weight * (np.array([0.0, 0.0, 1.0]) + rng.uniform(-0.2, 0.2, (64, 3)))
    torque = rng.uniform(-0.5, 0.5, (64, 3))
    c, s, alpha_d = tiltquad.static_allocation(force, torque, PARAMS)
    assert np.all(np.abs(alpha_d) < PARAMS.tilt_limit)  # none clipped: the identity below is exact
    # Each propeller at its desired tilt with the spin σ‖(c, s)‖ gives back the wrench asked for.
    w = tiltquad.SPIN_DIRECTIONS * np.hypot(c, s)
    F, tau = tiltquad.force_matrix(alpha_d, PARAMS), tiltquad.torque_matrix(alpha_d, PARAMS)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", F, w), force, rtol=0, atol=1e-9 * weight)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", tau, w), torque, rtol=0, atol=1e-9 * weight)


def _realised_wrench(c, s, alpha_d):
    """The body force and torque of every propeller at its desired tilt with the spin σ‖(c, s)‖."""
    w = tiltquad.SPIN_DIRECTIONS * np.hypot(c, s)
    F, tau = tiltquad.force_matrix(alpha_d, PARAMS), tiltquad.torque_matrix(alpha_d, PARAMS)
    return np.einsum("nij,nj->ni", F, w), np.einsum("nij,nj->ni", tau, w)


def test_prioritised_allocation_keeps_the_tilts_within_the_stops_and_realises_the_torque():
    rng = np.random.default_rng(3)
    weight = PARAMS.mass * PARAMS.gravity
    force = weight * (np.array([0.0, 0.0, 1.0]) + rng.uniform(-1.0, 1.0, (256, 3)) * [1.0, 1.0, 0.5])
    torque = rng.uniform(-1.0, 1.0, (256, 3))
    c0, s0, _ = tiltquad.static_allocation(force, torque, PARAMS)
    sigma = tiltquad.SPIN_DIRECTIONS
    unclipped = np.arctan2(sigma * s0, sigma * c0)
    beyond = np.any(np.abs(unclipped) > PARAMS.tilt_limit, axis=1)
    assert 0.2 < beyond.mean() < 0.8  # both kinds of wrench are drawn
    c, s, alpha_d = tiltquad.prioritised_allocation(force, torque, PARAMS)
    # The tilts it asks for need no clipping: the propellers at α_d realise (c, s) exactly.
    assert np.all(np.abs(np.arctan2(sigma * s, sigma * c)) <= PARAMS.tilt_limit + 1e-12)
    f, t = _realised_wrench(c, s, alpha_d)
    scale = 1e-9 * weight
    # Feasible wrenches: the minimum-norm solution, bit for bit.
    for new, old in zip((c, s), (c0, s0), strict=True):
        np.testing.assert_array_equal(new[~beyond], old[~beyond])
    # The others: the body-z force and the torque as asked, the sideways force scaled back along itself.
    np.testing.assert_allclose(f[:, 2], force[:, 2], rtol=0, atol=scale)
    np.testing.assert_allclose(t, torque, rtol=0, atol=scale)
    ratio = np.linalg.norm(f[beyond, :2], axis=1) / np.linalg.norm(force[beyond, :2], axis=1)
    assert np.all(ratio < 1.0) and np.all(ratio >= 0.0)
    np.testing.assert_allclose(f[beyond, :2], ratio[:, None] * force[beyond, :2], rtol=0, atol=scale)
    # The clipped tilts of the minimum-norm solution do not give the torque asked for.
    _, t_clipped = _realised_wrench(c0, s0, np.clip(unclipped, -PARAMS.tilt_limit, PARAMS.tilt_limit))
    assert np.max(np.abs(t_clipped - torque)[beyond]) > 0.1


def test_prioritised_allocation_needs_convex_tilt_stops():
    wide = dataclasses.replace(PARAMS, tilt_limit=2.0)
    with pytest.raises(ValueError, match=r"tilt_limit <= pi/2, got 2.0"):
        tiltquad.prioritised_allocation(np.zeros((1, 3)), np.zeros((1, 3)), wide)
    with pytest.raises(ValueError, match=r"action_interface='wrench_prioritised' needs Params.tilt_limit <= pi/2"):
        PrioritisedWrenchActions(wide, 0.01)


def test_pd_law_recovers_from_large_poses_through_the_prioritised_wrench():
    """A PD wrench law (as below) from ±1 rad and ±1.5 m: through the clipped allocation it loses the attitude
    in 5 of 12 episodes (a tilt past 90°), through the prioritised one in none."""
    rng = np.random.default_rng(0)
    starts = [(rng.uniform(-1.5, 1.5, 3), rng.uniform(-1.0, 1.0, 3)) for _ in range(12)]
    crashes = {}
    for interface in ("wrench", "wrench_prioritised"):
        env = gym.make(HOVER, action_interface=interface, observation_frame="setpoint")
        lay = env.unwrapped.observation_layout
        J = np.diag([PARAMS.inertia_xx, PARAMS.inertia_yy, PARAMS.inertia_zz])
        crashes[interface] = 0
        for k, (position, euler) in enumerate(starts):
            x0 = tiltquad.make_state(position, np.zeros(3), spatial.euler_zyx_to_rot(euler), np.zeros(3), PARAMS)
            obs, _ = env.reset(seed=k, options={"initial_state": x0})
            terminated = truncated = False
            while not (terminated or truncated):
                e, ev = obs[lay["position_error"]], obs[lay["velocity_error"]]
                R = obs[lay["rotation"]].reshape(3, 3)
                a_force = R.T @ (-4.0 * e - 3.0 * ev) / PARAMS.gravity / FORCE_SCALE
                torque = J @ (60.0 * obs[lay["attitude_error"]] - 12.0 * obs[lay["body_rates"]])
                action = np.clip(np.concatenate([a_force, torque / TORQUE_SCALE]), -1.0, 1.0)
                obs, _, terminated, truncated, info = env.step(action)
            crashes[interface] += int(terminated)
            if not terminated:
                assert info["position_error"] < 1e-4, (interface, k)
    # 5 of 12 through the clipped allocation when written; the bound leaves room for rounding in the chaos.
    assert crashes["wrench_prioritised"] == 0 and crashes["wrench"] >= 3, crashes


def test_tilt_servo_rates_are_proportional_then_clipped():
    limit, rate_max = PARAMS.tilt_limit, PARAMS.tilt_rate_limit
    alpha = np.array([0.0, 0.0, limit - 1e-3, 0.1])
    alpha_d = np.array([0.01, 1.0, limit, 0.1])
    rate = tiltquad.tilt_servo_rates(alpha_d, alpha, PARAMS, 20.0, 0.01)
    np.testing.assert_allclose(rate, [0.2, rate_max, 20.0 * 1e-3, 0.0], rtol=1e-9, atol=1e-12)
    rate = tiltquad.tilt_servo_rates(np.full(4, limit), np.full(4, limit - 1e-4), PARAMS, 20.0, 1.0)
    np.testing.assert_allclose(rate, 1e-4, rtol=1e-9)  # a long period stops at the tilt stop


def test_zero_action_commands_the_hover_wrench_at_any_attitude():
    interface = BodyWrenchActions(PARAMS, 0.01)
    state = tiltquad.make_state(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), PARAMS)[None]
    command = interface.command(state, np.zeros((1, 6)))
    hover = tiltquad.inputs_to_command(tiltquad.hover_inputs(PARAMS), PARAMS)
    np.testing.assert_allclose(command[0], hover, rtol=1e-12, atol=1e-9)
    # Tilted by 0.4 rad about x: a = 0 still asks for m g world-up (in body axes) and no torque.
    Rx = spatial.rot_x(0.4)
    state = tiltquad.make_state(np.zeros(3), np.zeros(3), Rx, np.zeros(3), PARAMS)[None]
    force, torque = interface.body_wrench(state, np.zeros((1, 6)))
    np.testing.assert_allclose(force[0], PARAMS.mass * PARAMS.gravity * Rx.T @ [0, 0, 1], atol=1e-12)
    np.testing.assert_array_equal(torque, 0.0)
    a = np.array([[0.2, -0.4, 0.6, 1.0, -0.5, 2.0]])  # 2.0 is clipped to 1
    force, torque = interface.body_wrench(state, a)
    expected = PARAMS.mass * PARAMS.gravity * (Rx.T @ [0, 0, 1] + FORCE_SCALE * a[0, :3])
    np.testing.assert_allclose(force[0], expected, atol=1e-12)
    np.testing.assert_allclose(torque[0], TORQUE_SCALE * np.array([1.0, -0.5, 1.0]))


@pytest.mark.parametrize("control_hz", [100.0, 25.0])
@pytest.mark.parametrize("frame", ["world", "setpoint"])
def test_pd_law_through_the_wrench_holds_the_tilted_hover(control_hz, frame):
    """A PD wrench law (position gains 4, 3 s⁻²; attitude 60, 12 s⁻² times the inertia) holds the random tilted
    setpoints: the interface compensates gravity and allocates a wrench the vehicle realises."""
    env = gym.make(HOVER, control_hz=control_hz, max_episode_steps=int(10 * control_hz), action_interface="wrench",
                   observation_frame=frame)  # fmt: skip
    lay = env.unwrapped.observation_layout
    p = env.unwrapped.sim.params
    J = np.diag([p.inertia_xx, p.inertia_yy, p.inertia_zz])
    for seed in (10000, 10001, 10002):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            e, ev = obs[lay["position_error"]], obs[lay["velocity_error"]]
            R = obs[lay["rotation"]].reshape(3, 3)  # in the setpoint frame R_dᵀR, whose errors e, ev it turns too
            accel = -4.0 * e - 3.0 * ev
            a_force = R.T @ accel / p.gravity / FORCE_SCALE
            torque = J @ (60.0 * obs[lay["attitude_error"]] - 12.0 * obs[lay["body_rates"]])
            obs, _, terminated, truncated, info = env.step(np.concatenate([a_force, torque / TORQUE_SCALE]))
            assert not terminated, info["termination_reason"]
            done = truncated
        assert info["position_error"] < 1e-5 and info["attitude_error"] < 1e-6


@pytest.mark.parametrize("disturbances", [None, "wind", "noise", "delay"])
def test_setpoint_frame_is_the_world_observation_turned_by_the_setpoint_attitude(disturbances):
    """On the fused step and on the disturbed one, whose observations may be noisy or delayed."""
    world = gym.make(HOVER, disturbances=disturbances, **WRENCH)
    turned = gym.make(HOVER, disturbances=disturbances, **SETPOINT)
    lay = world.unwrapped.observation_layout
    rng = np.random.default_rng(1)
    ow, _ = world.reset(seed=7)
    ot, _ = turned.reset(seed=7)
    for _ in range(20):
        Rd = ow[lay["ref_rotation"]].reshape(3, 3).astype(float)
        assert not np.allclose(Rd, np.eye(3), atol=1e-2)  # a tilted setpoint: the check below is not trivial
        for key in ("position_error", "velocity_error", "ref_position", "ref_velocity"):
            np.testing.assert_allclose(ot[lay[key]], Rd.T @ ow[lay[key]], rtol=1e-6, atol=1e-6)
        R = ow[lay["rotation"]].reshape(3, 3).astype(float)
        np.testing.assert_allclose(ot[lay["rotation"]].reshape(3, 3), Rd.T @ R, atol=1e-6)
        np.testing.assert_array_equal(ot[lay["ref_rotation"]], np.eye(3).ravel())
        for key in ("attitude_error", "body_rates", "tilt_angles"):  # body-axes blocks are unchanged
            np.testing.assert_array_equal(ot[lay[key]], ow[lay[key]])
        a = rng.uniform(-0.3, 0.3, 6).astype(np.float32)
        ow, rw, *_ = world.step(a)
        ot, rt, *_ = turned.step(a)
        assert rt == rw  # the same physics and reward: only the observation's coordinates differ


def test_setpoint_frame_saturated_error_is_that_of_the_turned_error():
    env = gym.make(HOVER, position_error_limit=0.25, **SETPOINT)
    lay = env.unwrapped.observation_layout
    obs, _ = env.reset(seed=3)
    e = obs[lay["position_error"]].astype(float)
    np.testing.assert_allclose(obs[lay["position_error_saturated"]], 0.25 * e / np.linalg.norm(e), rtol=1e-6)


def test_wrench_envs_have_six_actions_and_pass_the_api_checkers():
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    for kwargs in (WRENCH, SETPOINT):
        env = gym.make(HOVER, **kwargs)
        assert env.action_space.shape == (6,)
        np.testing.assert_array_equal(env.unwrapped.sim.trim_action, np.zeros(6))
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped, skip_render_check=True)
            sb3_check_env(gym.make(HOVER, **kwargs).unwrapped, warn=True)
        venv = gym.make_vec(HOVER, num_envs=3, vectorization_mode="vector_entry_point", **kwargs)
        assert venv.single_action_space.shape == (6,) and venv.action_space.shape == (3, 6)
    # The actuator map stays the vehicle's (what a classical controller and the reward's effort terms use).
    assert gym.make(HOVER, **WRENCH).unwrapped.command_to_action(np.zeros(8)).shape == (8,)


def test_vector_rows_equal_single_envs_with_the_wrench():
    venv = gym.make_vec(HOVER, num_envs=2, vectorization_mode="vector_entry_point", **SETPOINT)
    singles = [gym.make(HOVER, **SETPOINT) for _ in range(2)]
    vo, _ = venv.reset(seed=[5, 6])
    so = [env.reset(seed=s)[0] for env, s in zip(singles, (5, 6), strict=True)]
    rng = np.random.default_rng(2)
    for _ in range(30):
        np.testing.assert_array_equal(vo, np.stack(so))
        a = rng.uniform(-1, 1, (2, 6)).astype(np.float32)
        vo, vr, *_ = venv.step(a)
        steps = [env.step(a[i]) for i, env in enumerate(singles)]
        so = [s[0] for s in steps]
        np.testing.assert_array_equal(vr, [s[1] for s in steps])


def test_bad_interface_arguments_and_actions_raise():
    with pytest.raises(
        ValueError, match=r"action_interface must be one of \['vehicle', 'wrench', 'wrench_prioritised'\]"
    ):
        gym.make(HOVER, action_interface="thrust")
    with pytest.raises(ValueError, match=r"action_interface must be one of \['vehicle'\] for Hexacopter"):
        gym.make("rwvtol/Hexacopter-Hover-v1", action_interface="wrench")
    with pytest.raises(ValueError, match=r"observation_frame must be one of \['world', 'setpoint'\]"):
        gym.make(HOVER, **WRENCH, observation_frame="body")
    with pytest.raises(ValueError, match="observation_frame='setpoint' .* needs an action_interface"):
        gym.make(HOVER, observation_frame="setpoint")
    env = gym.make(HOVER, **WRENCH)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(6,\)"):
        env.step(np.zeros(8))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0, 0, np.nan, 0, 0, 0]))
    venv = gym.make_vec(HOVER, num_envs=2, vectorization_mode="vector_entry_point", **WRENCH)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.array([[0, 0, 0, 0, 0, np.inf], [0] * 6]))
    turned = gym.make(HOVER, **SETPOINT)
    obs, _ = turned.reset(seed=0)
    with pytest.raises(ValueError, match="decode_observation needs world-frame observations"):
        turned.unwrapped.decode_observation(obs)


def test_harness_scores_the_six_dimensional_actions_against_a_zero_trim():
    class Constant:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.tile([0.1, 0.0, 0.0, 0.0, 0.0, 0.0], (len(obs), 1)).astype(np.float32), None

    metrics = evaluation.evaluate(Constant(), HOVER, seeds=[10000, 10001], env_kwargs=WRENCH)
    for m in metrics:
        assert m.control_effort == pytest.approx(0.1**2 / 6)
        # The first action against the trim 0, then no change: one 0.1² over length × 6 entries.
        assert m.control_smoothness == pytest.approx(0.1**2 / 6 / m.length)
