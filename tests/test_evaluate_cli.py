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
