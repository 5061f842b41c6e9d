"""The robustness benchmark: conditions, the rival among the policies, fixed colours, the moonshot count, a tiny run."""

import json
import shutil

import pytest
import yaml

import rwvtol_gym
from baselines import rival_class
from rwvtol_gym import moonshot, robustness
from rwvtol_gym.disturbances import CONDITIONS
from rwvtol_gym.plotting import POLICY_COLOURS, policy_colour
from rwvtol_gym.policies import AGENTS_DIR, policies_for

HEXA = "rwvtol/Hexacopter-Hover-v1"
HELI = "rwvtol/Helicopter-Hover-v0"


def _cell(env_id, policy, condition, success, rms, classical=False, randomised=False):
    return {
        "env_id": env_id,
        "policy": policy,
        "condition": condition,
        "classical": classical,
        "randomised": randomised,
        "success_rate": success,
        "rms_position_error": rms,
    }


def _env_cells(env_id, dr_mismatch, dr_nominal_rms):
    """Report controller and rival (rival better under mismatch), a nominal agent and a randomised one."""
    return [
        _cell(env_id, "baseline", "nominal", 1.0, 0.25, classical=True),
        _cell(env_id, "baseline", "mismatch", 0.2, 0.7, classical=True),
        _cell(env_id, "rival", "nominal", 1.0, 0.30, classical=True),
        _cell(env_id, "rival", "mismatch", 0.8, 0.35, classical=True),
        _cell(env_id, "PPO", "nominal", 1.0, 0.2),
        _cell(env_id, "PPO", "mismatch", 1.0, 0.2),  # not randomised: never counts, however good
        _cell(env_id, "PPO-DR", "nominal", 0.9, dr_nominal_rms, randomised=True),
        _cell(env_id, "PPO-DR", "mismatch", *dr_mismatch, randomised=True),
    ]


def test_conditions_are_the_issues_list():
    assert list(CONDITIONS) == ["nominal", "wind", "gusts", "impulses", "mismatch", "noise", "delay", "lag", "all"]
    everything = CONDITIONS["all"]
    for name in ("gusts", "impulses", "mismatch", "noise", "delay", "lag"):
        for field, value in vars(CONDITIONS[name]).items():
            if value != getattr(CONDITIONS["nominal"], field):
                assert getattr(everything, field) == value, (name, field)


def test_moonshot_counts_one_win_and_names_the_nominal_failure_and_the_missing_agent():
    # Hexacopter: 90 % against the rival's 80 % under mismatch, nominal RMS 0.33 <= 1.2 × 0.30 → a win.
    # Helicopter: wins under mismatch too, but nominal RMS 0.37 > 1.2 × 0.30 = 0.36 → not counted.
    cells = _env_cells(HEXA, (0.9, 0.5), 0.33) + _env_cells(HELI, (0.9, 0.5), 0.37)
    cells += [c for c in _env_cells("rwvtol/TiltQuad-Hover-v0", (1.0, 0.1), 0.1) if not c["randomised"]]
    won, verdicts = moonshot.count(list(rwvtol_gym.ENV_IDS), cells)
    assert won == 1 and len(verdicts) == 6
    by_env = {v.env_id: v for v in verdicts}
    assert by_env[HEXA].won and (by_env[HEXA].agent, by_env[HEXA].classical) == ("PPO-DR", "rival")
    assert not by_env[HELI].won and "nominal RMS exceeds 1.2×" in by_env[HELI].reason
    assert by_env["rwvtol/TiltQuad-Hover-v0"].reason == "no randomised agent shipped"
    assert by_env["rwvtol/TiltQuad-Track-v0"].reason == "not benchmarked"
    text = moonshot.text(list(rwvtol_gym.ENV_IDS), cells)
    assert "**Moonshot: 1 of 6 envs**" in text and "Hexacopter-Hover-v1: PPO-DR vs rival: wins" in text


def test_moonshot_ties_on_success_go_to_the_lower_rms_error():
    tie_better = _env_cells(HEXA, (0.8, 0.34), 0.3)  # same 80 % as the rival, 0.34 m < 0.35 m
    tie_worse = _env_cells(HEXA, (0.8, 0.36), 0.3)
    assert moonshot.verdict(HEXA, tie_better).won
    assert not moonshot.verdict(HEXA, tie_worse).won
    only_mismatch = [c for c in tie_better if c["condition"] == "mismatch"]
    assert "not computed" in moonshot.verdict(HEXA, only_mismatch).reason


