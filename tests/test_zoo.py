"""rl-baselines3-zoo compatibility: its train script runs on an rwvtol id with the shipped zoo config."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_rl_zoo3_train_runs(tmp_path):
    pytest.importorskip("rl_zoo3", reason="rl_zoo3 is in the dev extra; CI installs it")
    cmd = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "rwvtol/TiltQuad-Hover-v0",
        "--gym-packages", "rwvtol_gym", "--conf-file", str(ROOT / "agents/hyperparams/zoo/ppo.yml"),
        "-n", "4096", "--log-folder", str(tmp_path), "--eval-freq", "-1", "--seed", "0",
    ]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    assert list(tmp_path.glob("ppo/rwvtol-TiltQuad-Hover-v0_*/rwvtol-TiltQuad-Hover-v0.zip"))
