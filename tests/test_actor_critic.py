"""The asymmetric actor-critic (rwvtol_gym.actor_critic) and its recipe key ``policy_kwargs.actor_hidden``."""

import numpy as np
import pytest
import torch
import yaml
from gymnasium import spaces

from rwvtol_gym.actor_critic import PrivilegedCriticPolicy, PrivilegedCriticTD3Policy
from rwvtol_gym.training import TrainConfig, load_agent, train

ENV = "rwvtol/TiltQuad-Hover-v0"


def make_policy(hidden, width=10, policy_class=PrivilegedCriticPolicy):
    space = spaces.Box(-1.0, 1.0, shape=(width,), dtype=np.float32)
    action = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    return policy_class(space, action, lambda _: 1e-3, actor_hidden=hidden, net_arch=[8, 8])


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


def test_the_td3_actors_ignore_their_hidden_columns_and_the_critics_do_not():
    torch.manual_seed(0)
    policy = make_policy([1, 4], policy_class=PrivilegedCriticTD3Policy)
    obs = torch.randn(5, 10)
    moved = obs.clone()
    moved[:, [1, 4]] += 3.0
    actions = torch.zeros(5, 2)
    with torch.no_grad():
        for actor in (policy.actor, policy.actor_target):
            np.testing.assert_array_equal(actor(obs), actor(moved))
        np.testing.assert_array_equal(policy(obs), policy(moved))  # predict acts through the masked actor
        for critic in (policy.critic, policy.critic_target):
            assert not torch.allclose(critic(obs, actions)[0], critic(moved, actions)[0])
        other = obs.clone()
        other[:, 0] += 3.0
        assert not torch.allclose(policy.actor(obs), policy.actor(other))  # a visible column moves the actor
    # the actor's loss sends no gradient to its weights on the hidden columns
    (-policy.critic.q1_forward(obs, policy.actor(obs)).mean()).backward()
    first = policy.actor.mu[0].weight.grad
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
@pytest.mark.parametrize("policy_class", [PrivilegedCriticPolicy, PrivilegedCriticTD3Policy])
def test_bad_policy_arguments_are_named(kwargs, match, policy_class):
    space = spaces.Box(-1.0, 1.0, shape=(10,), dtype=np.float32)
    with pytest.raises(ValueError, match=match):
        policy_class(space, spaces.Box(-1.0, 1.0, shape=(2,)), lambda _: 1e-3, **kwargs)


def tiny_config(tmp_path, algo="ppo", hidden=("position_error",), **extra):
    hp = {
        "n_envs": 4, "n_steps": 64, "batch_size": 64, "n_epochs": 1, "eval_freq": 256, "checkpoint_freq": 256,
        "policy_kwargs": {"net_arch": [16, 16], "actor_hidden": list(hidden)},
        "env_kwargs": {"position_error_limit": 0.5},
    } | extra  # fmt: skip
    if algo != "ppo":
        hp = {k: v for k, v in hp.items() if k not in ("n_steps", "n_epochs")} | {"learning_starts": 64}
    return TrainConfig(algo=algo, env_id=ENV, hyperparams=hp, timesteps=256, seed=0, n_envs=4,
                       out=tmp_path / "run", eval_episodes=2, progress_bar=False)  # fmt: skip


@pytest.mark.parametrize(
    ("algo", "policy_class", "extra"),
    [
        ("ppo", PrivilegedCriticPolicy, {}),
        # TD3 as its recipes train it: with the CAPS terms, whose actor calls go through the same mask
        ("td3", PrivilegedCriticTD3Policy, {"action_smoothness": {"temporal": 1.0, "spatial": 1.0, "sigma": 0.05}}),
    ],
)
def test_a_recipe_names_the_hidden_blocks_and_the_agent_acts_without_them(tmp_path, algo, policy_class, extra):
    train(tiny_config(tmp_path, algo=algo, **extra))
    out = tmp_path / "run"
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["hyperparams"]["policy_kwargs"]["actor_hidden"] == ["position_error"]  # the recipe, as written
    agent = load_agent(out)
    policy = agent.model.policy
    assert isinstance(policy, policy_class) and policy.actor_hidden == [0, 1, 2]
    obs = np.random.default_rng(0).standard_normal((3, 52)).astype(np.float32)
    moved = obs.copy()
    moved[:, :3] += 2.0
    np.testing.assert_array_equal(agent.predict(obs)[0], agent.predict(moved)[0])


@pytest.mark.parametrize(
    ("algo", "hidden", "match"),
    [("ppo", ("no_such_block",), "position_error_saturated"), ("sac", ("position_error",), "algo ppo or td3")],
)
def test_bad_actor_hidden_entries_are_named(tmp_path, algo, hidden, match):
    with pytest.raises(ValueError, match=match):
        train(tiny_config(tmp_path, algo=algo, hidden=hidden))


def test_the_policy_class_name_of_a_run_follows_its_algorithm():
    from rwvtol_gym.training import policy_class_name

    hidden = {"policy_kwargs": {"actor_hidden": ["position_error"]}}
    assert policy_class_name({"algo": "ppo", "hyperparams": hidden}) == "PrivilegedCriticPolicy"
    assert policy_class_name({"algo": "td3", "hyperparams": hidden}) == "PrivilegedCriticTD3Policy"
    assert policy_class_name({"algo": "td3", "policy": "MlpPolicy", "hyperparams": {}}) == "MlpPolicy"
