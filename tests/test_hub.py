"""Model cards and Hub folders (rwvtol_gym.hub): the figures are the records', the packaged agent loads with SB3.

A card's front matter must hold its ``evaluation.json`` numbers exactly (and its tables the same numbers as
printed), every finished run must carry its current card (``make cards``), and a ``package`` folder must load
the plain SB3 way (the huggingface_sb3 file names, ``VecNormalize.load`` frozen) and act as ``load_agent`` does.
"""

import fnmatch
import json

import numpy as np
import pytest
import yaml

from rwvtol_gym import hub
from rwvtol_gym.experiments import load_grid
from rwvtol_gym.policies import AGENTS_DIR

RUNS = hub.finished_runs(AGENTS_DIR)
IDS = [hub.read_run(r).relpath for r in RUNS]
HEXA = AGENTS_DIR / "ppo" / "rwvtol" / "Hexacopter-Hover-v1" / "seed-0"


def front_matter(text: str) -> dict:
    assert text.startswith("---\n")
    return yaml.safe_load(text.split("---\n", 2)[1])


def test_every_env_has_a_carded_run():
    assert len(RUNS) >= 6
    assert HEXA in RUNS


@pytest.mark.parametrize("run_dir", RUNS, ids=IDS)
def test_card_figures_equal_the_evaluation_record(run_dir):
    record = json.loads((run_dir / "evaluation.json").read_text())
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    agg = record["aggregate"]
    text = (run_dir / "README.md").read_text()
    meta = front_matter(text)
    assert meta["library_name"] == "stable-baselines3"
    assert meta["tags"][0] == record["env_id"] == config["env_id"]
    assert {"reinforcement-learning", "stable-baselines3"} <= set(meta["tags"])
    (result,) = meta["model-index"][0]["results"]
    assert meta["model-index"][0]["name"] == config["algo"].upper()
    assert result["dataset"] == {"name": record["env_id"], "type": record["env_id"]}
    metrics = {m["type"]: m["value"] for m in result["metrics"]}
    ret = agg["episode_return"]
    assert metrics.pop("mean_reward") == f"{ret['mean']:.2f} +/- {ret['std']:.2f}"
    for rate in ("success_rate", "strict_success_rate", "failure_rate"):
        if rate in agg:  # the first records predate the strict rate: it is left out, not invented
            assert metrics.pop(rate) == agg[rate]
    for error in ("final_position_error", "final_attitude_error", "rms_position_error", "rms_attitude_error"):
        assert metrics.pop(error) == agg[error]["mean"]
    assert not metrics
    # The tables print the same numbers, and say which episodes they came from.
    body = text.split("---\n", 2)[2]
    assert f"{agg['episodes']} episodes on reset seeds {record['seeds'][0]}–{record['seeds'][-1]}" in body
    assert f"| {100 * agg['success_rate']:.4g} % |" in body
    fpe = agg["final_position_error"]
    assert f"| final position error (m) | {fpe['mean']:.4g} | " in body
    assert f"training seed {config['seed']}" in body
    if config.get("env_kwargs"):
        assert yaml.safe_dump(config["env_kwargs"], sort_keys=False).rstrip() in body
    assert "VecNormalize.load(" in body and "training, venv.norm_reward = False, False" in body


def test_committed_cards_are_current():
    stale = hub.write_cards(AGENTS_DIR, check=True)
    assert not stale, f"run `make cards`: {[str(p) for p in stale]}"


def test_card_gives_the_grid_command_that_retrains_the_shipped_run():
    # The recorded command line may name a copy of the recipe (a run trained outside the grid, then shipped), so
    # the card also gives the command that retrains the run from the committed files; it must select this run.
    run_ids = {spec.run_id for spec in load_grid(AGENTS_DIR / "grid.yml").runs}
    for run_dir in RUNS:
        run = hub.read_run(run_dir)
        line = f"python -m rwvtol_gym.experiments agents/grid.yml --only '{run.relpath}' --overwrite"
        assert line in (run_dir / "README.md").read_text()
        assert [r for r in run_ids if fnmatch.fnmatch(r, run.relpath)] == [run.relpath]


