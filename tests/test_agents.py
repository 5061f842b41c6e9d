"""The shipped agents load and reproduce their recorded evaluation (an honest check of the files, not training).

Each ``agents/<algo>/<env id>/seed-<k>/evaluation.json`` was written by ``train.py`` from the harness on seeds
10000.. ; re-running those seeds must give the same outcome: the same success and failure flags and final
position errors within 1 % (deterministic actions; the tolerance absorbs floating-point differences between
builds). All recorded seeds run in one batch, as in the record: torch's batched matmul can round differently
for another batch size, and a poor policy (the SAC agents flail) amplifies that into a different episode.
"""

import json
from pathlib import Path

import pytest
import yaml

from rwvtol_gym.evaluation import evaluate
from rwvtol_gym.training import load_agent

AGENTS = Path(__file__).resolve().parent.parent / "agents"
RUNS = sorted(p.parent for p in AGENTS.glob("*/rwvtol/*/seed-*/model.zip"))


@pytest.mark.parametrize("run", RUNS, ids=[f"{r.parent.parent.parent.name}:{r.parent.name}:{r.name}" for r in RUNS])
def test_shipped_agent_reproduces_its_record(run):
    record = json.loads((run / "evaluation.json").read_text())
    agent = load_agent(run)
    seeds = record["seeds"]
    # A run's own env options (e.g. the domain-randomised agent's disturbances), as train.py evaluated it.
    env_kwargs = yaml.safe_load((run / "config.yml").read_text()).get("env_kwargs") or {}
    metrics = evaluate(agent, record["env_id"], seeds, env_kwargs=env_kwargs)
    for m, rec in zip(metrics, record["episodes"], strict=True):
        assert m.seed == rec["seed"]
        assert m.success == rec["success"] and m.failed == rec["failed"]
        assert m.final_position_error == pytest.approx(rec["final_position_error"], rel=0.01, abs=1e-4)


def test_every_env_ships_a_ppo_agent():
    import rwvtol_gym

    shipped = {f"rwvtol/{r.parent.name}" for r in RUNS if r.parent.parent.parent.name == "ppo"}
    assert shipped == set(rwvtol_gym.ENV_IDS)
