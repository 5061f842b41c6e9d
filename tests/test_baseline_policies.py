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