def test_cards_check_cli_flags_a_stale_card(tmp_path, capsys):
    import shutil

    run = tmp_path / "ppo" / "rwvtol" / "Hexacopter-Hover-v1" / "seed-0"
    shutil.copytree(HEXA, run)
    assert hub.main(["cards", "--agents", str(tmp_path), "--check"]) == 0
    (run / "README.md").write_text("hand-written\n")
    assert hub.main(["cards", "--agents", str(tmp_path), "--check"]) == 1
    assert "missing or differs" in capsys.readouterr().out
    assert hub.main(["cards", "--agents", str(tmp_path)]) == 0
    assert (run / "README.md").read_text() == (HEXA / "README.md").read_text()


def test_card_parses_as_a_hugging_face_model_card():
    huggingface_hub = pytest.importorskip("huggingface_hub")
    card = huggingface_hub.ModelCard.load(HEXA / "README.md")
    assert card.data.library_name == "stable-baselines3"
    results = {r.metric_type: r.metric_value for r in card.data.eval_results}
    assert results["success_rate"] == json.loads((HEXA / "evaluation.json").read_text())["aggregate"]["success_rate"]
    assert {r.dataset_type for r in card.data.eval_results} == {"rwvtol/Hexacopter-Hover-v1"}


def test_package_loads_with_plain_sb3_and_acts_as_load_agent(tmp_path, capsys):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from rwvtol_gym.envs.sb3 import make_sb3_vec_env
    from rwvtol_gym.training import load_agent

    out = tmp_path / "hub"
    assert hub.main(["package", str(HEXA), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "HfApi()" in printed and "upload_folder(" in printed  # printed, not run: no network here
    name = "ppo-rwvtol-Hexacopter-Hover-v1"  # huggingface_sb3's ModelName(algo, EnvironmentName(env id))
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [f"{name}.zip", "vec_normalize.pkl", "config.json", "config.yml", "env_kwargs.yml", "results.json"]
        + ["evaluation.json", "README.md"]
    )
    config = yaml.safe_load((out / "config.yml").read_text())
    assert yaml.safe_load((out / "env_kwargs.yml").read_text()) == config["env_kwargs"]
    sb3_config = json.loads((out / "config.json").read_text())
    assert "policy_class" in sb3_config and sb3_config["system_info"]["Stable-Baselines3"]
    record = json.loads((HEXA / "evaluation.json").read_text())
    results = json.loads((out / "results.json").read_text())
    assert results["mean_reward"] == record["aggregate"]["episode_return"]["mean"]
    assert results["n_eval_episodes"] == len(record["seeds"]) and results["is_deterministic"]
    assert front_matter((out / "README.md").read_text()) == front_matter((HEXA / "README.md").read_text())

    venv = make_sb3_vec_env(config["env_id"], n_envs=1, seed=0, **config["env_kwargs"])
    venv = VecNormalize.load(str(out / "vec_normalize.pkl"), venv)
    venv.training, venv.norm_reward = False, False
    model = PPO.load(str(out / f"{name}.zip"), device="cpu")
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (1, *venv.action_space.shape) and np.all(np.isfinite(action))
    # The same agent through the project's loader, on the raw observation of the same reset.
    agent = load_agent(HEXA)
    expected, _ = agent.predict(venv.get_original_obs()[0])
    np.testing.assert_allclose(action[0], expected, rtol=1e-5, atol=1e-6)

    assert hub.main(["package", str(HEXA), "--out", str(out)]) == 2  # a non-empty folder is refused
    assert hub.main(["package", str(HEXA), "--out", str(out), "--overwrite"]) == 0


def test_a_run_in_progress_gets_no_card_and_is_named(tmp_path):
    run = tmp_path / "ppo" / "rwvtol" / "Hexacopter-Hover-v1" / "seed-0"
    run.mkdir(parents=True)
    (run / "model.zip").write_bytes(b"")
    (run / "config.yml").write_text("env_id: rwvtol/Hexacopter-Hover-v1\n")
    assert hub.finished_runs(tmp_path) == []  # no evaluation.json yet: training has not finished
    with pytest.raises(FileNotFoundError, match="evaluation.json"):
        hub.package(run, tmp_path / "out")
