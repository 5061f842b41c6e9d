"""rl-baselines3-zoo compatibility: the generated configs, and its train, enjoy, record_video and --optimize.

The zoo runs are subprocesses with tiny budgets (a few hundred steps, two envs): they check that the scripts run
end to end on an rwvtol id with the shipped config, not what they learn.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from rwvtol_gym import ENV_IDS
from rwvtol_gym.training import load_hyperparams

ROOT = Path(__file__).resolve().parent.parent
ZOO_CONF = ROOT / "agents/hyperparams/zoo/ppo.yml"
# The Hexacopter-Hover recipe uses every conversion PPO needs: gSDE, a linear schedule, the curriculum
# callback, env kwargs.
ENV_ID = "rwvtol/Hexacopter-Hover-v1"
ENV_NAME = ENV_ID.replace("/", "-")  # the zoo's folder name of an id
# One torch thread: on a busy 2-core machine the default oversubscribes and a 2-trial study takes minutes.
ENV = os.environ | {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
# The recipe's env options that shape the observation, as zoo command-line entries (key:value).
OBSERVATION_KWARGS = [
    f"{k}:{v}"
    for k, v in (load_hyperparams(ROOT / "agents/hyperparams/ppo.yml", ENV_ID, "ppo").get("env_kwargs") or {}).items()
    if k in ("position_error_limit", "integral_observation")
]
TINY = ["-params", "n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:2"]


def zoo(*args: str, cwd: Path, module: str = "rl_zoo3.train") -> subprocess.CompletedProcess:
    r = subprocess.run(
        [sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=300, cwd=cwd, env=ENV
    )
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    return r


def test_committed_zoo_configs_are_the_generated_ones():
    from rwvtol_gym.zoo import write_hyperparams

    # Regenerate with `python -m rwvtol_gym.zoo write-hyperparams` after editing agents/hyperparams/*.yml.
    assert write_hyperparams(check=True) == []


def test_zoo_configs_cover_every_recipe_and_id():
    import yaml

    from rwvtol_gym.zoo import recipe_files

    for path in recipe_files():
        table = yaml.safe_load((ROOT / "agents/hyperparams/zoo" / path.name).read_text())
        assert list(table) == list(ENV_IDS), path
        for env_id in ENV_IDS:
            assert (
                table[env_id]["n_timesteps"] == load_hyperparams(path, env_id, path.stem.split("-")[0])["n_timesteps"]
            )


def test_to_zoo_conversions():
    from rwvtol_gym.zoo import to_zoo

    zoo_hp = to_zoo(
        {
            "learning_rate": "linear_0.0003",
            "normalize": {"norm_obs": True, "norm_reward": False},
            "policy_kwargs": {"net_arch": [64, 64], "activation_fn": "tanh"},
            "action_noise": {"type": "normal", "sigma": 0.1},
            "curriculum": {"start": 0.1, "until": 0.25},
            "eval_freq": 1000,
            "action_smoothness": {"temporal": 1.0},  # the zoo's TD3 has no CAPS terms: dropped
            "n_envs": 4,
        },
        "td3",
    )
    assert zoo_hp == {
        "learning_rate": "lin_0.0003",
        "normalize": "dict(norm_obs=True, norm_reward=False)",
        "policy_kwargs": "dict(net_arch=[64, 64], activation_fn=nn.Tanh)",
        "noise_type": "normal",
        "noise_std": 0.1,
        "callback": [{"rwvtol_gym.zoo.InitialStateCurriculum": {"start": 0.1, "until": 0.25}}],
        "n_envs": 4,
    }


def test_to_zoo_names_the_privileged_critic_policy_and_the_hidden_columns():
    from rwvtol_gym.zoo import PRIVILEGED_CRITIC, to_zoo

    hp = {
        "policy": "MlpPolicy",
        "policy_kwargs": {"net_arch": [64, 64], "actor_hidden": ["position_error"]},
        "env_kwargs": {"integral_observation": True, "position_error_limit": 0.5},
    }
    zoo_hp = to_zoo(hp, "ppo", "rwvtol/Hexacopter-Hover-v1")
    assert zoo_hp["policy"] == "rwvtol_gym.actor_critic.PrivilegedCriticPolicy"
    assert to_zoo(hp, "td3", "rwvtol/Hexacopter-Hover-v1")["policy"] == PRIVILEGED_CRITIC["td3"]
    with pytest.raises(ValueError, match="algo ppo or td3"):
        to_zoo(hp, "sac", "rwvtol/Hexacopter-Hover-v1")
    assert zoo_hp["policy_kwargs"] == "dict(net_arch=[64, 64], actor_hidden=[0, 1, 2])"
    assert hp["policy"] == "MlpPolicy"  # the caller's recipe is left as it was
    # the shorter training episodes become gym.make's max_episode_steps in the training env's kwargs
    assert to_zoo(hp | {"train_episode_steps": 500}, "ppo", "rwvtol/Hexacopter-Hover-v1")["env_kwargs"] == {
        "integral_observation": True, "position_error_limit": 0.5, "max_episode_steps": 500
    }  # fmt: skip
    with pytest.raises(ValueError, match="env id"):
        to_zoo(hp, "ppo")


def test_every_zoo_config_is_accepted_by_the_zoo(tmp_path):
    """The zoo's own preprocessing of each entry gives constructor arguments its algorithm accepts."""
    import argparse
    import inspect

    pytest.importorskip("rl_zoo3", reason="rl_zoo3 is in the zoo extra (and dev); CI installs it")
    from rl_zoo3 import ALGOS
    from rl_zoo3.exp_manager import ExperimentManager

    from rwvtol_gym.zoo import recipe_files

    for path in recipe_files():
        algo = path.stem.split("-")[0]
        accepted = set(inspect.signature(ALGOS[algo]).parameters)
        for env_id in ENV_IDS:
            conf = str(ROOT / "agents/hyperparams/zoo" / path.name)
            manager = ExperimentManager(argparse.Namespace(), algo, env_id, str(tmp_path), config=conf, verbose=0)
            hyperparams, _ = manager.read_hyperparameters()
            kwargs, _, callbacks, _ = manager._preprocess_hyperparams(hyperparams)
            kwargs = {k: v for k, v in kwargs.items() if k not in ("noise_type", "noise_std")}  # set up later
            assert set(kwargs) <= accepted, (path.name, env_id, set(kwargs) - accepted)
            assert len(callbacks) == ("curriculum" in load_hyperparams(path, env_id, algo)), (path.name, env_id)


