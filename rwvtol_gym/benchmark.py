"""RL vs classical control: every env × {the report's baseline, its fair rival, each agent} on the same episodes.

Usage::

    python -m rwvtol_gym.benchmark --episodes 20 --out results [--update-readme README.md]
    python -m rwvtol_gym.benchmark --robustness --episodes 10 --out results   (see rwvtol_gym.robustness)

Writes ``OUT/benchmark.md`` (a generated table: never edit it by hand), ``OUT/benchmark.json`` (every
episode's metrics) and plots ``OUT/benchmark_<vehicle>-<task>_errors.png`` (position and attitude error over
time, each policy on the same episode) and ``OUT/benchmark_seeds.png`` (every training seed's final error).
With ``--update-readme`` the table replaces the text between the README's ``<!-- benchmark:start -->`` and
``<!-- benchmark:end -->``.

Agents are scored per training seed (``agents/<algo>/<env id>/seed-<k>/``, :mod:`rwvtol_gym.policies`) and
summarised across seeds with the interquartile mean and a 95 % bootstrap interval (:mod:`rwvtol_gym.statistics`).
"""

from __future__ import annotations

import argparse
import platform
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import rwvtol_gym
from rwvtol_gym.evaluate import json_text
from rwvtol_gym.evaluation import (
    BENCHMARK_SEED,
    STRICT_ATTITUDE,
    STRICT_POSITION,
    SUCCESS_ATTITUDE,
    SUCCESS_POSITION,
    aggregate,
    evaluate,
    metrics_to_dicts,
)
from rwvtol_gym.policies import AGENTS_DIR, policies_for, single_threaded_torch
from rwvtol_gym.statistics import SeedSummary, summarize
from rwvtol_gym.tables import fmt, fmt_interval, update_readme

#: The per-seed scores summarised across training seeds: (aggregate key, label, higher is better, percent).
SEED_METRICS = (
    ("success_rate", "success", True, True),
    ("strict_success_rate", "strict success", True, True),
    ("final_position_error", "final pos", False, False),
    ("rms_position_error", "RMS pos", False, False),
    # The chatter a real actuator would have to follow: TD3's deterministic actors act nearly bang-bang (their
    # actions change 100-300 times as much per step as PPO's), which the error columns alone do not show.
    ("control_smoothness", "action change", False, False),
)


def seed_score(aggregate_: dict[str, Any], key: str) -> float:
    """One training seed's score for ``key``: a rate as it is, an error as its median over the episodes."""
    value = aggregate_[key]
    return float(value if isinstance(value, float) else value["median"])


def run(env_ids: list[str], episodes: int, seed: int, agents_dir: Path = AGENTS_DIR) -> list[dict[str, Any]]:
    """Evaluate every policy (every training seed of every agent) of every env on seeds ``seed ..``.

    Returns one record per (env, policy, training seed): the classical controllers (the report's ``baseline``
    and its ``rival``) have ``training_seed`` ``None``. An agent runs on the nominal env with its run's other
    ``env_kwargs`` (:meth:`rwvtol_gym.policies.Entry.env_kwargs`).
    """
    seeds = list(range(seed, seed + episodes))
    results = []
    for env_id in env_ids:
        for entry in policies_for(env_id, agents_dir):
            metrics, traces = evaluate(entry.policy, env_id, seeds, env_kwargs=entry.env_kwargs(), return_traces=True)
            results.append(
                {
                    "env_id": env_id,
                    "policy": entry.label,
                    "training_seed": entry.seed,
                    "seeds": seeds,
                    "aggregate": aggregate(metrics),
                    "episodes": metrics_to_dicts(metrics),
                    "trace": {
                        "t": traces[0].t.tolist(),
                        "position_error": traces[0].position_error.tolist(),
                        "attitude_error": traces[0].attitude_error.tolist(),
                    },
                }
            )
    return results


