"""Experiment grids (rwvtol_gym.experiments): local Ray, skip, kill and resume, sequential fallback, tune, bad input.

Tiny budgets (2048 steps of a 4-vehicle PPO): the runs prove the plumbing, not learning.
"""

import contextlib
import importlib.util
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from rwvtol_gym import ENV_IDS
from rwvtol_gym.experiments import inspect_run, load_grid, main
from rwvtol_gym.training import latest_checkpoint, load_agent, load_hyperparams

# CI installs the [ray] extra (Makefile); without it only the tests that need no Ray run
needs_ray = pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs the [ray] extra")

ROOT = Path(__file__).resolve().parent.parent
# the current version of each Hover env (versions change with the envs)
HEX, TILT = (next(e for e in ENV_IDS if e.startswith(f"rwvtol/{v}-Hover-v")) for v in ("Hexacopter", "TiltQuad"))
TINY = {
    "n_steps": 64,
    "batch_size": 64,
    "n_epochs": 1,
    "eval_freq": 1024,
    "checkpoint_freq": 512,
    "policy_kwargs": {"net_arch": [16, 16]},
    # the shipped Hover recipes ship a selected snapshot; these tests follow one model through the runner
    "select_best": None,
}


def write_grid(tmp_path: Path, name: str = "grid", **top) -> Path:
    grid = {"out": "runs", "seeds": [0, 1], "eval_episodes": 2, "timesteps": 2048, "n_envs": 4, "hyperparams": TINY}
    grid["grid"] = [{"envs": [HEX, TILT], "algorithms": ["ppo"]}]
    grid |= top
    path = tmp_path / f"{name}.yml"
    path.write_text(yaml.safe_dump(grid, sort_keys=False))
    return path


def summary(root: Path, name: str = "grid") -> dict:
    return json.loads((root / f"{name}-summary.json").read_text())


