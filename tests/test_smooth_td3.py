"""TD3 with CAPS's smooth-action terms: SB3's update when they are off, smoother actors when they are on."""

import pytest
import torch as th
from stable_baselines3 import TD3

from rwvtol_gym.envs.sb3 import make_sb3_vec_env
from rwvtol_gym.smooth_td3 import ActionSmoothness, SmoothTD3

ENV = "rwvtol/Helicopter-Hover-v0"
SETTINGS = {"learning_starts": 64, "batch_size": 64, "gradient_steps": 2, "policy_kwargs": {"net_arch": [32, 32]}}


def _trained(cls, steps=640, **kwargs):
    model = cls("MlpPolicy", make_sb3_vec_env(ENV, n_envs=4, seed=0), seed=0, device="cpu", **SETTINGS, **kwargs)
    return model.learn(steps)


def _action_jump(model):
    """Mean ‖π(s) − π(s')‖ over replayed transitions: how far the actor's action moves in one step."""
    data = model.replay_buffer.sample(512)
    with th.no_grad():
        jump = model.actor(data.observations) - model.actor(data.next_observations)
    return th.linalg.vector_norm(jump, dim=1).mean().item()


def test_zero_weights_train_exactly_as_sb3_td3():
    # The copied update must be SB3's, bit for bit, once its own terms are off.
    plain = _trained(TD3)
    smooth = _trained(SmoothTD3, action_smoothness={"temporal": 0.0, "spatial": 0.0})
    for a, b in zip(plain.actor.parameters(), smooth.actor.parameters(), strict=True):
        assert th.equal(a, b)
    for a, b in zip(plain.critic.parameters(), smooth.critic.parameters(), strict=True):
        assert th.equal(a, b)


def test_the_temporal_term_makes_the_actor_smoother():
    rough = _trained(SmoothTD3, action_smoothness={"temporal": 0.0, "spatial": 0.0})
    smooth = _trained(SmoothTD3, action_smoothness={"temporal": 20.0, "spatial": 0.0})
    assert _action_jump(smooth) < 0.5 * _action_jump(rough)


def test_a_saved_model_loads_as_td3_and_resumes_as_smooth_td3(tmp_path):
    model = _trained(SmoothTD3, steps=128, action_smoothness={"temporal": 1.0, "spatial": 1.0, "sigma": 0.1})
    model.save(tmp_path / "model.zip")
    assert isinstance(TD3.load(tmp_path / "model.zip", device="cpu"), TD3)  # acting needs only TD3's policy
    again = SmoothTD3.load(tmp_path / "model.zip", device="cpu")
    assert again.action_smoothness == ActionSmoothness(temporal=1.0, spatial=1.0, sigma=0.1)


@pytest.mark.parametrize(
    ("raw", "match"),
    [
        ({"temporal": -1.0}, "action_smoothness.temporal must be >= 0"),
        ({"spatial": float("nan")}, "action_smoothness.spatial must be a finite number"),
        ({"sigma": 0.0}, "action_smoothness.sigma must be > 0"),
        ({"lambda": 1.0}, "a mapping of temporal, spatial and sigma"),
    ],
)
def test_bad_weights_name_the_parameter(raw, match):
    with pytest.raises(ValueError, match=match):
        ActionSmoothness.from_hyperparams(raw)


def test_a_recipe_gets_smooth_td3_and_other_algorithms_refuse_it(tmp_path):
    from rwvtol_gym.training import TrainConfig, train

    hp = {"n_envs": 2, **SETTINGS, "eval_freq": 10_000, "action_smoothness": {"temporal": 1.0, "spatial": 1.0}}
    quiet = {"eval_episodes": 0, "progress_bar": False}
    out = train(TrainConfig("td3", ENV, hp, timesteps=128, n_envs=2, out=tmp_path / "td3", **quiet))
    assert SmoothTD3.load(out / "model.zip", device="cpu").action_smoothness == ActionSmoothness()
    with pytest.raises(ValueError, match="action_smoothness .CAPS. needs algo td3"):
        train(TrainConfig("ppo", ENV, {"action_smoothness": {}}, timesteps=128, out=tmp_path / "ppo", **quiet))
