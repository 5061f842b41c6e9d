"""The shipped agents load and reproduce their recorded evaluation (an honest check of the files, not training).

Each ``agents/<algo>/<env id>/seed-<k>/evaluation.json`` was written by ``train.py`` from the harness on seeds
10000.. ; re-running those seeds must give the same outcome: the same success and failure flags (one borderline
episode may flip) and a median final position error within 10 % (deterministic actions). On the machine that
wrote a record the episodes repeat bit for bit; on another machine floating-point rounding differs (the
kernels of torch and BLAS are chosen per CPU) and a closed loop can amplify that: on this project's machines
one randomised hexacopter agent moved 12 of its 20 final errors by more than 1 % (one by 62 %) and its median
by 5 %, without a success flag changing. A wrong model, normalisation or env option changes far more. All
recorded seeds run in one batch, as in the record: torch's batched matmul can round differently for another
batch size, and a poor policy (the SAC agents flail) amplifies that into a different episode.
"""

import json
from pathlib import Path

import numpy as np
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
    episodes = record["episodes"]
    assert [m.seed for m in metrics] == [rec["seed"] for rec in episodes]
    flipped = sum(
        m.success != rec["success"] or m.failed != rec["failed"] for m, rec in zip(metrics, episodes, strict=True)
    )
    assert flipped <= 1, f"{flipped} of {len(episodes)} episodes changed their success or failure flag"
    median = np.median([m.final_position_error for m in metrics])
    assert median == pytest.approx(np.median([rec["final_position_error"] for rec in episodes]), rel=0.1, abs=1e-3)


def test_every_env_ships_a_ppo_agent():
    import rwvtol_gym

    shipped = {f"rwvtol/{r.parent.name}" for r in RUNS if r.parent.parent.parent.name == "ppo"}
    assert shipped == set(rwvtol_gym.ENV_IDS)
