"""Robustness benchmark: every policy on every env under each named disturbance condition, and the moonshot.

Usage::

    python -m rwvtol_gym.robustness --out results --update-readme README.md     (the shipped table)
    python -m rwvtol_gym.robustness --episodes 5 --seeds-per-agent 1 --out results   (a quick look)
    python -m rwvtol_gym.benchmark --robustness ...                             (the same command)

Each policy of :func:`rwvtol_gym.policies.policies_for` — the report's controller (``baseline``), its fair rival
with integral action (``rival``) and every training seed of every shipped agent, randomised ones included — runs
on the same reset seeds under each condition of :data:`rwvtol_gym.disturbances.CONDITIONS` through the one
harness (:func:`rwvtol_gym.evaluation.evaluate`, all episodes of a cell batched in one native VectorEnv). The
controllers are built from the nominal env and are never told the condition; an agent keeps its run's other
env options. An agent's cell is summarised across its training seeds as in the nominal benchmark (IQM, 95 %
stratified-bootstrap interval, worst seed: :mod:`rwvtol_gym.statistics`). The moonshot figure
(:mod:`rwvtol_gym.moonshot`) is computed from the same cells.

Writes ``OUT/robustness.md`` (a generated table: never edit it by hand), ``OUT/robustness.json`` (every cell,
every episode's success and RMS error) and ``OUT/robustness.png`` (RMS position error and success rate per
condition, one panel row per env, one fixed colour per policy).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

import rwvtol_gym
from rwvtol_gym import moonshot
from rwvtol_gym.disturbances import CONDITIONS
from rwvtol_gym.evaluate import json_text
from rwvtol_gym.evaluation import (
    BENCHMARK_SEED,
    STRICT_ATTITUDE,
    STRICT_POSITION,
    SUCCESS_ATTITUDE,
    SUCCESS_POSITION,
    WORST_FRACTION,
    aggregate,
    evaluate,
)
from rwvtol_gym.policies import AGENTS_DIR, policies_for, single_threaded_torch
from rwvtol_gym.statistics import SeedSummary, interquartile_mean, summarize
from rwvtol_gym.tables import fmt, fmt_interval, update_readme

#: Per-seed scores of an agent's cell, each one training seed's value over the cell's episodes: success rates,
#: and the mean and worst-10 % tail of the RMS position error.
CELL_METRICS = ("success_rate", "strict_success_rate", "rms_position_error", "rms_worst10")
#: The scores shown with a 95 % bootstrap interval (and whether higher is better); the others show their IQM
#: only. The bootstrap is the cost of the table (about a second per interval on a busy 2-core machine).
INTERVAL_METRICS = {"success_rate": True, "rms_position_error": False}


def run(
    env_ids: Sequence[str],
    conditions: Sequence[str],
    episodes: int,
    seed: int = BENCHMARK_SEED,
    agents_dir: Path = AGENTS_DIR,
    seeds_per_agent: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """One record per (env, policy, training seed, condition) on reset seeds ``seed .. seed + episodes − 1``.

    Args:
        env_ids: The envs.
        conditions: Names in :data:`~rwvtol_gym.disturbances.CONDITIONS`.
        episodes: Episodes per record.
        seed: First reset seed.
        agents_dir: Root of the shipped agents.
        seeds_per_agent: Only the lowest this many training seeds per agent (``None``: all).
        progress: Called with one line per (env, policy, training seed) done (the command prints them).
    """
    seeds = list(range(seed, seed + episodes))
    results = []
    for env_id in env_ids:
        for entry in policies_for(env_id, agents_dir, seeds_per_agent=seeds_per_agent):
            for condition in conditions:
                metrics = evaluate(entry.policy, env_id, seeds, env_kwargs=entry.env_kwargs(condition))
                results.append(
                    {
                        "env_id": env_id,
                        "policy": entry.label,
                        "training_seed": entry.seed,
                        "randomised": entry.randomised,
                        "condition": condition,
                        "seeds": seeds,
                        "aggregate": aggregate(metrics),
                        "rms_position_error": [m.rms_position_error for m in metrics],
                        "success": [m.success for m in metrics],
                        "strict_success": [m.strict_success for m in metrics],
                    }
                )
            if progress is not None:
                seed_text = "" if entry.classical else f" seed {entry.seed}"
                progress(f"{env_id} {entry.label}{seed_text}: {len(conditions)} conditions done")
    return results


def _scores(aggregate_: dict[str, Any]) -> dict[str, float]:
    """The :data:`CELL_METRICS` of one record's episode aggregate."""
    return {
        "success_rate": aggregate_["success_rate"],
        "strict_success_rate": aggregate_["strict_success_rate"],
        "rms_position_error": aggregate_["rms_position_error"]["mean"],
        "rms_worst10": aggregate_["rms_position_error"]["worst10"],
    }


