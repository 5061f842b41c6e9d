"""Checkpoints, resume, agent files and saved records survive kills, interrupts and damage (issue 10).

A kill is simulated in-process: a patched save or env step raises (or sends SIGINT) at a chosen moment, and
the hidden temporary files that only a real kill leaves behind are created by hand. Budgets are tiny (PPO,
4 vehicles, a few hundred steps), so the model learns nothing: only the files are under test.
"""

import csv
import itertools
import json
import math
import os
import pickle
import shutil
import signal
import subprocess
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from rwvtol_gym import training
from rwvtol_gym.training import TrainConfig, latest_checkpoint, load_agent, train

ROOT = Path(__file__).resolve().parent.parent
ENV = "rwvtol/TiltQuad-Hover-v0"
# A non-default env option given through the YAML, as the shipped TiltQuad agent has it.
ENV_KWARGS = {"reward_weights": {"attitude": 1.0}}


def hyperparams(checkpoint_freq=256, eval_freq=256):
    return {
        "eval_freq": eval_freq,
        "checkpoint_freq": checkpoint_freq,
        "policy_kwargs": {"net_arch": [16, 16]},
        "n_steps": 64,  # 4 vehicles: a rollout (and a progress.csv row) every 256 steps
        "batch_size": 64,
        "n_epochs": 1,
        "env_kwargs": ENV_KWARGS,
    }


def config(out, timesteps, resume=False, eval_episodes=0, **hp):
    return TrainConfig(
        algo="ppo",
        env_id=ENV,
        hyperparams=hyperparams(**hp),
        timesteps=timesteps,
        n_envs=4,
        out=out,
        resume=resume,
        eval_episodes=eval_episodes,
        progress_bar=False,
    )


def steps_of(model_path):
    """``num_timesteps`` recorded in an SB3 model file."""
    with zipfile.ZipFile(model_path) as archive:
        return json.loads(archive.read("data"))["num_timesteps"]


def progress_steps(out):
    """The steps of progress.csv's rows, once each: the evaluation and the rollout each write a row."""
    with (out / "progress.csv").open() as fh:
        steps = [int(float(row["time/total_timesteps"])) for row in csv.DictReader(fh)]
    assert steps == sorted(steps) and all(steps.count(s) == 2 for s in steps), steps
    return sorted(set(steps))


def on_training_step(monkeypatch, call, action):
    """Run ``action()`` before the ``call``-th step of the training env (not of the evaluation env)."""
    make = training._make_env

    def patched(cfg, n_envs, seed, *args, **kwargs):
        venv = make(cfg, n_envs, seed, *args, **kwargs)
        if n_envs == cfg.n_envs:
            calls, step_wait = itertools.count(1), venv.step_wait

            def step():
                if next(calls) == call:
                    action()
                return step_wait()

            venv.step_wait = step
        return venv

    monkeypatch.setattr(training, "_make_env", patched)


class KilledError(Exception):
    """Stands for the process dying at that point."""


def kill():
    raise KilledError


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """One finished tiny run, trained under umask 022, with its harness evaluation, and its config."""
    out = tmp_path_factory.mktemp("finished") / "run"
    cfg = config(out, 512, eval_episodes=2)
    umask = os.umask(0o022)
    try:
        train(cfg)
    finally:
        os.umask(umask)
    return out, cfg


@pytest.fixture(scope="module")
def run(finished):
    return finished[0]


def copy_run(run, tmp_path):
    return Path(shutil.copytree(run, tmp_path / "copy"))


def test_a_half_written_checkpoint_is_never_resumed_and_leftovers_go(tmp_path, monkeypatch):
    """Defect 4: a kill between a checkpoint's model and its statistics; hidden temporaries of killed writes."""
    from stable_baselines3.common.vec_env import VecNormalize

    out = tmp_path / "run"
    save, calls = VecNormalize.save, itertools.count(1)

    def save_then_die_on_the_second(self, path):
        if next(calls) == 2:  # while writing the checkpoint after 512 steps
            raise KilledError
        save(self, path)

    monkeypatch.setattr(VecNormalize, "save", save_then_die_on_the_second)
    with pytest.raises(KilledError):
        train(config(out, 512))
    monkeypatch.setattr(VecNormalize, "save", save)

    model, norm = latest_checkpoint(out)
    assert norm is not None and norm.is_file(), "resuming would start fresh normalisation statistics"
    assert steps_of(model) == 256

    # What a real kill leaves: the old writer's mkstemp files, a half-built checkpoint directory.
    leftovers = [out / ".model.zip.k2j4_9xa.zip", out / "checkpoints" / ".vecnormalize_512_steps.pkl.q8w7e6r5.pkl"]
    half = out / "checkpoints" / f".steps_512.tmp-{'0' * 32}"
    half.mkdir()
    (half / "model.zip").write_bytes(b"PK")
    for p in leftovers:
        p.write_bytes(b"partial")
    theirs = out / ".keep"
    theirs.write_text("not ours")
    loaded = []
    load = VecNormalize.load
    monkeypatch.setattr(VecNormalize, "load", staticmethod(lambda path, venv: loaded.append(path) or load(path, venv)))

    train(config(out, 768, resume=True))
    assert loaded == [str(norm)]
    assert not half.exists() and not any(p.exists() for p in leftovers)
    assert theirs.exists()
    assert steps_of(out / "model.zip") >= 768


