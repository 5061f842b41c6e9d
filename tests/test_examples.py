"""The scripts of examples/ run as a user runs them first (from the repository root; the training one on a
tiny budget) and print what they promise."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# One torch thread: the default oversubscribes a small CI machine many times over for these tiny networks.
ENV = os.environ | {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "RWVTOL_EXAMPLE_TIMESTEPS": "2048"}


def run_example(*args: str) -> str:
    r = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=120, cwd=ROOT, env=ENV)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    return r.stdout


def test_fly_baseline_example_hovers():
    out = run_example("examples/01_fly_baseline.py")
    assert "rwvtol/TiltQuad-Hover-v0: 1000 steps" in out
    assert "termination: none (time limit)" in out  # the report's controller holds the setpoint


def test_train_ppo_example_runs_on_a_tiny_budget(tmp_path):
    pytest.importorskip("stable_baselines3", reason="the train extra; CI installs it")
    out = run_example("examples/02_train_ppo.py", "--episodes", "2", "--out", str(tmp_path / "run"))
    assert "trained 2048 steps" in out  # the budget came from RWVTOL_EXAMPLE_TIMESTEPS
    assert (tmp_path / "run" / "model.zip").is_file()
    assert "success" in out and "mean final position error" in out


def test_compare_under_wind_example_prints_both_policies_in_both_conditions():
    pytest.importorskip("stable_baselines3", reason="the train extra; CI installs it")
    out = run_example("examples/03_compare_under_wind.py", "--episodes", "2")
    rows = [line.split()[:2] for line in out.splitlines()[2:]]
    assert rows == [["baseline", "nominal"], ["PPO", "nominal"], ["baseline", "wind"], ["PPO", "wind"]]
