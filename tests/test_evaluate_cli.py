"""``python -m rwvtol_gym.evaluate``: metrics JSON, a recorded video, clear errors."""

import json

import pytest

from rwvtol_gym import evaluate as cli


def test_cli_writes_json_and_video(tmp_path, capsys):
    pytest.importorskip("moviepy", reason="video recording needs moviepy (dev extra)")
    out = tmp_path / "m.json"
    code = cli.main(
        ["--env", "rwvtol/Helicopter-Hover-v0", "--policy", "baseline", "--episodes", "2", "--json", str(out),
         "--video", str(tmp_path / "vid"), "--video-steps", "5"]
    )  # fmt: skip
    assert code == 0
    record = json.loads(out.read_text())
    assert record["seeds"] == [0, 1] and len(record["episodes"]) == 2
    assert record["aggregate"]["success_rate"] == 1.0
    assert list((tmp_path / "vid").glob("*.mp4"))
    assert '"success_rate"' in capsys.readouterr().out


def test_cli_rejects_unknown_env_and_missing_agent(tmp_path):
    with pytest.raises(SystemExit):
        cli.main(["--env", "rwvtol/Nope-v0", "--policy", "baseline"])
    with pytest.raises(FileNotFoundError, match="model.zip"):
        cli.main(["--env", "rwvtol/Helicopter-Hover-v0", "--policy", str(tmp_path / "none")])


# Non-default settings that change what the agent sees (48 observations instead of 45) and the video's frame rate.
RUN_ENV = "rwvtol/Helicopter-Hover-v0"
RUN_ENV_KWARGS = {"integral_observation": True, "control_hz": 50.0}


@pytest.fixture
def agent_dir(tmp_path):
    """A run directory as ``train.py`` writes it (untrained PPO) whose ``config.yml`` has non-default env_kwargs."""
    import gymnasium as gym
    import yaml
    from stable_baselines3 import PPO

    run = tmp_path / "run"
    run.mkdir()
    PPO("MlpPolicy", gym.make(RUN_ENV, **RUN_ENV_KWARGS), n_steps=64, batch_size=64, device="cpu").save(
        run / "model.zip"
    )
    config = {"algo": "ppo", "env_id": RUN_ENV, "env_kwargs": RUN_ENV_KWARGS, "normalize": False}
    (run / "config.yml").write_text(yaml.safe_dump(config))
    return run


def test_video_of_an_agent_is_recorded_on_its_runs_env(agent_dir, tmp_path, monkeypatch):
    pytest.importorskip("moviepy", reason="video recording needs moviepy (dev extra)")
    import gymnasium as gym

    from rwvtol_gym.training import load_agent

    made = []
    make = gym.make

    def spy(env_id, **kwargs):
        env = make(env_id, **kwargs)
        made.append(env)
        return env

    agent = load_agent(agent_dir)
    monkeypatch.setattr(gym, "make", spy)
    cli.record_video(agent, RUN_ENV, 0, tmp_path / "vid", max_steps=3)
    (env,) = made
    assert env.spec.kwargs | {"render_mode": None} == {"task": "Hover", **RUN_ENV_KWARGS, "render_mode": None}
    assert env.unwrapped.control_dt == 1.0 / RUN_ENV_KWARGS["control_hz"]
    assert list((tmp_path / "vid").glob("*.mp4"))


def test_cli_scores_and_films_an_agent_on_its_runs_env(agent_dir, tmp_path):
    pytest.importorskip("moviepy", reason="video recording needs moviepy (dev extra)")
    out = tmp_path / "m.json"
    code = cli.main(
        ["--env", RUN_ENV, "--policy", str(agent_dir), "--episodes", "1", "--json", str(out),
         "--video", str(tmp_path / "vid"), "--video-steps", "3"]
    )  # fmt: skip
    assert code == 0
    assert json.loads(out.read_text())["env_kwargs"] == RUN_ENV_KWARGS
    assert list((tmp_path / "vid").glob("*.mp4"))