def test_resume_keeps_the_history_up_to_the_resumed_step(tmp_path, monkeypatch):
    """Defect 5: evaluations.npz continues; progress.csv drops the redone rows instead of repeating them."""
    out = tmp_path / "run"
    on_training_step(monkeypatch, 200, kill)  # at step 800: after the checkpoint at 512 and the rows of 768
    with pytest.raises(KilledError):
        train(config(out, 1024, checkpoint_freq=512))
    monkeypatch.undo()
    assert progress_steps(out) == [256, 512, 768]
    (out / "evaluation.json").write_text("{}")  # stale: a model the resumed run replaces

    train(config(out, 1024, checkpoint_freq=512, resume=True))
    assert progress_steps(out) == [256, 512, 768, 1024]
    assert not list(out.glob("progress.*.csv"))
    with np.load(out / "evaluations.npz") as record:
        assert record["timesteps"].tolist() == [256, 512, 768, 1024]
        assert record["results"].shape == (4, 8)
    assert not (out / "evaluation.json").exists()


def test_a_run_shorter_than_the_checkpoint_interval_resumes(tmp_path):
    """Defect 6: a final checkpoint is always written; a run with only model.zip resumes from it."""
    out = tmp_path / "run"
    train(config(out, 256, checkpoint_freq=50_000))
    assert latest_checkpoint(out) is not None
    train(config(out, 512, checkpoint_freq=50_000, resume=True))
    assert steps_of(out / "model.zip") == 512
    # a run from before the final checkpoint: only model.zip and vecnormalize.pkl to resume from
    shutil.rmtree(out / "checkpoints")
    assert latest_checkpoint(out) == (out / "model.zip", out / "vecnormalize.pkl")
    train(config(out, 768, checkpoint_freq=50_000, resume=True))
    assert steps_of(out / "model.zip") == 768
    assert progress_steps(out) == [256, 512, 768]


def test_train_py_errors_are_one_line(tmp_path):
    """Defect 6: ``--resume`` with nothing to resume from is one line on stderr, not a traceback."""
    cmd = [sys.executable, str(ROOT / "train.py"), "--algo", "ppo", "--env", ENV, "--out", str(tmp_path / "empty")]
    r = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "Traceback" not in r.stderr, r.stderr
    assert "no complete checkpoint" in r.stderr and "empty" in r.stderr


def test_sigint_saves_a_checkpoint_before_stopping(tmp_path, monkeypatch):
    """Issue 10, Also: Ctrl-C keeps the steps since the last periodic checkpoint."""
    out = tmp_path / "run"
    # An interactive session's Ctrl-C handling: a process started in the background (`cmd &`, nohup) inherits
    # SIGINT ignored, and train() rightly leaves an ignored SIGINT alone.
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        before = signal.getsignal(signal.SIGINT)
        on_training_step(monkeypatch, 100, lambda: os.kill(os.getpid(), signal.SIGINT))  # at step 400
        with pytest.raises(KeyboardInterrupt, match="checkpoint"):
            train(config(out, 4096))
        assert signal.getsignal(signal.SIGINT) is before  # the caller's handler is back
    finally:
        signal.signal(signal.SIGINT, inherited)
    model, norm = latest_checkpoint(out)
    assert steps_of(model) == 400 and norm is not None
    assert not (out / "model.zip").exists(), "an interrupted run is not a finished one"


