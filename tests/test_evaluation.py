"""The evaluation harness: known metrics on hand-built episodes, identical episodes for every policy."""

import math

import numpy as np
import pytest

from rwvtol_gym.evaluation import aggregate, episode_metrics, evaluate


def test_metrics_on_a_hand_built_episode():
    dt = 0.01
    K = 300
    pos = np.full(K, 0.2)
    pos[150:] = 0.05  # settles (below 0.1 m) after 1.5 s
    att = np.full(K, 0.03)
    actions = np.zeros((K, 2))
    actions[::2] = 0.5  # alternating 0.5 / 0: effort 0.125, change² 0.25 except the first step
    m = episode_metrics(7, np.ones(K), pos, att, actions, np.zeros(2), dt, "")
    assert m.episode_return == pytest.approx(K)
    assert m.rms_position_error == pytest.approx(math.sqrt(0.5 * 0.04 + 0.5 * 0.0025))
    assert m.final_position_error == pytest.approx(0.05)
    assert m.max_position_error == pytest.approx(0.2)
    assert m.rms_attitude_error == pytest.approx(0.03)
    assert m.settle_time == pytest.approx(1.5)
    assert m.control_effort == pytest.approx(0.125)
    assert m.control_smoothness == pytest.approx(0.25)
    assert m.success and not m.failed
    crashed = episode_metrics(8, np.ones(10), pos[:10], att[:10], actions[:10], np.zeros(2), dt, "tilt_limit")
    assert crashed.failed and not crashed.success and math.isnan(crashed.settle_time)


def test_aggregate_worst_tail():
    base = episode_metrics(0, np.ones(5), np.full(5, 0.01), np.zeros(5), np.zeros((5, 1)), np.zeros(1), 0.01, "")
    ms = [base.__class__(**{**base.__dict__, "seed": i, "rms_position_error": float(i)}) for i in range(20)]
    agg = aggregate(ms)
    assert agg["rms_position_error"]["mean"] == pytest.approx(9.5)
    assert agg["rms_position_error"]["worst10"] == pytest.approx((19 + 18) / 2)  # worst 10 % of 20 = 2
    assert agg["success_rate"] == 1.0 and agg["episodes"] == 20


class Recorder:
    """A policy that records its first observations and outputs a fixed action."""

    def __init__(self, action):
        self.first = None
        self.action = action

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if self.first is None:
            self.first = np.array(observation)
        return np.repeat(self.action[None], len(observation), axis=0), None


def test_two_policies_get_identical_initial_states():
    env_id = "rwvtol/TiltQuad-Hover-v0"
    a, b = Recorder(np.zeros(8, np.float32)), Recorder(np.full(8, 0.3, np.float32))
    ma = evaluate(a, env_id, [3, 4, 5])
    mb = evaluate(b, env_id, [3, 4, 5])
    np.testing.assert_array_equal(a.first, b.first)
    assert [m.seed for m in ma] == [3, 4, 5]
    assert ma[0].episode_return != mb[0].episode_return  # different policies, different outcomes
    # equals a single env reset with the same seed
    import gymnasium as gym

    obs, _ = gym.make(env_id).reset(seed=4)
    np.testing.assert_allclose(a.first[1], obs, atol=1e-6)


def test_bad_input():
    with pytest.raises(ValueError, match="unknown env id"):
        evaluate(Recorder(np.zeros(1)), "rwvtol/Nope-v0", [0])
    with pytest.raises(ValueError, match="seeds"):
        evaluate(Recorder(np.zeros(1)), "rwvtol/TiltQuad-Hover-v0", [])