@needs_ray
def test_grid_on_local_ray_is_skipped_when_done_and_matches_the_sequential_fallback(tmp_path, capsys, monkeypatch):
    grid = write_grid(tmp_path)
    runs = tmp_path / "runs"
    assert main([str(grid), "--workers", "2", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "engine: local Ray instance (2 CPUs)" in out
    record = summary(runs)
    assert [r["status"] for r in record["runs"]] == ["finished"] * 4
    assert all(r["success_rate"] is not None and r["timesteps"] == 2048 for r in record["runs"])
    assert (runs / "grid-summary.md").read_text().count("| finished |") == 4
    specs = load_grid(grid).runs
    for spec in specs:
        run_dir = spec.directory(runs)
        assert run_dir == runs / "ppo" / spec.env_id / f"seed-{spec.seed}"
        config = yaml.safe_load((run_dir / "config.yml").read_text())
        assert (config["env_id"], config["seed"], config["timesteps"]) == (spec.env_id, spec.seed, 2048)
        agent = load_agent(run_dir)
        action, _ = agent.predict(np.zeros((2, *agent.model.observation_space.shape), np.float32))
        assert action.shape == (2, *agent.model.action_space.shape)
        assert "rwvtol_gym.experiments" in (run_dir / "command.txt").read_text()  # not the Ray worker's argv

    # a second invocation finds every run finished and starts nothing
    mtimes = {s.run_id: (s.directory(runs) / "model.zip").stat().st_mtime_ns for s in specs}
    assert main([str(grid), "--workers", "2", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "4 already finished, 0 to run" in out and "engine:" not in out
    assert [r["status"] for r in summary(runs)["runs"]] == ["skipped"] * 4
    assert mtimes == {s.run_id: (s.directory(runs) / "model.zip").stat().st_mtime_ns for s in specs}

    # without Ray the same grid runs in this process, to the same directories and the same records
    monkeypatch.setitem(sys.modules, "ray", None)
    assert main([str(grid), "--out", str(tmp_path / "seq"), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "Ray is not installed" in out and "sequential" in out
    for spec in specs:
        ray_dir, seq_dir = spec.directory(runs), spec.directory(tmp_path / "seq")
        assert sorted(p.name for p in ray_dir.iterdir() if "tfevents" not in p.name) == sorted(
            p.name for p in seq_dir.iterdir() if "tfevents" not in p.name
        )
        ray_record = json.loads((ray_dir / "evaluation.json").read_text())
        seq_record = json.loads((seq_dir / "evaluation.json").read_text())
        assert ray_record == seq_record, spec.run_id
        assert (ray_dir / "config.yml").read_text() == (seq_dir / "config.yml").read_text()


@needs_ray
def test_a_killed_run_resumes_from_its_checkpoint_and_comes_back_through_ray(tmp_path):
    steps = 16384  # long enough to be killed after its first checkpoint (512 steps)
    grid = write_grid(tmp_path, seeds=[0], timesteps=steps, grid=[{"envs": [HEX], "algorithms": ["ppo"]}])
    (spec,) = load_grid(grid).runs
    run_dir = spec.directory(tmp_path / "runs")
    cmd = [sys.executable, "-m", "rwvtol_gym.experiments", str(grid), "--sequential", "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 180
    while latest_checkpoint(run_dir) is None and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    _, stderr = proc.communicate()
    assert proc.returncode == -signal.SIGKILL, stderr[-2000:]
    assert latest_checkpoint(run_dir) is not None and not (run_dir / "evaluation.json").exists()
    assert inspect_run(spec, run_dir) == ("resume", "")

    # on Ray, through a scratch directory sent back to --out (as for a node that does not share it)
    assert main([str(grid), "--workers", "1", "--copy-results", "--no-progress"]) == 0
    (result,) = summary(tmp_path / "runs")["runs"]
    assert result["status"] == "resumed" and result["timesteps"] == steps, result
    assert load_agent(run_dir).model.num_timesteps == steps
    assert len((run_dir / "command.txt").read_text().splitlines()) == 2  # the killed start and the resume
    # the model card names the run where it landed, not the scratch directory it was trained in
    card = (run_dir / "README.md").read_text()
    assert "rwvtol-run-" not in card and f"{spec.run_id}" in card
    assert inspect_run(spec, run_dir) == ("done", "")


@needs_ray
def test_tune_writes_the_best_config_in_the_hyperparams_format(tmp_path, capsys):
    space = {"learning_rate": {"loguniform": [1e-4, 1e-3]}, "policy_kwargs.net_arch": {"choice": [[16], [16, 16]]}}
    tune = {"algorithm": "ppo", "env": HEX, "timesteps": 2048, "n_envs": 4, "hyperparams": TINY}
    tune |= {"eval_episodes": 2, "evaluations": 2, "num_samples": 2, "metric": "rms_position_error", "space": space}
    grid = write_grid(tmp_path, tune=tune)
    assert main([str(grid), "--tune", "--workers", "2", "--no-progress"]) == 0
    output = tmp_path / "runs" / "tune" / "ppo.yml"
    assert f"best config: {output}" in capsys.readouterr().out
    hp = load_hyperparams(output, HEX, "ppo")  # the agents/hyperparams format, read back by train.py
    assert 1e-4 <= hp["learning_rate"] <= 1e-3 and hp["policy_kwargs"]["net_arch"] in ([16], [16, 16])
    assert hp["n_envs"] == 4 and hp["n_steps"] == 64
    trials = json.loads(output.with_suffix(".trials.json").read_text())["trials"]
    assert len(trials) == 2 and all(np.isfinite(t["rms_position_error"]) for t in trials)
    assert "Optuna" in output.read_text() and "ASHA" in output.read_text()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"grid": [{"envs": ["rwvtol/Nope-v0"], "algorithms": ["ppo"]}]}, "unknown env id 'rwvtol/Nope-v0'"),
        ({"grid": [{"envs": [HEX], "algorithms": ["a2c"]}]}, "unknown algorithm 'a2c'"),
        ({"seedz": [0]}, "unknown key(s) ['seedz']"),
        ({"grid": [{"envs": [HEX], "algorithms": ["ppo"], "budget": 5}]}, "unknown key(s) ['budget']"),
        ({"hyperparams": {"n_stepz": 64}}, "unknown hyperparameter(s) ['n_stepz']"),
        (
            {
                "algorithms": {"ppo2": {"algo": "ppo", "hyperparams": "missing.yml"}},
                "grid": [{"envs": [HEX], "algorithms": ["ppo2"]}],
            },
            "missing.yml",
        ),
        ({"tune": {"algorithm": "ppo", "env": HEX, "space": {"gamma": {"normal": [0, 1]}}}}, "tune.space.gamma"),
    ],
)
def test_bad_input_is_named_before_anything_starts(tmp_path, capsys, change, message):
    grid = write_grid(tmp_path, **change)
    assert main([str(grid), "--no-progress"]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


def test_a_directory_of_another_config_is_refused_unless_overwritten(tmp_path, capsys):
    grid = write_grid(tmp_path, seeds=[0])
    spec = load_grid(grid).runs[0]
    run_dir = spec.directory(tmp_path / "runs")
    run_dir.mkdir(parents=True)
    config = spec.expected_config()
    config["hyperparams"]["n_epochs"] = 10
    (run_dir / "config.yml").write_text(yaml.safe_dump(config | {"timesteps": 4096}))
    assert main([str(grid), "--plan"]) == 2
    captured = capsys.readouterr()
    assert "timesteps: 4096 in config.yml, 2048 in the grid" in captured.out
    assert "hyperparams.n_epochs: 10 in config.yml, 1 in the grid" in captured.out
    assert "--overwrite" in captured.err
    assert main([str(grid), "--plan", "--overwrite"]) == 0
    assert "overwritten" in capsys.readouterr().out

    # a hyperparameter that config.yml leaves out counts as SB3's default: ppo.yml's ent_coef 0.0 is PPO's
    config = spec.expected_config()
    assert config["hyperparams"].pop("ent_coef") == 0.0
    (run_dir / "config.yml").write_text(yaml.safe_dump(config))
    assert inspect_run(spec, run_dir)[0] == "new"  # not a mismatch: killed before its first checkpoint


@needs_ray
def test_an_unreachable_cluster_is_a_clear_error_not_a_hang(tmp_path):
    grid = write_grid(tmp_path, seeds=[0])
    refused = socket.socket()
    refused.bind(("127.0.0.1", 0))  # bound, not listening: connections are refused
    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen()  # accepts connections and never answers
    try:
        for sock, message in ((refused, "cannot reach a Ray cluster"), (silent, "no Ray cluster answered")):
            address = f"127.0.0.1:{sock.getsockname()[1]}"
            cmd = [sys.executable, "-m", "rwvtol_gym.experiments", str(grid), "--address", address]
            t0 = time.monotonic()
            r = subprocess.run([*cmd, "--connect-timeout", "3"], cwd=ROOT, capture_output=True, text=True, timeout=120)
            assert r.returncode == 2 and message in r.stderr and address in r.stderr, r.stderr[-2000:]
            assert time.monotonic() - t0 < 60
    finally:
        refused.close()
        silent.close()


def _ray_start(log: Path, *args: str) -> subprocess.Popen:
    """`ray start ... --block` in its own session (its Ray processes are in its process group), once it is up."""
    ray_cli = Path(sys.executable).with_name("ray")
    env = os.environ | {"RAY_USAGE_STATS_ENABLED": "0"}
    with log.open("w") as fh:
        proc = subprocess.Popen(
            [str(ray_cli), "start", *args, "--num-cpus=1", "--block"],
            stdout=fh,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            env=env,
        )
    deadline = time.monotonic() + 120
    while "Ray runtime started" not in log.read_text():
        assert proc.poll() is None and time.monotonic() < deadline, log.read_text()[-2000:]
        time.sleep(0.2)
    return proc


def _stop(proc: subprocess.Popen) -> None:
    for sig in (signal.SIGTERM, signal.SIGKILL):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=5)
            return


@pytest.mark.slow
@needs_ray
def test_a_two_node_cluster_on_this_machine_runs_the_grid(tmp_path):
    """`ray start --head` and a second `ray start --address` on this machine: both nodes train, one --out."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"127.0.0.1:{port}"
    grid = write_grid(tmp_path, grid=[{"envs": [HEX], "algorithms": ["ppo"]}])  # 2 runs, 1 CPU per node
    nodes = []
    try:
        nodes.append(_ray_start(tmp_path / "head.log", "--head", f"--port={port}", "--disable-usage-stats"))
        nodes.append(_ray_start(tmp_path / "node.log", f"--address={address}"))
        cmd = [sys.executable, "-m", "rwvtol_gym.experiments", str(grid), "--address", address, "--no-progress"]
        deadline = time.monotonic() + 60
        while True:  # the second node registers a moment after it reports started
            status = subprocess.run(
                [str(Path(sys.executable).with_name("ray")), "status", f"--address={address}"],
                capture_output=True,
                text=True,
            )
            if status.stdout.count(" node_") >= 2 or time.monotonic() > deadline:
                break
            time.sleep(1)
        r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
        assert "(2 node(s), 2 CPUs)" in r.stdout
        record = summary(tmp_path / "runs")
        assert [run["status"] for run in record["runs"]] == ["finished", "finished"]
        assert len({run["node"] for run in record["runs"]}) == 2  # one run on each Ray node
        for spec in load_grid(grid).runs:
            load_agent(spec.directory(tmp_path / "runs"))
    finally:
        for proc in reversed(nodes):
            _stop(proc)


def test_the_shipped_grid_and_the_documented_example_parse(tmp_path):
    import rwvtol_gym.experiments as experiments

    shipped = load_grid(ROOT / "agents" / "grid.yml")
    assert shipped.out == (ROOT / "agents").resolve()
    assert {spec.run_id.split("/")[0] for spec in shipped.runs} == {"ppo", "sac", "td3", "ppo-dr", "td3-dr"}
    assert all(Path(spec.hyperparams_file).is_file() for spec in shipped.runs)
    doc = experiments.__doc__
    example = doc[doc.index("Grid file") :].split("::\n", 1)[1].split("\n\n", 1)[0]
    path = tmp_path / "example.yml"
    path.write_text(example.replace("\n    ", "\n"))
    grid = load_grid(path)
    assert len(grid.runs) == 2 * 2 * 3 and grid.tune is not None
    assert grid.runs[0].hyperparams["learning_rate"] == 0.001 and grid.runs[0].timesteps == 200000


def test_a_failing_run_is_reported_and_the_grid_goes_on(tmp_path, capsys):
    blocks = [
        {"envs": [TILT], "algorithms": ["ppo-bad"], "env_kwargs": {"no_such_option": 1}},
        {"envs": [TILT], "algorithms": ["ppo"], "timesteps": 512},
    ]
    grid = write_grid(tmp_path, seeds=[0], algorithms={"ppo-bad": {"algo": "ppo"}}, grid=blocks)
    assert main([str(grid), "--sequential", "--no-progress"]) == 1
    assert "no_such_option" in capsys.readouterr().out  # in the printed summary
    bad, good = summary(tmp_path / "runs")["runs"]
    assert bad["status"] == "failed" and "no_such_option" in bad["error"]
    assert good["status"] == "finished" and good["timesteps"] == 512
    log = (tmp_path / "runs" / bad["run"] / "train.log").read_text()
    assert "Traceback" in log and "no_such_option" in log


def test_a_run_that_ships_its_best_snapshot_counts_as_finished_and_prunes(tmp_path, capsys):
    hp = TINY | {"select_best": {"episodes": 1}, "eval_freq": 512}
    grid = write_grid(tmp_path, seeds=[0], hyperparams=hp, grid=[{"envs": [TILT], "algorithms": ["ppo"]}])
    assert main([str(grid), "--sequential", "--no-progress", "--prune"]) == 0
    (spec,) = load_grid(grid).runs
    run_dir = spec.directory(tmp_path / "runs")
    record = json.loads((run_dir / "selection.json").read_text())
    assert record["trained_timesteps"] >= spec.timesteps
    # model.zip may be an earlier snapshot than the run's end, and the run is still finished, not resumed
    assert load_agent(run_dir).model.num_timesteps == record["selected_timesteps"]
    assert inspect_run(spec, run_dir) == ("done", "")
    assert not (run_dir / "selection").exists() and not (run_dir / "checkpoints").exists()
