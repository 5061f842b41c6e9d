"""Each baseline policy, built with ``from_env``, flies its env through the one evaluation harness.

20 seeded episodes per env from the documented initial-state ranges; the figures are in the issue note and
the README's benchmark table.
"""

import gymnasium as gym
import numpy as np
import pytest

import rwvtol_gym
from baselines import make_baseline
from rwvtol_gym.evaluation import aggregate, evaluate

SEEDS = list(range(100, 120))


@pytest.mark.parametrize("env_id", rwvtol_gym.ENV_IDS)
def test_baseline_succeeds_on_its_env(env_id):
    policy = make_baseline(gym.make(env_id))
    agg = aggregate(evaluate(policy, env_id, SEEDS))
    assert agg["failure_rate"] == 0.0
    assert agg["success_rate"] >= 0.95
    # hover is held far inside the success threshold (0.1 m); tracking keeps a small lag
    limit = 0.01 if env_id.endswith("Hover-v0") else 0.06
    assert agg["final_position_error"]["mean"] < limit


def test_baseline_predict_single_and_batched_agree_and_reset_on_episode_start():
    env = gym.make("rwvtol/TiltQuad-Track-v0")
    policy = make_baseline(env)
    obs, _ = env.reset(seed=0)
    batch, _ = policy.predict(np.stack([obs, obs]), episode_start=np.array([True, True]))
    single, state = policy.predict(obs, episode_start=np.array([True]))
    assert state is None and single.shape == env.action_space.shape
    np.testing.assert_allclose(batch[0], single, atol=1e-6)
    np.testing.assert_allclose(batch[1], single, atol=1e-6)
    # the DFL integrates w: without a reset the next call differs, after episode_start it repeats
    again, _ = policy.predict(obs, episode_start=np.array([False]))
    assert not np.allclose(again, single, atol=1e-7, rtol=0)
    fresh, _ = policy.predict(obs, episode_start=np.array([True]))
    np.testing.assert_allclose(fresh, single, atol=1e-6)


VEHICLE_IDS = ["rwvtol/Helicopter-Hover-v0", "rwvtol/Hexacopter-Hover-v1", "rwvtol/TiltQuad-Track-v0"]


@pytest.mark.parametrize("env_id", VEHICLE_IDS)
def test_from_env_rejects_another_vehicles_env(env_id):
    from baselines import baseline_class

    env = gym.make(env_id)
    own = env.unwrapped.vehicle_spec.name
    for vehicle in ("Helicopter", "Hexacopter", "TiltQuad"):
        if vehicle != own:
            with pytest.raises(ValueError, match=f"{vehicle} controller; env is a {own} env"):
                baseline_class(vehicle).from_env(env)
    vec = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    assert make_baseline(vec).vehicle == own  # a VectorEnv says its vehicle too


def test_predict_rejects_another_envs_observation_width():
    """A (45, 51) batch of Hexacopter observations must not be re-cut into 51 Helicopter observations."""
    policy = make_baseline(gym.make("rwvtol/Helicopter-Hover-v0"))
    hexa = gym.make_vec("rwvtol/Hexacopter-Hover-v1", num_envs=45, vectorization_mode="vector_entry_point")
    obs, _ = hexa.reset(seed=0)
    assert obs.shape == (45, 51)
    with pytest.raises(ValueError, match=r"\(45,\) or \(N, 45\).*\(45, 51\)"):
        policy.predict(obs)
    with pytest.raises(ValueError, match="observation"):
        policy.predict(obs[0])
    with pytest.raises(ValueError, match="episode_start"):
        policy.predict(np.zeros((2, 45), np.float32), episode_start=np.array([True, False, True]))


@pytest.mark.parametrize("env_id", VEHICLE_IDS)
def test_non_finite_observation_raises_and_leaves_the_controller_state(env_id):
    """One NaN observation used to poison the TiltQuad DFL (its integrated w) until the next episode_start."""
    env = gym.make(env_id)
    policy, twin = make_baseline(env), make_baseline(env)
    obs, _ = env.reset(seed=0)
    for p in (policy, twin):
        p.predict(obs, episode_start=np.array([True]))
        p.predict(obs, episode_start=np.array([False]))
    before = np.copy(policy._ctrl_state)
    for bad_value in (np.nan, np.inf):
        bad = obs.copy()
        bad[0] = bad_value
        with pytest.raises(ValueError, match="finite"):
            policy.predict(bad, episode_start=np.array([False]))
        with pytest.raises(ValueError, match="finite"):
            policy.predict(np.stack([obs, bad]))  # another batch size would reset the state first
    with pytest.raises(ValueError, match="real"):
        policy.predict(obs + 1j)
    np.testing.assert_array_equal(policy._ctrl_state, before)
    a, _ = policy.predict(obs, episode_start=np.array([False]))
    b, _ = twin.predict(obs, episode_start=np.array([False]))
    np.testing.assert_array_equal(a, b)  # as if the rejected calls never happened
    assert np.all(np.isfinite(policy._ctrl_state))