def test_each_policy_keeps_its_colour_in_every_panel():
    assert policy_colour("PPO") == POLICY_COLOURS["PPO"] and policy_colour("rival") == POLICY_COLOURS["rival"]
    assert policy_colour("NEW-ALGO") == policy_colour("NEW-ALGO")  # the fallback depends on the label alone
    # Two envs with their policies in different orders, and a label only one of them has.
    cells = [
        dict(_cell(env, policy, cond, 0.5, 0.3, classical=policy == "baseline"), rms_worst10=0.4)
        for env, policies in ((HEXA, ("baseline", "PPO", "NEW-ALGO")), (HELI, ("PPO", "baseline")))
        for policy in policies
        for cond in ("nominal", "mismatch")
    ]
    for c in cells:
        if not c["classical"]:
            c["summary"] = {k: {"low": 0.2, "high": 0.6} for k in ("rms_position_error", "success_rate")}
    from matplotlib.colors import to_hex

    fig = robustness.figure(cells)
    seen: dict[str, set[str]] = {}
    for ax in fig.axes:
        for bars in ax.containers:
            if hasattr(bars, "patches"):
                seen.setdefault(bars.get_label(), set()).update(to_hex(p.get_facecolor()) for p in bars.patches)
    assert {label: colours for label, colours in seen.items()} == {
        label: {policy_colour(label)} for label in ("baseline", "PPO", "NEW-ALGO")
    }
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_policies_for_yields_the_report_controller_then_the_rival(tmp_path):
    entries = policies_for(HELI, tmp_path)  # no agents in tmp_path
    assert [e.label for e in entries] == ["baseline", "rival"]
    assert type(entries[1].policy) is rival_class("Helicopter") and entries[1].classical
    assert [e.label for e in policies_for(HELI, tmp_path, rival=False)] == ["baseline"]
    with pytest.raises(ValueError, match="seeds_per_agent"):
        policies_for(HELI, tmp_path, seeds_per_agent=0)


def test_a_randomised_agent_is_marked_and_flown_under_the_condition_alone():
    (dr,) = [e for e in policies_for(HEXA, AGENTS_DIR, seeds_per_agent=1) if e.label == "PPO-DR"]
    assert dr.randomised and dr.seed == 0
    trained = yaml.safe_load((AGENTS_DIR / "ppo-dr" / HEXA / "seed-0" / "config.yml").read_text())["env_kwargs"]
    assert trained["disturbances"]["mass_range"] > 0  # it was trained under randomisation
    others = {k: v for k, v in trained.items() if k != "disturbances"}  # e.g. its reward weights stay
    assert dr.env_kwargs("wind") == others | {"disturbances": "wind"}  # its training randomisation is not kept
    assert dr.env_kwargs() == others


def test_tiny_run_writes_table_json_plot_and_readme(tmp_path):
    agents = tmp_path / "agents"
    # Two "training seeds" of the randomised agent (copies): its cells carry seeds, an interval and a worst seed.
    source = AGENTS_DIR / "ppo-dr" / HEXA / "seed-0"
    for k in (0, 1):
        shutil.copytree(source, agents / "ppo-dr" / HEXA / f"seed-{k}")
    readme = tmp_path / "README.md"
    readme.write_text("# x\n<!-- robustness:start -->\nold\n<!-- robustness:end -->\ntail\n")
    out = tmp_path / "out"
    argv = ["--env", HEXA, "--condition", "nominal", "--condition", "mismatch", "--episodes", "2"]
    assert robustness.main([*argv, "--out", str(out), "--agents", str(agents), "--update-readme", str(readme)]) == 0
    text = (out / "robustness.md").read_text()
    assert "python -m rwvtol_gym.robustness --episodes 2 --seed 50000 --env rwvtol/Hexacopter-Hover-v1" in text
    assert "**Moonshot: 0 of 6 envs**" in text and "Helicopter-Hover-v0: not benchmarked" in text
    for row in ("| Hexacopter-Hover-v1 | baseline | – |", "| Hexacopter-Hover-v1 | rival | – |",
                "| Hexacopter-Hover-v1 | PPO-DR | 2 |"):  # fmt: skip
        assert text.count(row) == 2  # the success table and the error table
    assert "(worst 0:" in text or "(worst 1:" in text
    record = json.loads((out / "robustness.json").read_text())
    assert record["moonshot"]["of"] == 6 and record["moonshot"]["won"] == 0
    assert len(record["results"]) == 4 * 2 and all(r["seeds"] == [50000, 50001] for r in record["results"])
    assert {c["policy"] for c in record["cells"] if c["randomised"]} == {"PPO-DR"}
    assert (out / "robustness.png").stat().st_size > 10_000
    assert readme.read_text() == f"# x\n<!-- robustness:start -->\n{text}<!-- robustness:end -->\ntail\n"
