#!/usr/bin/env python
"""Compare the report's controller and a shipped PPO agent on the same episodes, in calm air and in wind.

    python examples/03_compare_under_wind.py                # 10 episodes per condition
    python examples/03_compare_under_wind.py --episodes 3

"wind" is one of the named conditions of rwvtol_gym.disturbances (a steady wind with Dryden gusts and the drag
it causes); ``python -m rwvtol_gym.robustness`` runs every condition on every env.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym

from baselines import make_baseline
from rwvtol_gym.evaluation import aggregate, evaluate
from rwvtol_gym.training import load_agent

AGENT = Path(__file__).resolve().parent.parent / "agents" / "ppo" / "rwvtol" / "TiltQuad-Hover-v0" / "seed-0"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--agent", type=Path, default=AGENT, help="a run directory (model.zip, config.yml, ...)")
    parser.add_argument("--episodes", type=int, default=10, help="episodes per policy and condition")
    args = parser.parse_args(argv)

    agent = load_agent(args.agent)
    env_id = agent.env_id
    # The agent flies its env as it was trained (here reward weights and the position-error integral in its
    # observation); the controller flies the registered env. Neither option changes the dynamics or the reset
    # draws, so both fly the same episodes.
    policies = {"baseline": make_baseline(gym.make(env_id)), "PPO": agent}
    options = {"baseline": {}, "PPO": dict(agent.env_kwargs)}
    seeds = range(10_000, 10_000 + args.episodes)
    print(f"{env_id}, {args.episodes} episodes each (seeds {seeds.start}..)")
    print(f"{'policy':<10}{'condition':<11}{'success':>8}{'failure':>9}{'final pos. err [m]':>20}")
    for condition in ("nominal", "wind"):
        for name, policy in policies.items():
            env_kwargs = dict(options[name])
            if condition == "wind":
                env_kwargs["disturbances"] = "wind"
            summary = aggregate(evaluate(policy, env_id, seeds=seeds, env_kwargs=env_kwargs))
            print(
                f"{name:<10}{condition:<11}{summary['success_rate']:>8.0%}{summary['failure_rate']:>9.0%}"
                f"{summary['final_position_error']['mean']:>20.4f}"
            )


if __name__ == "__main__":
    main()
