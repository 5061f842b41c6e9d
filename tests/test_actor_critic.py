"""The asymmetric actor-critic (rwvtol_gym.actor_critic) and its recipe key ``policy_kwargs.actor_hidden``."""

import numpy as np
import pytest
import torch
import yaml
from gymnasium import spaces

from rwvtol_gym.actor_critic import PrivilegedCriticPolicy
from rwvtol_gym.training import TrainConfig, load_agent, train

ENV = "rwvtol/TiltQuad-Hover-v0"


def make_policy(hidden, width=10):
    space = spaces.Box(-1.0, 1.0, shape=(width,), dtype=np.float32)
    action = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    return PrivilegedCriticPolicy(space, action, lambda _: 1e-3, actor_hidden=hidden, net_arch=[8, 8])


def test_the_actor_ignores_its_hidden_columns_and_the_critic_does_not():
    torch.manual_seed(0)
    policy = make_policy([1, 4])
    obs = torch.randn(5, 10)
    moved = obs.clone()
    moved[:, [1, 4]] += 3.0
    with torch.no_grad():
        mean = policy.get_distribution(obs).distribution.mean
        np.testing.assert_array_equal(mean, policy.get_distribution(moved).distribution.mean)
        actions, values, _ = policy(obs, deterministic=True)
        moved_actions, moved_values, _ = policy(moved, deterministic=True)
        np.testing.assert_array_equal(actions, moved_actions)  # forward (rollouts) masks as predict does
        assert not torch.allclose(values, moved_values)  # the critic sees every column
        assert not torch.allclose(policy.predict_values(obs), policy.predict_values(moved))
        # a visible column moves the actor
        other = obs.clone()
        other[:, 0] += 3.0
        assert not torch.allclose(mean, policy.get_distribution(other).distribution.mean)
    # no gradient reaches the actor's weights on the hidden columns
    _, log_prob, _ = policy.evaluate_actions(obs, torch.zeros(5, 2))
    log_prob.sum().backward()
    first = policy.mlp_extractor.policy_net[0].weight.grad
    np.testing.assert_array_equal(first[:, [1, 4]], 0.0)
    assert torch.any(first[:, [0, 2, 3]] != 0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"actor_hidden": [10]}, "actor_hidden"),
        ({"actor_hidden": [2, 2]}, "actor_hidden"),
        ({"actor_hidden": [0], "share_features_extractor": True}, "share_features_extractor"),
    ],
)
def test_bad_policy_arguments_are_named(kwargs, match):
    space = spaces.Box(-1.0, 1.0, shape=(10,), dtype=np.float32)
    with pytest.raises(ValueError, match=match):
        PrivilegedCriticPolicy(space, spaces.Box(-1.0, 1.0, shape=(2,)), lambda _: 1e-3, **kwargs)


def tiny_config(tmp_path, algo="ppo", hidden=("position_error",), **extra):
    hp = {
        "n_envs": 4, "n_steps": 64, "batch_size": 64, "n_epochs": 1, "eval_freq": 256, "checkpoint_freq": 256,
        "policy_kwargs": {"net_arch": [16, 16], "actor_hidden": list(hidden)},
        "env_kwargs": {"position_error_limit": 0.5},
    } | extra  # fmt: skip
    if algo != "ppo":
        hp = {k: v for k, v in hp.items() if k not in ("n_steps", "n_epochs")}
    return TrainConfig(algo=algo, env_id=ENV, hyperparams=hp, timesteps=256, seed=0, n_envs=4,
                       out=tmp_path / "run", eval_episodes=2, progress_bar=False)  # fmt: skip


def test_a_recipe_names_the_hidden_blocks_and_the_agent_acts_without_them(tmp_path):
    train(tiny_config(tmp_path))
    out = tmp_path / "run"
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["hyperparams"]["policy_kwargs"]["actor_hidden"] == ["position_error"]  # the recipe, as written
    agent = load_agent(out)
    policy = agent.model.policy
    assert isinstance(policy, PrivilegedCriticPolicy) and policy.actor_hidden == [0, 1, 2]
    obs = np.random.default_rng(0).standard_normal((3, 52)).astype(np.float32)
    moved = obs.copy()
    moved[:, :3] += 2.0
    np.testing.assert_array_equal(agent.predict(obs)[0], agent.predict(moved)[0])


@pytest.mark.parametrize(
    ("algo", "hidden", "match"),
    [("ppo", ("no_such_block",), "position_error_saturated"), ("sac", ("position_error",), "algo ppo")],
)
def test_bad_actor_hidden_entries_are_named(tmp_path, algo, hidden, match):
    with pytest.raises(ValueError, match=match):
        train(tiny_config(tmp_path, algo=algo, hidden=hidden))
