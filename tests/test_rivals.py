"""The fair classical rivals (baselines.rivals): trims, closed loops, disturbance rejection, integral resets.

Figures in the tests were measured on this code (100 Hz control, 1 kHz RK4, the envs' default airframes) and
are asserted with a margin of about 3-10x.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import rwvtol_gym
from baselines import make_baseline, make_rival, rival_class
from baselines.rivals import helicopter as heli_lqi
from baselines.rivals import hexacopter as hexa_geo
from baselines.rivals import tiltquad as tq_pid
from baselines.rivals.geometric import PositionGains, lee_attitude_error
from baselines.rivals.integral import cubic_gains, integrate_clamped
from rwvtol_gym.evaluation import evaluate
from rwvtol_gym.spatial import attitude_error, euler_zyx_to_rot
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import helicopter, hexacopter, tiltquad

VEHICLES = ("Helicopter", "Hexacopter", "TiltQuad")


def _env_id(vehicle: str, task: str) -> str:
    return f"rwvtol/{vehicle}-{task}-v{rwvtol_gym.VERSIONS[vehicle]}"


# ----- design ------------------------------------------------------------------------------------------------
def test_cubic_gains_place_the_poles():
    poles = np.array([-1.0, -2.0 + 1.0j, -2.0 - 1.0j])
    kd, kp, ki = cubic_gains(poles)
    np.testing.assert_allclose(np.sort_complex(np.roots([1.0, kd, kp, ki])), np.sort_complex(poles), atol=1e-12)
    with pytest.raises(ValueError, match="negative real part"):
        cubic_gains([-1.0, -2.0, 0.5])


def test_integrator_clamps():
    xi = integrate_clamped(np.zeros((2, 2)), np.array([[10.0, -10.0], [1.0, 0.0]]), 0.1, np.array([0.5, 2.0]))
    np.testing.assert_array_equal(xi, [[0.5, -1.0], [0.1, 0.0]])


def test_lqi_closed_loop_poles_are_stable_and_integral_limits_finite():
    params = helicopter.PRESETS["xcell60"]
    gains = heli_lqi.design_gains(params, 0.01)
    poles = heli_lqi.closed_loop_poles(params, gains)
    for ch, p in poles.items():
        assert np.all(p.real < -0.5), (ch, p)  # measured: slowest -0.70 (x, y), -0.86 (z), -1.01 (psi)
    assert np.all(np.isfinite(gains.limits)) and np.all(gains.limits > 0.0)


def test_geometric_position_gains_place_the_poles():
    gains = PositionGains.from_poles(2.0, 0.9, -1.0)
    expected = np.append(np.roots([1.0, 3.6, 4.0]), -1.0)
    np.testing.assert_allclose(np.sort_complex(gains.poles()), np.sort_complex(expected), atol=1e-9)


def test_lee_attitude_error_is_rotation_vector_from_desired():
    R_d = euler_zyx_to_rot(np.array([0.1, -0.2, 0.3]))
    R = R_d @ euler_zyx_to_rot(np.array([1e-4, 0.0, 0.0]))
    np.testing.assert_allclose(lee_attitude_error(R, R_d), [1e-4, 0.0, 0.0], atol=1e-11)
    np.testing.assert_array_equal(lee_attitude_error(R, R_d), -attitude_error(R, R_d))


# ----- (a) trims -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("preset", ["xcell60", "report"])
def test_helicopter_lqi_trim(preset):
    p = helicopter.PRESETS[preset]
    state = helicopter.hover_state(p, np.array([0.3, -0.2, 1.0]))
    ref = Reference.setpoint(np.array([0.3, -0.2, 1.0]), helicopter.hover_rotation(p))
    inputs = heli_lqi.lqi_law(state, np.zeros(4), ref, p, heli_lqi.design_gains(p, 0.01))
    np.testing.assert_allclose(inputs, helicopter.hover_inputs(p), rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("preset", ["firefly", "report"])
def test_hexacopter_geometric_trim(preset):
    p = hexacopter.PRESETS[preset]
    ref = Reference.setpoint(np.array([1.0, 2.0, 3.0]))
    gains = hexa_geo.PositionGains.from_poles(**hexa_geo.POSITION_POLES)
    k_R = np.full(3, 0.1)
    speeds = hexa_geo.geometric_law(ref.position, np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3), ref, p, gains,
                                    k_R, k_R)  # fmt: skip
    np.testing.assert_allclose(speeds, hexacopter.hover_rotor_speed(p), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("preset", ["realistic", "report"])
def test_tiltquad_pid_trim(preset):
    p = tiltquad.PRESETS[preset]
    ref = Reference.setpoint(np.array([0.5, 0.0, 2.0]))
    state = tiltquad.hover_state(p, ref.position)
    gains = PositionGains.from_poles(**tq_pid.POSITION_POLES)
    inputs = tq_pid.pid_law(state, np.zeros(6), ref, p, gains, tq_pid.attitude_gains(p), 0.01)
    expected = tiltquad.hover_inputs(p)
    np.testing.assert_allclose(inputs[4:], expected[4:], atol=1e-9)
    np.testing.assert_allclose(inputs[:4] / p.hover_w, expected[:4] / p.hover_w, atol=1e-9)  # w in units of w_h


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_policy_trim_action_through_the_env(vehicle):
    """Through the observation (float32) and command_to_action: the trim action, to float32 resolution."""
    env = gym.make(_env_id(vehicle, "Hover"))
    sim = env.unwrapped.sim
    params = env.unwrapped.params
    env.reset(seed=0, options={"initial_state": sim.vehicle.hover_state(params)})
    R_trim = helicopter.hover_rotation(params) if vehicle == "Helicopter" else np.eye(3)
    # An explicit hover setpoint (the TiltQuad's Hover setpoints are tilted at random), so the error is zero.
    obs = sim.observe(Reference.setpoint(np.zeros((1, 3)), R_trim[None]))[0]
    action, _ = make_rival(env).predict(obs, episode_start=np.array([True]))
    np.testing.assert_allclose(action, sim.trim_action, atol=1e-5)


# ----- (b) closed-loop convergence ------------------------------------------------------------------------------
#: Largest final error (mean over the last second: position m, attitude rad) over reset seeds 0-3 of the Hover
#: and Track envs, and from the task's nominal state (the report's initial condition for Hexacopter and
#: TiltQuad Track). Measured: Helicopter Hover 4.8e-3 m / 2.5e-4 rad, Track 4.6e-3 m / 0.0201 rad (the circle
#: needs a 0.02 rad tilt from the level-trim R_d); Hexacopter Hover 2.0e-4 / 4.4e-5, Track 1.1e-3 / 3.6e-5;
#: TiltQuad Hover 3.8e-5 / 6.5e-7, Track 1.6e-3 / 1.1e-3.
CONVERGENCE = {
    ("Helicopter", "Hover"): (0.02, 0.002),
    ("Helicopter", "Track"): (0.02, 0.025),
    ("Hexacopter", "Hover"): (0.002, 0.001),
    ("Hexacopter", "Track"): (0.005, 0.001),
    ("TiltQuad", "Hover"): (0.001, 0.001),
    ("TiltQuad", "Track"): (0.005, 0.005),
}


@pytest.mark.parametrize(("vehicle", "task"), list(CONVERGENCE))
def test_rival_converges_on_the_nominal_model(vehicle, task):
    env_id = _env_id(vehicle, task)
    policy = make_rival(gym.make(env_id))
    metrics = evaluate(policy, env_id, [0, 1, 2, 3]) + evaluate(
        policy, env_id, [0], reset_options={"initial_state": "nominal"}
    )
    pos, att = CONVERGENCE[(vehicle, task)]
    for m in metrics:
        assert not m.failed, m
        assert m.final_position_error < pos, m
        assert m.final_attitude_error < att, m


# ----- (c) constant disturbance: zero steady-state error ---------------------------------------------------------
#: A constant wind from a fixed heading: a constant drag force at hover (Hexacopter, TiltQuad: ½ρC_dA w² ≈ 0.28 N;
#: Helicopter: Q·w ≈ 9.6 N, 1 m/s, within its flapping authority, see baselines.rivals.helicopter).
#: Measured final position errors from the nominal state, report vs rival: Helicopter 2.70 m vs 3.1e-3 m,
#: Hexacopter 0.0459 m vs 4.3e-7 m, TiltQuad 0.0525 m vs 1.2e-7 m.
WIND = {"Helicopter": (1.0, 0.0, 0.0), "Hexacopter": (3.0, 0.0, 0.0), "TiltQuad": (3.0, 0.0, 0.0)}


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_rival_rejects_constant_force_with_zero_steady_state_error(vehicle):
    env_id = _env_id(vehicle, "Hover")
    kwargs = {"disturbances": {"wind": WIND[vehicle]}}
    final = {}
    for name, make in (("report", make_baseline), ("rival", make_rival)):
        (m,) = evaluate(make(gym.make(env_id)), env_id, [0], env_kwargs=kwargs,
                        reset_options={"initial_state": "nominal"})  # fmt: skip
        assert not m.failed, (name, m)
        final[name] = m.final_position_error
    assert final["report"] > 0.03  # the report's laws keep a steady offset
    assert final["rival"] < 0.01
    assert final["rival"] < 0.02 * final["report"]


# ----- (d) the integral state resets at episode start ---------------------------------------------------------
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_integral_resets_at_episode_start(vehicle):
    env_id = _env_id(vehicle, "Hover")
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    obs, _ = envs.reset(seed=[3, 4])
    policy = make_rival(gym.make(env_id))
    start = np.ones(2, dtype=bool)
    for _ in range(20):
        action, _ = policy.predict(obs, episode_start=start)
        start = np.zeros(2, dtype=bool)
        obs, *_ = envs.step(action)
    before = policy.integral.copy()
    assert np.all(np.any(before != 0.0, axis=1))
    action, _ = policy.predict(obs, episode_start=np.array([True, False]))
    fresh = make_rival(gym.make(env_id))
    fresh_action, _ = fresh.predict(obs[:1], episode_start=np.array([True]))
    # Row 0 restarted from ξ = 0: the same command and ξ as a new controller on the same observation.
    np.testing.assert_array_equal(action[0], fresh_action[0])
    np.testing.assert_array_equal(policy.integral[0], fresh.integral[0])
    # Row 1 kept integrating.
    assert not np.allclose(policy.integral[1], fresh.integral[0])
    envs.close()


# ----- registry --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", rwvtol_gym.ENV_IDS)
def test_make_rival_builds_the_vehicles_controller(env_id):
    vehicle = env_id.split("/")[1].split("-")[0]
    policy = make_rival(gym.make(env_id))
    assert type(policy) is rival_class(vehicle)
    assert policy.vehicle == vehicle


def test_rival_class_rejects_unknown_vehicle():
    with pytest.raises(ValueError, match="vehicle must be"):
        rival_class("Blimp")
    with pytest.raises(ValueError, match="is the Hexacopter controller"):
        hexa_geo.HexacopterGeometric(gym.make(_env_id("TiltQuad", "Hover")))
