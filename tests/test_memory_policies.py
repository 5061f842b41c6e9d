"""Policies with memory: an observation history (frame stack) and RecurrentPPO's LSTM, through the one harness."""

import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

from rwvtol_gym.envs.sb3 import make_sb3_vec_env
from rwvtol_gym.evaluation import evaluate
from rwvtol_gym.history import HistoryState, stack_observations
from rwvtol_gym.training import AgentPolicy

ENV = "rwvtol/Hexacopter-Hover-v1"
OBS, K = 51, 3


def _stats(rng):
    """Normalisation statistics far from the identity, so that a missed normalisation shows."""
    rms = RunningMeanStd(shape=(OBS,))
    rms.mean, rms.var = rng.normal(size=OBS), rng.uniform(0.5, 4.0, size=OBS)
    return rms


def _agent(algo, frame_stack, rng, n_envs=3):
    """An untrained agent (its actions are a deterministic function of its inputs: enough for memory)."""
    from sb3_contrib import RecurrentPPO

    venv = VecNormalize(make_sb3_vec_env(ENV, n_envs, seed=0), training=False, norm_reward=False)
    venv.obs_rms = _stats(rng)
    if frame_stack > 1:
        venv = VecFrameStack(venv, frame_stack)
    if algo == "recurrentppo":
        model = RecurrentPPO("MlpLstmPolicy", venv, policy_kwargs={"lstm_hidden_size": 8, "net_arch": [16]})
    else:
        model = PPO("MlpPolicy", venv, policy_kwargs={"net_arch": [16]})
    norm = venv.venv if frame_stack > 1 else venv
    return AgentPolicy(model, norm.obs_rms, norm.clip_obs, norm.epsilon, frame_stack=frame_stack), venv


def test_stack_is_sb3s_zero_padded_history():
    obs = np.arange(6, dtype=np.float32).reshape(2, 3)
    fresh = stack_observations(None, obs, None, n_stack=3)
    np.testing.assert_array_equal(fresh, [[0, 0, 0, 0, 0, 0, 0, 1, 2], [0, 0, 0, 0, 0, 0, 3, 4, 5]])
    nxt = stack_observations(fresh, obs + 10, np.array([False, True]), n_stack=3)
    np.testing.assert_array_equal(nxt, [[0, 0, 0, 0, 1, 2, 10, 11, 12], [0, 0, 0, 0, 0, 0, 13, 14, 15]])
    assert fresh[0, -1] == 2  # the caller's state is not modified
    with pytest.raises(ValueError, match="another batch"):
        stack_observations(fresh, obs[:1], None, n_stack=3)


@pytest.mark.parametrize(("algo", "frame_stack"), [("ppo", K), ("recurrentppo", 1), ("recurrentppo", K)])
def test_memory_resets_at_episode_start(algo, frame_stack):
    """A row restarted mid-batch acts, from then on, bit for bit as the same row of a fresh policy."""
    rng = np.random.default_rng(0)
    agent, venv = _agent(algo, frame_stack, rng)
    venv.close()
    steps, restart = 8, 4
    observations = rng.normal(size=(steps, 3, OBS)).astype(np.float32)
    state = restarted = None
    for t in range(steps):
        starts = np.array([t == 0, t in (0, restart), t == 0])
        action, state = agent.predict(observations[t], state, starts)
        if t >= restart:
            fresh_starts = np.full(3, t == restart)
            fresh_action, restarted = agent.predict(observations[t], restarted, fresh_starts)
            np.testing.assert_array_equal(action[1], fresh_action[1])
            if t == restart:
                # the rows that go on remember: their actions are not those of a fresh start
                assert not np.array_equal(action[0], fresh_action[0])


def test_frame_stacked_agent_acts_as_the_model_inside_vecframestack():
    """``AgentPolicy.predict`` on raw observations = the SB3 model on VecFrameStack(VecNormalize) observations,
    across episode ends (time limit 5 steps, SB3's same-step autoreset)."""
    rng = np.random.default_rng(1)
    agent, _ = _agent("ppo", K, rng)
    norm = VecNormalize(make_sb3_vec_env(ENV, 3, seed=5, max_episode_steps=5), training=False, norm_reward=False)
    norm.obs_rms = agent.obs_rms
    venv = VecFrameStack(norm, K)
    stacked = venv.reset()
    state, starts = None, np.ones(3, dtype=bool)
    ended = 0
    for _ in range(12):
        inside, _ = agent.model.predict(stacked, deterministic=True)
        outside, state = agent.predict(norm.get_original_obs(), state, starts)
        np.testing.assert_array_equal(outside, inside)
        np.testing.assert_array_equal(state.observations, stacked)
        stacked, _, done, _ = venv.step(rng.uniform(-0.2, 0.2, size=(3, venv.action_space.shape[0])))
        starts, ended = done, ended + int(done.sum())
    venv.close()
    assert ended == 6  # two episode ends per row were crossed


class Spy:
    """A policy that records what the harness passes; it cuts row 0's rotors (a crash long before the others)."""

    def __init__(self):
        self.calls = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.calls.append((state, np.array(episode_start)))
        action = np.zeros((len(observation), 6), np.float32)
        action[0] = -1.0
        return action, len(self.calls)


def test_harness_carries_state_and_flags_each_rows_episode_start():
    spy = Spy()
    metrics = evaluate(spy, ENV, [0, 1, 2], env_kwargs={"max_episode_steps": 150})
    assert metrics[0].failed and not metrics[1].failed
    states = [s for s, _ in spy.calls]
    assert states == [None, *range(1, len(spy.calls))]  # every returned state came back
    starts = np.array([s for _, s in spy.calls])
    assert starts[0].all() and not starts[1:, 1:].any()
    # row 0 ended after its K-th action; step K+1 reset it, so the (K+2)-th call is its new episode's first
    (again,) = np.flatnonzero(starts[1:, 0]) + 1
    assert again == metrics[0].length + 1


@pytest.mark.parametrize(("algo", "frame_stack"), [("ppo", K), ("recurrentppo", 1)])
def test_harness_gives_a_memory_policy_identical_episodes(algo, frame_stack):
    agent, venv = _agent(algo, frame_stack, np.random.default_rng(2))
    venv.close()
    kwargs = {"max_episode_steps": 60}
    first = evaluate(agent, ENV, [3, 4], env_kwargs=kwargs)
    assert evaluate(agent, ENV, [3, 4], env_kwargs=kwargs) == first
    # each row's episode is its own: alone in the batch it is the same
    assert evaluate(agent, ENV, [4], env_kwargs=kwargs)[0].rms_position_error == pytest.approx(
        first[1].rms_position_error, rel=1e-5
    )


def test_history_state_round_trips_as_a_tuple():
    agent, venv = _agent("ppo", K, np.random.default_rng(3))
    venv.close()
    obs = np.zeros((2, OBS), np.float32)
    _, state = agent.predict(obs, None, np.ones(2, bool))
    assert isinstance(state, HistoryState) and state.observations.shape == (2, K * OBS)
    action, _ = agent.predict(obs[0], None, [True])  # one observation, not a batch
    assert action.shape == (6,)
    with pytest.raises(ValueError, match="shape"):
        agent.predict(np.zeros((2, K * OBS), np.float32))