@pytest.fixture(scope="module")
def zoo_run(tmp_path_factory):
    """A tiny zoo training run of ENV_ID with the shipped config: (log folder, the train script's output)."""
    pytest.importorskip("rl_zoo3", reason="rl_zoo3 is in the zoo extra (and dev); CI installs it")
    logs = tmp_path_factory.mktemp("zoo")
    r = zoo(
        "--algo", "ppo", "--env", ENV_ID, "--gym-packages", "rwvtol_gym", "--conf-file", str(ZOO_CONF),
        "-n", "512", "--log-folder", str(logs), "--eval-freq", "-1", "--seed", "0", *TINY, cwd=logs,
    )  # fmt: skip
    return logs, r.stdout


def test_rl_zoo3_train_runs(zoo_run):
    logs, stdout = zoo_run
    assert list(logs.glob(f"ppo/{ENV_NAME}_1/{ENV_NAME}.zip"))
    assert list(logs.glob(f"ppo/{ENV_NAME}_1/{ENV_NAME}/vecnormalize.pkl"))
    assert "initial_state_scale" in stdout  # the recipe's curriculum ran as a zoo callback


def test_rl_zoo3_enjoy_runs(zoo_run):
    logs, _ = zoo_run
    r = zoo("--algo", "ppo", "--env", ENV_ID, "--gym-packages", "rwvtol_gym", "-f", str(logs), "-n", "50",
            "--no-render", cwd=logs, module="rl_zoo3.enjoy")  # fmt: skip
    assert "Loading running average" in r.stdout  # VecNormalize statistics were found and applied


def test_record_video_runs_through_rwvtol_gym_zoo(zoo_run, tmp_path):
    pytest.importorskip("moviepy", reason="moviepy is in the zoo extra; SB3's VecVideoRecorder writes with it")
    logs, _ = zoo_run
    # record_video makes its env with its own --env-kwargs only: the recipe's observation option goes there
    zoo("record_video", "--algo", "ppo", "--env", ENV_ID, "-f", str(logs), "-n", "8", "-o", str(tmp_path),
        "--env-kwargs", *OBSERVATION_KWARGS, cwd=logs, module="rwvtol_gym.zoo")  # fmt: skip
    videos = list(tmp_path.glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 0


def test_rl_zoo3_optimize_two_trials_with_sqlite(tmp_path):
    pytest.importorskip("rl_zoo3", reason="rl_zoo3 is in the zoo extra (and dev); CI installs it")
    pytest.importorskip("pandas", reason="pandas is in the zoo extra; the zoo's study report needs it")
    import optuna

    storage = f"sqlite:///{tmp_path / 'optuna.db'}"
    zoo(
        "--algo", "ppo", "--env", ENV_ID, "--gym-packages", "rwvtol_gym", "--conf-file", str(ZOO_CONF),
        "-n", "256", "--log-folder", str(tmp_path / "logs"), "-optimize", "--n-trials", "2", "--n-jobs", "1",
        "--sampler", "random", "--pruner", "none", "--n-evaluations", "1", "--eval-episodes", "1",
        "--storage", storage, "--study-name", "tiny", "--no-optim-plots", "--seed", "0", "-params", "n_envs:1",
        "--eval-env-kwargs", *OBSERVATION_KWARGS,  # the zoo's evaluation env does not get the config's env_kwargs
        cwd=tmp_path,
    )  # fmt: skip
    study = optuna.load_study(study_name="tiny", storage=storage)
    assert sum(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials) == 2
    assert list((tmp_path / "logs/ppo").glob("report_*.csv"))  # the step that needed pandas
