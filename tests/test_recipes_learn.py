"""A short run of a shipped recipe learns something: its return rises above a random policy's.

The full budgets take minutes to hours; these runs take each shipped Hexacopter-Hover recipe as it is (network,
reward, curriculum, n-step returns, observation history, randomised physics) with a budget a few percent of it,
and check that the agent's deterministic return on fixed harness episodes, on the env of its recipe, beats
uniformly random actions on the same episodes. Measured (returns over the 8 episodes below; the TD3, SAC and
PPO-DR times with three or four training runs sharing the machine): PPO after 100k steps -26.9 (random
actions -40.3; 18 s of training), TD3 after 50k steps -25.7 (-40.3; 357 s beside three other runs: its recipe
takes 8 gradient steps per batched step and CAPS's smooth-action terms), SAC after 50k steps -18.2 (-40.3;
115 s), PPO-DR after 100k steps -27.6 (-40.6 on its randomised episodes; 17 s), TD3-DR after 100k steps -0.2
(-40.6; about 4 minutes beside two training runs; after 50k steps it was still at -38.5, so it runs twice
TD3's budget). An agent that learned nothing stays at or below the random level.
"""

from pathlib import Path

import numpy as np
import pytest

from rwvtol_gym.evaluation import evaluate
from rwvtol_gym.training import TrainConfig, load_agent, load_hyperparams, train

ROOT = Path(__file__).resolve().parent.parent
ENV = "rwvtol/Hexacopter-Hover-v1"
SEEDS = list(range(10000, 10008))
MARGIN = 5.0  # return units; the measured gaps are 13.0 to 22.1


class UniformRandomPolicy:
    """Actions drawn uniformly from the action box, from a fixed seed."""

    def __init__(self, action_size: int, seed: int = 0) -> None:
        self.action_size, self.rng = action_size, np.random.default_rng(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.rng.uniform(-1.0, 1.0, (obs.shape[0], self.action_size)).astype(np.float32), None


def mean_return(policy, env_kwargs) -> float:
    return float(np.mean([m.episode_return for m in evaluate(policy, ENV, SEEDS, env_kwargs=env_kwargs)]))


@pytest.mark.parametrize(
    ("recipe", "algo", "steps"),
    [
        ("ppo", "ppo", 100_000),
        ("td3", "td3", 50_000),
        ("sac", "sac", 50_000),
        ("ppo-dr", "ppo", 100_000),
        ("td3-dr", "td3", 100_000),
    ],
)
def test_a_short_run_of_the_shipped_recipe_beats_random_actions(tmp_path, recipe, algo, steps):
    hp = load_hyperparams(ROOT / "agents" / "hyperparams" / f"{recipe}.yml", ENV, algo)
    hp.pop("select_best", None)
    hp |= {"eval_freq": 10**9, "checkpoint_freq": 10**9}  # no evaluations or checkpoints inside the short run
    cfg = TrainConfig(
        algo=algo, env_id=ENV, hyperparams=hp, timesteps=steps, n_envs=hp["n_envs"], out=tmp_path / "run",
        eval_episodes=0, progress_bar=False,
    )  # fmt: skip
    agent = load_agent(train(cfg))
    trained = mean_return(agent, agent.env_kwargs)
    random = mean_return(UniformRandomPolicy(agent.model.action_space.shape[0]), agent.env_kwargs)
    assert trained > random + MARGIN, f"{recipe}: return {trained:.1f} after {steps} steps, random actions {random:.1f}"
