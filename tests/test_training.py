"""train.py end to end with tiny budgets, resume, agent loading and bad input."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from rwvtol_gym.training import latest_checkpoint, load_agent, load_hyperparams

ROOT = Path(__file__).resolve().parent.parent
ENV = "rwvtol/TiltQuad-Hover-v0"


def tiny_hyperparams(tmp_path, algo):
    hp = {"n_envs": 4, "eval_freq": 256, "checkpoint_freq": 256, "policy_kwargs": {"net_arch": [16, 16]}}
    if algo in ("ppo", "recurrentppo"):
        hp |= {"n_steps": 64, "batch_size": 64, "n_epochs": 1}
    else:
        hp |= {"learning_starts": 64, "batch_size": 32, "buffer_size": 2000, "gradient_steps": 1}
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({"default": hp}))
    return path


def run_train(*args):
    cmd = [sys.executable, str(ROOT / "train.py"), "--no-progress-bar", "--eval-episodes", "2", *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600)


@pytest.mark.parametrize("algo", ["ppo", "sac", "tqc", "crossq"])
def test_train_writes_a_loadable_agent_and_resumes(tmp_path, algo):
    out = tmp_path / "run"
    hp = tiny_hyperparams(tmp_path, algo)
    r = run_train("--algo", algo, "--env", ENV, "--timesteps", "512", "--hyperparams", str(hp), "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "command.txt", "evaluation.json", "progress.csv"):
        assert (out / name).is_file(), name
    # the model card is written with evaluation.json, from it
    from rwvtol_gym.hub import model_card, read_run

    assert (out / "README.md").read_text() == model_card(read_run(out))
    agent = load_agent(out)
    obs = np.zeros((3, 49), np.float32)
    action, _ = agent.predict(obs)
    assert action.shape == (3, 8) and np.all(np.abs(action) <= 1)
    assert latest_checkpoint(out) is not None
    # resume: the step counter continues from the checkpoint to the new total
    r = run_train(
        "--algo", algo, "--env", ENV, "--timesteps", "1024", "--hyperparams", str(hp), "--out", str(out), "--resume"
    )
    assert r.returncode == 0, r.stderr[-2000:]
    resumed = load_agent(out)
    assert resumed.model.num_timesteps >= 1024
    assert len((out / "command.txt").read_text().splitlines()) == 2


@pytest.mark.parametrize(("algo", "frame_stack"), [("ppo", 4), ("recurrentppo", 1)])
def test_memory_agents_train_resume_load_and_evaluate(tmp_path, algo, frame_stack):
    """A frame-stacked PPO and a RecurrentPPO agent: trained, resumed, loaded, and flown by the harness."""
    from rwvtol_gym.evaluation import evaluate
    from rwvtol_gym.history import HistoryState

    out = tmp_path / "run"
    hp = tiny_hyperparams(tmp_path, algo)
    recipe = yaml.safe_load(hp.read_text())
    # no periodic evaluation (the final one is the harness's); the stacked run resumes: VecNormalize.load under
    # the stack
    recipe["default"] |= {"eval_freq": 10**6}
    recipe["default"] |= {"frame_stack": frame_stack} if frame_stack > 1 else {"policy_kwargs": {"lstm_hidden_size": 8}}
    hp.write_text(yaml.safe_dump(recipe))
    for steps, resume in (("256", []), ("512", ["--resume"])) if frame_stack > 1 else (("512", []),):
        r = run_train(
            "--algo", algo, "--env", ENV, "--timesteps", steps, "--hyperparams", str(hp), "--out", str(out), *resume
        )
        assert r.returncode == 0, r.stderr[-2000:]
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["frame_stack"] == frame_stack
    assert config["policy"] == ("MlpLstmPolicy" if algo == "recurrentppo" else "MlpPolicy")
    assert (out / "vecnormalize.pkl").is_file() and (out / "evaluation.json").is_file()
    agent = load_agent(out)
    assert agent.frame_stack == frame_stack and agent.model.num_timesteps >= 512
    assert agent.model.observation_space.shape == (49 * frame_stack,)
    action, state = agent.predict(np.zeros((3, 49), np.float32), None, np.ones(3, bool))
    assert action.shape == (3, 8) and np.all(np.abs(action) <= 1)
    assert isinstance(state, HistoryState) if frame_stack > 1 else isinstance(state, tuple)  # the LSTM's (h, c)
    kwargs = agent.env_kwargs | {"max_episode_steps": 100}
    first = evaluate(agent, agent.env_id, [0, 1], env_kwargs=kwargs)
    assert evaluate(agent, agent.env_id, [0, 1], env_kwargs=kwargs) == first


@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_frame_stacking_a_normalised_off_policy_run_is_refused_before_it_starts(tmp_path, algo):
    """SB3's off-policy buffer stores VecNormalize's one-frame raw observations, which crashed the first step."""
    from rwvtol_gym.training import TrainConfig, train

    hp = {"frame_stack": 4, "learning_starts": 64, "policy_kwargs": {"net_arch": [16, 16]}}
    out = tmp_path / "run"
    cfg = TrainConfig(algo=algo, env_id=ENV, hyperparams=hp, timesteps=256, seed=0, n_envs=4, out=out,
                      eval_episodes=2, progress_bar=False)  # fmt: skip
    with pytest.raises(ValueError, match="frame_stack > 1 with normalize needs an on-policy algorithm"):
        train(cfg)
    assert not out.exists()
    # without normalisation the stacked observations are what the buffer stores: it trains
    train(dataclasses.replace(cfg, hyperparams=hp | {"normalize": False}))
    assert load_agent(out).model.observation_space.shape == (49 * 4,)


def test_bad_input_is_named(tmp_path):
    hp = tiny_hyperparams(tmp_path, "ppo")
    r = run_train("--algo", "ppo", "--env", "rwvtol/Nope-v0", "--hyperparams", str(hp), "--out", str(tmp_path / "x"))
    assert r.returncode != 0 and "unknown env id" in r.stderr
    r = run_train("--algo", "a2c", "--env", ENV)
    assert r.returncode != 0 and "invalid choice" in r.stderr
    bad = tmp_path / "bad.yml"
    bad.write_text(yaml.safe_dump({"default": {"n_stepz": 5}}))
    with pytest.raises(ValueError, match="n_stepz"):
        load_hyperparams(bad, ENV, "ppo")
    with pytest.raises(FileNotFoundError, match="missing.yml"):
        load_hyperparams(tmp_path / "missing.yml", ENV, "ppo")


def test_n_step_returns_reach_the_replay_buffer_and_survive_resume_and_loading(tmp_path):
    import warnings

    from stable_baselines3.common.buffers import NStepReplayBuffer

    out = tmp_path / "run"
    hp = tmp_path / "td3.yml"
    recipe = yaml.safe_load(tiny_hyperparams(tmp_path, "td3").read_text())
    recipe["default"] |= {"n_steps": 3, "action_noise": {"type": "normal", "sigma": 0.1}}
    hp.write_text(yaml.safe_dump(recipe))
    args = ("--algo", "td3", "--env", ENV, "--hyperparams", str(hp), "--out", str(out))
    assert run_train(*args, "--timesteps", "512").returncode == 0
    r = run_train(*args, "--timesteps", "1024", "--resume")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "is ignored because a custom" not in r.stderr  # SB3's n-step warning on reload is silenced
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        agent = load_agent(out)
    assert agent.model.n_steps == 3 and agent.model.replay_buffer_class is NStepReplayBuffer
    assert agent.model.replay_buffer_kwargs == {"n_steps": 3, "gamma": 0.99}


def test_missing_or_corrupt_agent_files_are_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="model.zip"):
        load_agent(tmp_path)
    (tmp_path / "model.zip").write_bytes(b"not a zip")
    (tmp_path / "config.yml").write_text(yaml.safe_dump({"algo": "ppo", "env_id": ENV, "normalize": False}))
    with pytest.raises(ValueError, match="model.zip"):
        load_agent(tmp_path)


def test_learning_rate_schedules_from_yaml():
    from rwvtol_gym.training import learning_rate

    schedule = learning_rate("linear_3e-4")
    assert schedule(1.0) == pytest.approx(3e-4) and schedule(0.25) == pytest.approx(7.5e-5)
    assert learning_rate(1e-3) == 1e-3
    with pytest.raises(ValueError, match="cosine_1"):
        learning_rate("cosine_1")


def test_curriculum_schedule_and_bad_entries():
    from rwvtol_gym.training import Curriculum

    c = Curriculum.from_hyperparams({"start": 0.1, "until": 0.5})
    assert c.scale(0, 1000) == pytest.approx(0.1)
    assert c.scale(250, 1000) == pytest.approx(0.55)
    assert c.scale(500, 1000) == c.scale(900, 1000) == pytest.approx(1.0)
    assert Curriculum.from_hyperparams(None) is None
    assert c.record() == {"start": 0.1, "until": 0.5}  # config.yml keeps the YAML entry as given
    for raw, match in (({"start": 0.1}, "keys"), ({"start": -0.1, "until": 0.5}, "start"),
                       ({"start": 0.1, "until": 0.0}, "until"), ("fast", "mapping")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            Curriculum.from_hyperparams(raw)


def test_curriculum_precision_phase_drops_the_scale_for_the_last_part_of_the_run():
    from rwvtol_gym.training import Curriculum

    raw = {"start": 0.1, "until": 0.25, "final": 0.2, "final_from": 0.8}
    c = Curriculum.from_hyperparams(raw)
    assert c.scale(0, 1000) == pytest.approx(0.1)
    assert c.scale(250, 1000) == c.scale(799, 1000) == pytest.approx(1.0)
    assert c.scale(800, 1000) == c.scale(1000, 1000) == pytest.approx(0.2)
    assert c.record() == raw
    bad = (
        ({"start": 0.1, "until": 0.25, "final": 0.2}, "together"),
        ({"start": 0.1, "until": 0.25, "final_learning_rate": 1e-4}, "needs a precision phase"),
        ({"start": 0.1, "until": 0.25, "final": 0.2, "final_from": 0.9, "final_learning_rate": 0}, "learning_rate"),
        ({"start": 0.1, "until": 0.25, "finale": 0.2}, "keys"),
        ({"start": 0.1, "until": 0.5, "final": 0.2, "final_from": 0.4}, r"final_from must be in \(0.5, 1\)"),
        ({"start": 0.1, "until": 0.5, "final": 0.2, "final_from": 1.0}, "final_from"),
        ({"start": 0.1, "until": 0.5, "final": 1.5, "final_from": 0.9}, r"final must be in \[0, 1\]"),
        ({"start": 0.1, "until": 0.5, "final": None, "final_from": 0.9}, "together"),
    )
    for entry, match in bad:
        with pytest.raises(ValueError, match=match):
            Curriculum.from_hyperparams(entry)


def test_curriculum_and_gsde_run_and_log_precision(tmp_path):
    # The recipe's ingredients through train.py: gSDE exploration, the initial-state curriculum (its scale and the
    # harness's precision metrics land in progress.csv) and the precision kernel of the reward.
    hp = {
        "n_envs": 4, "n_steps": 64, "batch_size": 128, "n_epochs": 1, "eval_freq": 512, "checkpoint_freq": 512,
        "use_sde": True, "sde_sample_freq": 4,
        "curriculum": {"start": 0.2, "until": 0.25, "final": 0.3, "final_from": 0.45, "final_learning_rate": 0.001},
        "policy_kwargs": {"net_arch": [16, 16], "log_std_init": -3.0},
        "env_kwargs": {"reward_weights": {"precision": 0.5}},
    }  # fmt: skip
    path = tmp_path / "ppo.yml"
    path.write_text(yaml.safe_dump({"default": hp}))
    out = tmp_path / "run"
    r = run_train("--algo", "ppo", "--env", ENV, "--timesteps", "1024", "--hyperparams", str(path), "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    import csv

    rows = list(csv.DictReader((out / "progress.csv").open()))
    scales = [float(row["train/initial_state_scale"]) for row in rows if row.get("train/initial_state_scale")]
    # rollouts start at steps 0, 256, 512, 768 of 1024: the scale rises from 0.2 to 1 at a quarter of the run;
    # the precision phase from 45 % of it starts the last two rollouts' episodes at 0.3 and trains at its own
    # rate (a row logs the update after the rollout before it; the last update is not logged)
    assert scales == pytest.approx([0.2, 1.0, 0.3, 0.3])
    rates = [float(row["train/learning_rate"]) for row in rows if row.get("train/learning_rate")]
    assert rates == pytest.approx([3e-4, 3e-4, 1e-3])
    assert any(row.get("eval/strict_success") not in (None, "") for row in rows)
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["curriculum"] == hp["curriculum"] and config["hyperparams"]["use_sde"] is True
    assert load_agent(out).env_kwargs == {"reward_weights": {"precision": 0.5}}


def test_select_best_ships_the_best_held_out_snapshot(tmp_path):
    import csv
    import json

    from rwvtol_gym.training import SELECTION_SEED, Selection, trained_timesteps

    out = tmp_path / "run"
    hp = yaml.safe_load(tiny_hyperparams(tmp_path, "ppo").read_text())
    hp["default"]["select_best"] = {"episodes": 2}
    path = tmp_path / "select.yml"
    path.write_text(yaml.safe_dump(hp))
    r = run_train("--algo", "ppo", "--env", ENV, "--timesteps", "1024", "--hyperparams", str(path), "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    record = json.loads((out / "selection.json").read_text())
    with (out / "progress.csv").open() as fh:
        evaluations = [row for row in csv.DictReader(fh) if row.get("eval/strict_success")]
    # every evaluation, the final policy's included, was a candidate; the shipped one has the best score
    keys = ("strict_success", "success", "final_position_error", "final_attitude_error")
    scores = {
        int(row["time/total_timesteps"]): Selection.score({k: float(row[f"eval/{k}"]) for k in keys})
        for row in evaluations
    }
    assert max(scores) == record["trained_timesteps"] == trained_timesteps(out) >= 1024
    # a row is logged at the end of the rollout in which its evaluation ran
    selected_row = min(step for step in scores if step >= record["selected_timesteps"])
    assert scores[selected_row] == max(scores.values())
    assert record["score"]["seeds"] == [SELECTION_SEED, SELECTION_SEED + 1]
    agent = load_agent(out)
    assert agent.model.num_timesteps == record["selected_timesteps"]
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert evaluation["timesteps"] == record["selected_timesteps"]
    assert not set(evaluation["seeds"]) & set(range(SELECTION_SEED, SELECTION_SEED + 2))


@pytest.mark.parametrize("algo", ["ppo", "td3"])
def test_the_last_evaluation_is_a_progress_row_with_its_time(tmp_path, algo):
    # The harness evaluation on the run's last step (steps 512 of 512 here) must reach progress.csv with its step
    # and time: time_to_hover.py reads the time to a precision target from these rows. An off-policy algorithm
    # writes its log rows only every few episodes, so that evaluation used to be recorded and never written.
    import csv

    out = tmp_path / "run"
    hp = yaml.safe_load(tiny_hyperparams(tmp_path, algo).read_text())
    hp["default"]["select_best"] = {"episodes": 1}
    path = tmp_path / "select.yml"
    path.write_text(yaml.safe_dump(hp))
    r = run_train("--algo", algo, "--env", ENV, "--timesteps", "512", "--hyperparams", str(path), "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    with (out / "progress.csv").open() as fh:
        evaluations = [row for row in csv.DictReader(fh) if row.get("eval/final_position_error")]
    assert [int(float(row["time/total_timesteps"])) for row in evaluations] == [256, 512]
    assert all(float(row["time/time_elapsed"]) >= 0.0 for row in evaluations)


def test_select_best_ranks_failures_before_precision():
    from rwvtol_gym.training import Selection

    def record(success, strict, position=0.01, attitude=0.005):
        return {"success": success, "strict_success": strict, "final_position_error": position,
                "final_attitude_error": attitude}  # fmt: skip

    # a few more strict episodes do not outweigh many more failures ...
    assert Selection.score(record(1.0, 0.5)) > Selection.score(record(0.7, 0.6))
    # ... and precision outweighs one failure
    assert Selection.score(record(15 / 16, 14 / 16)) > Selection.score(record(1.0, 0.0))
    # equal grades: the strict rate, then the final errors
    assert Selection.score(record(0.75, 0.75)) > Selection.score(record(1.0, 0.5))
    assert Selection.score(record(1.0, 1.0, 0.004)) > Selection.score(record(1.0, 1.0, 0.006))
    assert Selection.score(record(1.0, 1.0, 0.004, 0.001)) > Selection.score(record(1.0, 1.0, 0.004, 0.002))


def test_select_best_entry_is_checked():
    from rwvtol_gym.training import Selection

    assert Selection.from_hyperparams(None) is None and Selection.from_hyperparams(False) is None
    assert Selection.from_hyperparams(True) == Selection()
    assert Selection.from_hyperparams({"episodes": 4}).seeds[-1] - Selection().seeds[0] == 3
    for bad in ({"episodes": 0}, {"episodes": 2.5}, {"epsiodes": 4}, "yes"):
        with pytest.raises(ValueError, match="select_best"):
            Selection.from_hyperparams(bad)


def test_train_episode_steps_shortens_the_training_episodes_only(tmp_path):
    # The recipe key truncates the training env's episodes; the periodic evaluation (and so select_best and the
    # shipped figures) keeps the task's 10 s episodes. The first rollout's episodes are 16 steps long, or shorter
    # where a vehicle crashed; the tiny policy flies the held-out episodes for longer than that.
    import csv

    hp = yaml.safe_load(tiny_hyperparams(tmp_path, "ppo").read_text())
    hp["default"] |= {"train_episode_steps": 16, "eval_freq": 512}
    path = tmp_path / "short.yml"
    path.write_text(yaml.safe_dump(hp))
    out = tmp_path / "run"
    r = run_train("--algo", "ppo", "--env", ENV, "--timesteps", "512", "--hyperparams", str(path), "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    rows = list(csv.DictReader((out / "progress.csv").open()))
    lengths = [float(row["rollout/ep_len_mean"]) for row in rows if row.get("rollout/ep_len_mean")]
    assert lengths and max(lengths) <= 16
    held_out = [float(row["eval/mean_ep_length"]) for row in rows if row.get("eval/mean_ep_length")]
    assert held_out and min(held_out) > 16
    assert yaml.safe_load((out / "config.yml").read_text())["train_episode_steps"] == 16
    assert "| training episodes (`train_episode_steps`) | 16 control steps |" in (out / "README.md").read_text()
    # a resume with another episode length is refused, naming the setting
    hp["default"]["train_episode_steps"] = 32
    path.write_text(yaml.safe_dump(hp))
    r = run_train(
        "--algo", "ppo", "--env", ENV, "--timesteps", "1024", "--hyperparams", str(path), "--out", str(out), "--resume"
    )
    assert r.returncode != 0 and "train_episode_steps" in r.stderr
    for bad in (0, 2.5, True):
        hp["default"]["train_episode_steps"] = bad
        path.write_text(yaml.safe_dump(hp))
        r = run_train("--algo", "ppo", "--env", ENV, "--hyperparams", str(path), "--out", str(tmp_path / f"x{bad}"))
        assert r.returncode != 0 and "train_episode_steps must be an integer" in r.stderr
