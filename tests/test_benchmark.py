"""The benchmark's across-seed table: agents per training seed, IQM with intervals, the baseline beside them."""

import json
import shutil
from pathlib import Path

import pytest

from rwvtol_gym import benchmark
from rwvtol_gym.policies import AGENTS_DIR, shipped_agents


def _record(policy, training_seed, success, strict, final, rms=0.3, failed=0.0, chatter=1e-3):
    agg = {"success_rate": success, "strict_success_rate": strict, "failure_rate": failed}
    agg["final_position_error"] = {"mean": final, "median": final}
    agg["rms_position_error"] = {"mean": rms, "median": rms}
    agg["control_smoothness"] = {"mean": chatter, "median": chatter}
    return {"env_id": "rwvtol/Hexacopter-Hover-v1", "policy": policy, "training_seed": training_seed, "aggregate": agg}


def test_agent_rows_summarise_training_seeds_and_name_the_worst():
    results = [_record("baseline", None, 1.0, 1.0, 1e-6)]
    results += [_record("PPO", k, 1.0, 1.0, 0.01) for k in range(4)] + [_record("PPO", 4, 0.05, 0.0, 0.11)]
    rows = benchmark.across_seeds(results)
    assert [r["policy"] for r in rows] == ["baseline", "PPO"]
    ppo = rows[1]["summary"]
    assert list(ppo["success_rate"]["values"]) == [1.0, 1.0, 1.0, 1.0, 0.05]
    assert ppo["success_rate"]["worst_seed"] == 4 and ppo["final_position_error"]["worst_seed"] == 4
    assert ppo["success_rate"]["low"] < ppo["success_rate"]["iqm"] <= ppo["success_rate"]["high"] == 1.0
    text = benchmark.table(results, episodes=20, seed=benchmark.BENCHMARK_SEED)
    ppo_line = next(line for line in text.splitlines() if "| PPO |" in line)
    assert "| 5 |" in ppo_line and "4: 5% / 0% / 0.11" in ppo_line  # seed count and the worst seed
    assert "[" in ppo_line  # intervals


def test_the_table_shows_how_much_each_policy_chatters():
    results = [_record("baseline", None, 1.0, 1.0, 1e-6, chatter=1e-4)]
    results += [_record("TD3", k, 1.0, 0.0, 0.03, chatter=0.2) for k in range(3)]
    lines = benchmark.table(results, episodes=20, seed=benchmark.BENCHMARK_SEED).splitlines()
    header = next(line for line in lines if line.startswith("| env |")).split("|")
    column = header.index(" action change ")
    assert next(line for line in lines if "| baseline |" in line).split("|")[column].strip() == "0.0001"
    assert next(line for line in lines if "| TD3 |" in line).split("|")[column].strip().startswith("0.2 [0.2, 0.2]")


def test_identical_seeds_show_a_zero_width_interval():
    rows = benchmark.across_seeds([_record("PPO", k, 0.9, 0.5, 0.02) for k in range(5)])
    s = rows[0]["summary"]["strict_success_rate"]
    assert s["low"] == s["iqm"] == s["high"] == pytest.approx(0.5)


def test_shipped_agents_are_found_per_seed(tmp_path):
    env_id = "rwvtol/Hexacopter-Hover-v1"
    for algo, seed in (("ppo", 0), ("ppo", 3), ("sac", 1)):
        run = tmp_path / algo / env_id / f"seed-{seed}"
        run.mkdir(parents=True)
        (run / "model.zip").write_bytes(b"")
    (tmp_path / "ppo" / env_id / "seed-9").mkdir()  # no model: an unfinished run is not an agent
    (tmp_path / "ppo" / env_id / "notes").mkdir()
    found = shipped_agents(env_id, tmp_path)
    assert list(found) == ["PPO", "SAC"]
    assert list(found["PPO"]) == [0, 3] and list(found["SAC"]) == [1]


def test_benchmark_command_on_one_env(tmp_path):
    env_id = "rwvtol/Hexacopter-Hover-v1"
    agents = tmp_path / "agents"
    runs = shipped_agents(env_id)["PPO"]
    # Two "seeds" of the shipped agent (copies): the table must carry both and a zero-width interval.
    for k in (0, 1):
        shutil.copytree(next(iter(runs.values())), agents / "ppo" / env_id / f"seed-{k}")
    out = tmp_path / "out"
    assert benchmark.main(["--env", env_id, "--episodes", "2", "--out", str(out), "--agents", str(agents)]) == 0
    text = (out / "benchmark.md").read_text()
    assert "| Hexacopter-Hover-v1 | baseline |" in text and "| Hexacopter-Hover-v1 | PPO | 2 |" in text
    assert "| Hexacopter-Hover-v1 | rival | – |" in text  # the fair rival beside the report's controller
    assert "[" in text.split("| PPO | 2 |")[1].splitlines()[0]  # two seeds: intervals

    record = json.loads((out / "benchmark.json").read_text())
    assert [(r["policy"], r["training_seed"]) for r in record["results"]] == [
        ("baseline", None), ("rival", None), ("PPO", 0), ("PPO", 1)
    ]  # fmt: skip
    assert record["results"][0]["seeds"] == [benchmark.BENCHMARK_SEED, benchmark.BENCHMARK_SEED + 1]
    assert (out / "benchmark_seeds.png").is_file()


def test_one_seed_shows_no_interval():
    text = benchmark.table([_record("PPO", 0, 1.0, 0.5, 0.02)], episodes=20, seed=benchmark.BENCHMARK_SEED)
    line = next(line for line in text.splitlines() if "| PPO |" in line)
    assert "[" not in line and "| 1 | 100% | 50% | 0.02 |" in line


def test_shipped_agents_layout_is_per_seed():
    assert Path(benchmark.__file__).resolve().parent.parent / "agents" == AGENTS_DIR
    assert not list(AGENTS_DIR.glob("*/rwvtol/*/model.zip")), "agents live in <algo>/<env id>/seed-<k>/"
