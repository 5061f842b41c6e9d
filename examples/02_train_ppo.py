#!/usr/bin/env python
"""Train PPO on an rwvtol env with the shipped recipe, then score it with the evaluation harness.

    python examples/02_train_ppo.py                        # 200k steps: a few minutes on a laptop CPU
    python examples/02_train_ppo.py --timesteps 2048       # a smoke test (what CI runs)
    RWVTOL_EXAMPLE_TIMESTEPS=2048 python examples/02_train_ppo.py

The recipes' full budgets (agents/hyperparams/ppo.yml, 1-5 M steps) are what hovers well; this example shows
the calls, not a good agent. ``train.py`` is the same call as a command line.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

from rwvtol_gym.evaluation import aggregate, evaluate
from rwvtol_gym.training import TrainConfig, load_agent, load_hyperparams, train

RECIPES = Path(__file__).resolve().parent.parent / "agents" / "hyperparams" / "ppo.yml"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="rwvtol/Hexacopter-Hover-v1")
    parser.add_argument(
        "--timesteps",
        type=int,
        default=int(os.environ.get("RWVTOL_EXAMPLE_TIMESTEPS", 200_000)),
        help="environment steps (default: $RWVTOL_EXAMPLE_TIMESTEPS or 200000)",
    )
    parser.add_argument("--n-envs", type=int, default=16, help="vehicles in the batched training env")
    parser.add_argument("--episodes", type=int, default=5, help="evaluation episodes")
    parser.add_argument("--out", type=Path, default=None, help="run directory (default: a temporary one)")
    args = parser.parse_args(argv)

    hyperparams = load_hyperparams(RECIPES, args.env, "ppo")
    # A rollout of n_steps x n_envs must fit the budget at least once, or PPO never updates.
    hyperparams["n_steps"] = min(hyperparams["n_steps"], max(16, args.timesteps // args.n_envs))
    hyperparams["batch_size"] = min(hyperparams["batch_size"], hyperparams["n_steps"] * args.n_envs)
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp) / "run"
        cfg = TrainConfig(
            algo="ppo",
            env_id=args.env,
            hyperparams=hyperparams,
            timesteps=args.timesteps,
            n_envs=args.n_envs,
            out=out,
            eval_episodes=0,  # scored below with the harness instead
            progress_bar=False,
        )
        run_dir = train(cfg)
        kept = "" if args.out else " (a temporary directory: pass --out to keep the run)"
        print(f"trained {args.timesteps} steps into {run_dir}{kept}")

        # load_agent applies the run's VecNormalize statistics itself and records the training env kwargs.
        agent = load_agent(run_dir)
        # Seeds 10000.. are outside those training used: the same seeds give every policy the same episodes.
        metrics = evaluate(agent, args.env, seeds=range(10_000, 10_000 + args.episodes), env_kwargs=agent.env_kwargs)
        summary = aggregate(metrics)
        print(
            f"{args.env}: success {summary['success_rate']:.0%}, failure {summary['failure_rate']:.0%}, "
            f"mean final position error {summary['final_position_error']['mean']:.3f} m"
        )


if __name__ == "__main__":
    main()