def test_corrupt_or_mismatched_agent_files_are_named(run, tmp_path):
    """Defect 7: each damage is a ValueError naming the file and the problem."""
    bad = copy_run(run, tmp_path)
    model = (bad / "model.zip").read_bytes()
    (bad / "model.zip").write_bytes(model[: len(model) // 2])
    with pytest.raises(ValueError, match=r"model\.zip"):
        load_agent(bad)
    (bad / "model.zip").write_bytes(model)

    cfg_text = (bad / "config.yml").read_text()
    (bad / "config.yml").write_text(cfg_text.replace("algo: ppo\n", ""))
    with pytest.raises(ValueError, match=r"config\.yml: no 'algo'"):
        load_agent(bad)
    (bad / "config.yml").write_text("algo: [ppo\n")
    with pytest.raises(ValueError, match=r"config\.yml: not valid YAML"):
        load_agent(bad)
    (bad / "config.yml").write_text(cfg_text.replace(ENV, "rwvtol/Hexacopter-Hover-v1"))
    with pytest.raises(ValueError, match=r"model\.zip: the model's observation shape \(49,\) is not \(51,\)"):
        load_agent(bad)
    (bad / "config.yml").write_text(cfg_text)

    with (bad / "vecnormalize.pkl").open("rb") as fh:
        norm = pickle.load(fh)
    norm.obs_rms.mean = np.zeros(51)  # as if from a Hexacopter run
    norm.venv = norm.class_attributes = norm.returns = None  # what VecNormalize.load sets, and pickling drops
    with (bad / "vecnormalize.pkl").open("wb") as fh:
        pickle.dump(norm, fh)
    with pytest.raises(ValueError, match=r"vecnormalize\.pkl: statistics of observations of shape \(51,\)"):
        load_agent(bad)

    # a TiltQuad agent on the Hexacopter env
    from rwvtol_gym.evaluation import evaluate

    with pytest.raises(ValueError, match=r"model\.zip: the agent \(rwvtol/TiltQuad-Hover-v0\) takes observations"):
        evaluate(load_agent(run), "rwvtol/Hexacopter-Hover-v1", [0])


def test_saved_files_respect_the_umask(run):
    """Defect 11: not mkstemp's owner-only 0600."""
    for p in [run / n for n in ("model.zip", "vecnormalize.pkl", "config.yml", "evaluations.npz", "evaluation.json")]:
        assert p.stat().st_mode & 0o777 == 0o644, p
    model, norm = latest_checkpoint(run)
    assert model.parent.stat().st_mode & 0o777 == 0o755
    for p in (model, norm):
        assert p.stat().st_mode & 0o777 == 0o644, p


def strict_json(text):
    def reject(constant):
        raise ValueError(f"not JSON: {constant}")

    return json.loads(text, parse_constant=reject)


def test_evaluation_records_are_strict_json(run, tmp_path):
    """Issue 10.12: a never-reached settle time is null, not a bare NaN."""
    record = strict_json((run / "evaluation.json").read_text())
    assert any(e["settle_time"] is None for e in record["episodes"])  # the tiny agent never settles
    from rwvtol_gym.evaluate import json_text  # what benchmark.py and robustness.py write with

    assert json_text({"a": math.nan, "b": [math.inf, 1.5, (2, -math.inf)]}, indent=None) == (
        '{"a": null, "b": [null, 1.5, [2, null]]}'
    )
    out = tmp_path / "eval.json"
    cmd = [sys.executable, "-m", "rwvtol_gym.evaluate", "--env", ENV, "--policy", str(run), "--episodes", "1"]
    r = subprocess.run([*cmd, "--json", str(out)], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    strict_json(r.stdout)
    assert strict_json(out.read_text())["episodes"][0]["settle_time"] is None


def test_the_loaded_agent_carries_its_training_env(run):
    """Issue 15.3: ``gym.make(agent.env_id, **agent.env_kwargs)`` is the env the agent was trained on."""
    agent = load_agent(run)
    assert agent.env_id == ENV and agent.env_kwargs == ENV_KWARGS
    env = gym.make(agent.env_id, **agent.env_kwargs)
    assert env.unwrapped.sim.weights.attitude == 1.0
    obs, _ = env.reset(seed=0)
    action, _ = agent.predict(obs[None])
    assert action.shape == (1, *env.action_space.shape)


def test_resume_refuses_other_settings_and_fresh_runs_refuse_checkpoints(finished, run, tmp_path):
    """Siblings: a resume with other env kwargs, a fresh run over another run's checkpoints, a changed config."""
    assert finished[1].env_kwargs == {}, "train() must not change the caller's config (the YAML's env_kwargs)"
    copy = copy_run(run, tmp_path)
    cfg = config(copy, 1024, resume=True)
    cfg.env_kwargs = {"reward_weights": {"attitude": 2.0}}
    with pytest.raises(ValueError, match=r"config\.yml has env_kwargs="):
        train(cfg)
    with pytest.raises(ValueError, match="holds checkpoints of an earlier run"):
        train(config(copy, 1024))
    with pytest.raises(FileNotFoundError, match="no complete checkpoint"):
        train(config(tmp_path / "nothing", 1024, resume=True))


def test_flat_checkpoints_of_older_runs_resume_only_as_complete_pairs(tmp_path):
    """Defect 4, the layout before checkpoint directories: a model without its statistics is skipped."""
    ckpts = tmp_path / "checkpoints"
    ckpts.mkdir()
    for name in ("model_256_steps.zip", "vecnormalize_256_steps.pkl", "model_512_steps.zip"):
        (ckpts / name).write_bytes(b"x")
    (tmp_path / "config.yml").write_text("algo: ppo\nnormalize: true\n")
    assert latest_checkpoint(tmp_path) == (ckpts / "model_256_steps.zip", ckpts / "vecnormalize_256_steps.pkl")
    (tmp_path / "config.yml").write_text("algo: ppo\nnormalize: false\n")
    assert latest_checkpoint(tmp_path) == (ckpts / "model_512_steps.zip", None)