def cells(results: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One cell per (env, policy, condition): a controller's episode scores, or an agent's across its seeds.

    Every cell has ``env_id``, ``policy``, ``condition``, ``classical``, ``randomised`` and the
    :data:`CELL_METRICS` (for an agent, the IQM over its training seeds). An agent's cell adds
    ``training_seeds``, ``summary`` (per metric of :data:`INTERVAL_METRICS`:
    :class:`~rwvtol_gym.statistics.SeedSummary` as a dict) and
    ``worst_seed`` (lowest success, then lowest strict success, then highest RMS error).
    """
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in results:
        groups.setdefault((r["env_id"], r["policy"], r["condition"]), []).append(r)
    out = []
    for (env_id, policy, condition), group in groups.items():
        cell: dict[str, Any] = {
            "env_id": env_id,
            "policy": policy,
            "condition": condition,
            "classical": group[0]["training_seed"] is None,
            "randomised": bool(group[0].get("randomised", False)),
        }
        per_seed = [_scores(g["aggregate"]) for g in group]
        if cell["classical"]:
            cell.update(per_seed[0])
        else:
            train_seeds = [g["training_seed"] for g in group]
            summary = {
                key: summarize([s[key] for s in per_seed], train_seeds, better)
                for key, better in INTERVAL_METRICS.items()
            }
            cell.update({key: interquartile_mean([s[key] for s in per_seed]) for key in CELL_METRICS})
            worst = min(
                range(len(group)),
                key=lambda i: (
                    per_seed[i]["success_rate"],
                    per_seed[i]["strict_success_rate"],
                    -per_seed[i]["rms_position_error"],
                ),
            )
            cell["training_seeds"] = train_seeds
            cell["summary"] = {key: asdict(s) for key, s in summary.items()}
            cell["worst_seed"] = {"seed": train_seeds[worst], **per_seed[worst]}
        out.append(cell)
    return out


def command_line(
    env_ids: Sequence[str], conditions: Sequence[str], episodes: int, seed: int, seeds_per_agent: int | None
) -> str:
    """The command that regenerates a table with these settings (defaults left out)."""
    parts = ["python -m rwvtol_gym.robustness", f"--episodes {episodes}", f"--seed {seed}"]
    if seeds_per_agent is not None:
        parts.append(f"--seeds-per-agent {seeds_per_agent}")
    if list(env_ids) != list(rwvtol_gym.ENV_IDS):
        parts += [f"--env {e}" for e in env_ids]
    if list(conditions) != list(CONDITIONS):
        parts += [f"--condition {c}" for c in conditions]
    return " ".join(parts)


def _summary(cell: dict[str, Any], key: str) -> SeedSummary:
    """An agent cell's :class:`~rwvtol_gym.statistics.SeedSummary` of ``key`` (stored as a dict)."""
    v = cell["summary"][key]
    return SeedSummary(**{**v, "values": tuple(v["values"]), "seeds": tuple(v["seeds"])})


def _success_cell(cell: dict[str, Any]) -> str:
    """``loose / strict`` success; an agent's loose rate with its interval and, for several seeds, the worst."""
    if cell["classical"]:
        return f"{cell['success_rate']:.0%} / {cell['strict_success_rate']:.0%}"
    text = f"{fmt_interval(_summary(cell, 'success_rate'), True)} / {cell['strict_success_rate']:.0%}"
    if len(cell["training_seeds"]) > 1:
        w = cell["worst_seed"]
        text += f" (worst {w['seed']}: {w['success_rate']:.0%})"
    return text


def _error_cell(cell: dict[str, Any]) -> str:
    """``mean / worst-10 %`` of the RMS position error; an agent's mean with its interval."""
    if cell["classical"]:
        return f"{fmt(cell['rms_position_error'])} / {fmt(cell['rms_worst10'])}"
    return f"{fmt_interval(_summary(cell, 'rms_position_error'))} / {fmt(cell['rms_worst10'])}"


def table(
    cells_: Sequence[dict[str, Any]],
    episodes: int,
    seed: int,
    command: str,
    env_ids: Sequence[str] = rwvtol_gym.ENV_IDS,
) -> str:
    """The generated Markdown: how it was made, the moonshot figure, a success table and an error table.

    Args:
        cells_: :func:`cells`.
        episodes: Episodes per cell (for the header).
        seed: First reset seed (for the header).
        command: The command that produced the cells (:func:`command_line`).
        env_ids: The envs the moonshot count is out of (all registered envs).
    """
    from baselines import rival_class

    conditions = list(dict.fromkeys(c["condition"] for c in cells_))
    rivals = ", ".join(f"{v} `{rival_class(v).__name__}`" for v in ("Helicopter", "Hexacopter", "TiltQuad"))
    lines = [
        f"<!-- generated by {command}; do not edit -->",
        f"Generated by `{command}`: {episodes} episodes per cell on reset seeds {seed}..{seed + episodes - 1}, the "
        "same initial states, references and disturbance draws for every policy, deterministic actions. "
        "Policies: `baseline` = the report's controller; `rival` = the fair classical rival with integral action "
        f"({rivals}; `baselines/rivals/`); agents by recipe, each training seed scored on the same episodes, the "
        "cell showing the interquartile mean over seeds with its 95 % stratified-bootstrap interval (rliable) "
        "and, for several seeds, the worst one (lowest success). Agents labelled `-DR` were trained on the "
        "`mismatch` ranges. "
        "Conditions: " + "; ".join(f"`{c}`" for c in conditions) + " (`rwvtol_gym/disturbances.py`; `all` = every "
        "disturbance at once).",
        "",
        moonshot.text(list(env_ids), cells_),
        f"Success rate (loose: final-second position error < {SUCCESS_POSITION} m and attitude error < "
        f"{SUCCESS_ATTITUDE} rad, no termination) / strict success (< {STRICT_POSITION} m and {STRICT_ATTITUDE} rad):",
        "",
        *_grid(cells_, conditions, _success_cell),
        "",
        f"RMS position error over the episode, mean / worst-{WORST_FRACTION:.0%} tail (m; agents: IQM over seeds "
        "[95 % interval] / IQM of the seeds' tails):",
        "",
        *_grid(cells_, conditions, _error_cell),
    ]
    return "\n".join(lines) + "\n"


def _grid(cells_: Sequence[dict[str, Any]], conditions: list[str], render: Any) -> list[str]:
    """Rows (env, policy) × columns conditions of ``render(cell)``."""
    lines = ["| env | policy | seeds | " + " | ".join(conditions) + " |", "|---|---|---|" + "---|" * len(conditions)]
    rows: dict[tuple[str, str], dict[str, dict[str, Any]]] = {}
    for c in cells_:
        rows.setdefault((c["env_id"], c["policy"]), {})[c["condition"]] = c
    for (env_id, policy), by_cond in rows.items():
        first = next(iter(by_cond.values()))
        n = "–" if first["classical"] else str(len(first["training_seeds"]))
        row = [render(by_cond[c]) if c in by_cond else "–" for c in conditions]
        lines.append(f"| {env_id.removeprefix('rwvtol/')} | {policy} | {n} | " + " | ".join(row) + " |")
    return lines


def plot(cells_: Sequence[dict[str, Any]], path: Path) -> Path:
    """Save :func:`figure` of ``cells_`` as a PNG at ``path``; returns ``path``."""
    from rwvtol_gym.plotting import pyplot

    fig = figure(cells_)
    fig.savefig(path, dpi=90)
    pyplot().close(fig)
    return path


def figure(cells_: Sequence[dict[str, Any]]) -> Any:
    """Per env (one row of panels): RMS position error (bar, log scale; tail as a dash) and success rate.

    Agents' bars are the IQM over training seeds with the 95 % interval as an error bar. Each policy has one
    colour in every panel (:func:`rwvtol_gym.plotting.policy_colour`); each bar group carries its policy's label.

    Returns:
        The matplotlib figure (the caller closes it).
    """
    from rwvtol_gym.plotting import policy_colour, pyplot

    plt = pyplot()
    envs = list(dict.fromkeys(c["env_id"] for c in cells_))
    conditions = list(dict.fromkeys(c["condition"] for c in cells_))
    labels = list(dict.fromkeys(c["policy"] for c in cells_))
    height = 2.9 * len(envs) + 0.6  # 0.6 in of headroom for the legend
    fig, axes = plt.subplots(len(envs), 2, figsize=(14.0, height), squeeze=False)
    x = np.arange(len(conditions))
    for j, env_id in enumerate(envs):
        mine = {(c["policy"], c["condition"]): c for c in cells_ if c["env_id"] == env_id}
        policies = list(dict.fromkeys(p for p, _ in mine))
        width = 0.8 / len(policies)
        for k, policy in enumerate(policies):
            offset = x - 0.4 + width * (k + 0.5)
            got = [(i, mine[(policy, c)]) for i, c in enumerate(conditions) if (policy, c) in mine]
            at = offset[[i for i, _ in got]]
            colour = policy_colour(policy)
            for ax, key in ((axes[j, 0], "rms_position_error"), (axes[j, 1], "success_rate")):
                value = np.array([c[key] for _, c in got])
                err = None
                if not got[0][1]["classical"]:
                    lo = np.array([c["summary"][key]["low"] for _, c in got])
                    hi = np.array([c["summary"][key]["high"] for _, c in got])
                    err = np.vstack([value - lo, hi - value]).clip(min=0.0)
                ax.bar(at, value, width, color=colour, yerr=err, ecolor="0.4", capsize=1.5, label=policy)
            axes[j, 0].plot(at, [c["rms_worst10"] for _, c in got], "_", color=colour, markersize=7)
        axes[j, 0].set_yscale("log")
        axes[j, 0].set_ylabel(f"{env_id.removeprefix('rwvtol/')}\nRMS pos. error [m]")
        axes[j, 1].set_ylabel("success rate")
        axes[j, 1].set_ylim(0.0, 1.05)
        for ax in axes[j]:
            ax.set_xticks(x, conditions if j == len(envs) - 1 else [""] * len(conditions), rotation=30)
            ax.grid(axis="y", alpha=0.3)
    handles = [plt.Rectangle((0, 0), 1, 1, color=policy_colour(label)) for label in labels]
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=9, frameon=False)
    axes[0, 0].set_title("RMS position error (bar: mean, IQM for agents; dash: worst 10 %)", fontsize=9)
    axes[0, 1].set_title("success rate (agents: IQM over training seeds, 95 % interval)", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / height))
    return fig


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--episodes", type=int, default=20, help="episodes per env, policy, training seed and condition")
    p.add_argument("--seed", type=int, default=BENCHMARK_SEED, help="first reset seed (the nominal benchmark's)")
    p.add_argument("--env", action="append", default=None, help="env id (repeatable; default: all six)")
    p.add_argument("--condition", action="append", default=None, help=f"condition (default: all of {list(CONDITIONS)})")
    p.add_argument("--seeds-per-agent", type=int, default=None,
                   help="score only the lowest this many training seeds of each agent (default: all)")  # fmt: skip
    p.add_argument("--out", type=Path, default=Path("results"), help="output directory")
    p.add_argument("--agents", type=Path, default=AGENTS_DIR, help="directory of shipped agents")
    p.add_argument("--update-readme", type=Path, default=None, help="README whose robustness section to rewrite")
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error("--episodes must be >= 1")
    if args.seeds_per_agent is not None and args.seeds_per_agent < 1:
        p.error("--seeds-per-agent must be >= 1")
    env_ids = args.env or list(rwvtol_gym.ENV_IDS)
    for env_id in env_ids:
        if env_id not in rwvtol_gym.ENV_IDS:
            p.error(f"unknown env id {env_id!r}; choose from {list(rwvtol_gym.ENV_IDS)}")
    conditions = args.condition or list(CONDITIONS)
    for c in conditions:
        if c not in CONDITIONS:
            p.error(f"unknown condition {c!r}; choose from {list(CONDITIONS)}")
    single_threaded_torch()
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    def progress(line: str) -> None:
        print(f"[{time.perf_counter() - start:6.0f} s] {line}", file=sys.stderr, flush=True)

    results = run(env_ids, conditions, args.episodes, args.seed, args.agents, args.seeds_per_agent, progress)
    wall = time.perf_counter() - start
    cells_ = cells(results)
    command = command_line(env_ids, conditions, args.episodes, args.seed, args.seeds_per_agent)
    text = table(cells_, args.episodes, args.seed, command)
    won, verdicts = moonshot.count(list(rwvtol_gym.ENV_IDS), cells_)
    record = {
        "command": command,
        "wall_time_s": wall,
        "records": len(results),
        "moonshot": {"won": won, "of": len(verdicts), "envs": [asdict(v) for v in verdicts]},
        "cells": cells_,
        "results": results,
    }
    (args.out / "robustness.md").write_text(text)
    (args.out / "robustness.json").write_text(json_text(record, indent=1))
    plot(cells_, args.out / "robustness.png")
    if args.update_readme is not None:
        update_readme(args.update_readme, text, section="robustness")
    print(text)
    print(f"{len(results)} records ({args.episodes} episodes each) in {wall:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