def across_seeds(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (env, policy): the baseline's episode aggregate, or an agent's statistics over its seeds.

    An agent's row holds, per metric of :data:`SEED_METRICS`, the IQM over training seeds with its 95 %
    stratified-bootstrap interval (:func:`rwvtol_gym.statistics.summarize`) and the worst seed.
    """
    rows: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in results:
        rows.setdefault((r["env_id"], r["policy"]), []).append(r)
    out = []
    for (env_id, policy), group in rows.items():
        row: dict[str, Any] = {"env_id": env_id, "policy": policy}
        if group[0]["training_seed"] is None:
            row["aggregate"] = group[0]["aggregate"]
        else:
            train_seeds = [g["training_seed"] for g in group]
            row["training_seeds"] = train_seeds
            row["summary"] = {
                key: asdict(summarize([seed_score(g["aggregate"], key) for g in group], train_seeds, better))
                for key, _, better, _ in SEED_METRICS
            }
            row["failure_rate"] = float(np.mean([g["aggregate"]["failure_rate"] for g in group]))
        out.append(row)
    return out


def table(results: list[dict[str, Any]], episodes: int, seed: int) -> str:
    """The generated Markdown table with a header saying how it was produced."""
    lines = [
        f"Generated by `python -m rwvtol_gym.benchmark --episodes {episodes} --seed {seed}`: "
        f"{episodes} evaluation episodes per policy on reset seeds {seed}..{seed + episodes - 1} (identical initial "
        "states and references for every policy; disjoint from every training seed), deterministic actions, "
        "default env settings (100 Hz control, RK4 at 1 kHz, 10 s episodes). Success: no termination and, over the "
        f"last second, mean position error < {SUCCESS_POSITION} m and attitude error < {SUCCESS_ATTITUDE} rad; "
        f"strict success: the same below {STRICT_POSITION} m and {STRICT_ATTITUDE} rad. Agents: each training "
        "seed is scored on the same episodes (its success rates, and the median over episodes of its final and RMS "
        "position errors); the cell is the interquartile mean over training seeds with its 95 % stratified-"
        "bootstrap confidence interval (rliable), and the worst seed is named with its values. The classical "
        "controllers (no training seed: `baseline` = the report's, `rival` = the fair rival with integral action "
        "of `baselines/rivals/`) show their rates and median errors over the episodes. Errors in m. Action change: "
        "the mean squared change of the action (each entry in [−1, 1]) from one control step to the next, median "
        "over episodes.",
        "",
        "| env | policy | seeds | success | strict success | final pos | RMS pos | action change | crashed "
        "| worst seed |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in across_seeds(results):
        env = row["env_id"].removeprefix("rwvtol/")
        if "aggregate" in row:
            a = row["aggregate"]
            lines.append(
                f"| {env} | {row['policy']} | – | {a['success_rate']:.0%} | {a['strict_success_rate']:.0%} "
                f"| {fmt(a['final_position_error']['median'])} | {fmt(a['rms_position_error']['median'])} "
                f"| {fmt(a['control_smoothness']['median'])} | {a['failure_rate']:.0%} | – |"
            )
            continue
        summ = {key: SeedSummary(**{**v, "values": tuple(v["values"]), "seeds": tuple(v["seeds"])})
                for key, v in row["summary"].items()}  # fmt: skip
        cells = [fmt_interval(summ[key], percent) for key, _, _, percent in SEED_METRICS]
        # The worst seed: lowest success, then lowest strict success, then highest final error.
        worst = min(
            range(len(row["training_seeds"])),
            key=lambda i: (
                summ["success_rate"].values[i],
                summ["strict_success_rate"].values[i],
                -summ["final_position_error"].values[i],
            ),
        )
        worst_cell = (
            f"{row['training_seeds'][worst]}: {summ['success_rate'].values[worst]:.0%} / "
            f"{summ['strict_success_rate'].values[worst]:.0%} / {fmt(summ['final_position_error'].values[worst])}"
        )
        lines.append(
            f"| {env} | {row['policy']} | {len(row['training_seeds'])} | "
            + " | ".join(cells)
            + f" | {row['failure_rate']:.0%} | {worst_cell} |"
        )
    return "\n".join(lines) + "\n"


def plot(results: list[dict[str, Any]], out: Path) -> list[Path]:
    """Error-over-time plots per env (same episode for every policy) and the per-seed spread of final errors.

    The spread plot shows, per env, each training seed's median final position error as a dot (one column per
    algorithm) and each classical controller's as a dashed line, so no seed hides behind an average. Every
    policy has its fixed colour (:func:`rwvtol_gym.plotting.policy_colour`).
    """
    from rwvtol_gym.plotting import policy_colour, pyplot

    plt = pyplot()
    paths = []
    by_env: dict[str, list[dict[str, Any]]] = {}
    for r in results:
        by_env.setdefault(r["env_id"], []).append(r)
    for env_id, rows in by_env.items():
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
        for r in rows:
            if r["training_seed"] not in (None, min(g["training_seed"] for g in rows if g["policy"] == r["policy"])):
                continue  # one curve per policy: its lowest training seed
            label = r["policy"] if r["training_seed"] is None else f"{r['policy']} (seed {r['training_seed']})"
            tr, colour = r["trace"], policy_colour(r["policy"])
            axes[0].semilogy(tr["t"], tr["position_error"], color=colour, label=label)
            axes[1].semilogy(tr["t"], tr["attitude_error"], color=colour, label=label)
        axes[0].set_ylabel("‖p − p_d‖ [m]")
        axes[1].set_ylabel("attitude error [rad]")
        for ax in axes:
            ax.set_xlabel("t [s]")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle(f"{env_id}: episode seed {rows[0]['seeds'][0]}")
        path = out / f"benchmark_{env_id.removeprefix('rwvtol/')}_errors.png"
        fig.savefig(path, dpi=100, bbox_inches="tight")
        plt.close(fig)
        paths.append(path)
    fig, axes = plt.subplots(1, len(by_env), figsize=(2.6 * len(by_env), 3.6), squeeze=False)
    for ax, (env_id, rows) in zip(axes[0], by_env.items(), strict=True):
        agents = list(dict.fromkeys(r["policy"] for r in rows if r["training_seed"] is not None))
        for r in rows:
            value = seed_score(r["aggregate"], "final_position_error")
            if r["training_seed"] is None:
                ax.axhline(value, color=policy_colour(r["policy"]), linestyle="--", linewidth=1, label=r["policy"])
            else:
                x = agents.index(r["policy"])
                ax.plot(x, value, "o", color=policy_colour(r["policy"]), alpha=0.8)
                ax.annotate(str(r["training_seed"]), (x, value), xytext=(4, 0), textcoords="offset points", fontsize=6)
        ax.axhline(STRICT_POSITION, color="tab:green", linestyle=":", linewidth=1, label="strict threshold")
        ax.set_xticks(range(len(agents)), agents)
        ax.set_xlim(-0.6, len(agents) - 0.4)
        ax.set_yscale("log")
        ax.set_title(env_id.removeprefix("rwvtol/"), fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0, 0].set_ylabel("median final position error per training seed [m]")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    path = out / "benchmark_seeds.png"
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    paths.append(path)
    return paths


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if "--robustness" in argv:  # the disturbance conditions: rwvtol_gym.robustness takes the other options
        from rwvtol_gym import robustness

        return robustness.main([a for a in argv if a != "--robustness"])
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--episodes", type=int, default=20, help="episodes per env and policy")
    p.add_argument("--seed", type=int, default=BENCHMARK_SEED, help="first reset seed of the evaluation episodes")
    p.add_argument("--env", action="append", default=None, help="env id (repeatable; default: all six)")
    p.add_argument("--out", type=Path, default=Path("results"), help="output directory")
    p.add_argument("--agents", type=Path, default=AGENTS_DIR, help="directory of shipped agents")
    p.add_argument("--update-readme", type=Path, default=None, help="README whose benchmark section to rewrite")
    p.add_argument("--robustness", action="store_true", help="run the robustness benchmark instead "
                   "(rwvtol_gym.robustness; see its --help); the other options are passed to it")  # fmt: skip
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error("--episodes must be >= 1")
    env_ids = args.env or list(rwvtol_gym.ENV_IDS)
    for env_id in env_ids:
        if env_id not in gym.registry:
            p.error(f"unknown env id {env_id!r}; choose from {list(rwvtol_gym.ENV_IDS)}")
    single_threaded_torch()
    args.out.mkdir(parents=True, exist_ok=True)
    results = run(env_ids, args.episodes, args.seed, args.agents)
    text = table(results, args.episodes, args.seed)
    (args.out / "benchmark.md").write_text(text)
    meta = {"python": sys.version.split()[0], "machine": platform.machine(), "rwvtol_gym": rwvtol_gym.__version__}
    (args.out / "benchmark.json").write_text(json_text({"meta": meta, "results": results}, indent=1))
    plot(results, args.out)
    if args.update_readme is not None:
        update_readme(args.update_readme, text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
