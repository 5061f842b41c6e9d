#!/usr/bin/env python
"""Train a Stable-Baselines3 agent on an rwvtol env (a thin command line over rwvtol_gym.training).

Example:
    python train.py --algo ppo --env rwvtol/Hexacopter-Hover-v1 --timesteps 500000 \
        --out runs/ppo/rwvtol/Hexacopter-Hover-v1/seed-0
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rwvtol_gym.training import ALGOS, TrainConfig, load_hyperparams, train, write_evaluation


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algo", required=True, choices=ALGOS, help="SB3 algorithm")
    p.add_argument("--env", required=True, help="registered env id, e.g. rwvtol/Hexacopter-Hover-v1")
    p.add_argument("--timesteps", type=int, default=None, help="total env steps (default: n_timesteps of the YAML)")
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument("--n-envs", type=int, default=None, help="vehicles in the batched env (default: YAML n_envs)")
    p.add_argument(
        "--hyperparams", type=Path, default=None, help="YAML keyed by env id (default: agents/hyperparams/ALGO.yml)"
    )
    p.add_argument("--out", type=Path, default=None, help="run directory (default: runs/ALGO/ENV)")
    p.add_argument("--resume", action="store_true", help="continue from the latest checkpoint in --out")
    p.add_argument("--eval-episodes", type=int, default=20, help="harness episodes after training (0: none)")
    p.add_argument("--no-progress-bar", action="store_true", help="hide the progress bar")
    p.add_argument("--params", default=None, help="airframe preset for the env (default: the env's)")
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument(
        "--evaluate-only", action="store_true", help="only rewrite the evaluation.json of --out (no training)"
    )
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; a bad input or missing file is one line on stderr (exit 2), Ctrl-C exits 130."""
    args = parse_args(argv)
    try:
        return run(args)
    except (FileNotFoundError, ValueError) as exc:
        print(f"train.py: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        # train() saved a checkpoint and says where; a second Ctrl-C (no checkpoint) has no message
        print(f"train.py: {exc or 'interrupted'}", file=sys.stderr)
        return 130


def run(args: argparse.Namespace) -> int:
    """Train (or only evaluate) as ``args`` say."""
    if args.evaluate_only:
        if args.out is None:
            raise SystemExit("--evaluate-only needs --out RUN_DIR")
        write_evaluation(args.out, args.eval_episodes)
        print(f"wrote {args.out / 'evaluation.json'}")
        return 0
    hp_path = args.hyperparams or Path(__file__).parent / "agents" / "hyperparams" / f"{args.algo}.yml"
    hp = load_hyperparams(hp_path, args.env, args.algo)
    timesteps = args.timesteps if args.timesteps is not None else int(hp.get("n_timesteps", 100_000))
    cfg = TrainConfig(
        algo=args.algo,
        env_id=args.env,
        hyperparams=hp,
        timesteps=timesteps,
        seed=args.seed,
        n_envs=args.n_envs if args.n_envs is not None else int(hp.get("n_envs", 16)),
        out=args.out or Path("runs") / args.algo / args.env,
        resume=args.resume,
        eval_episodes=args.eval_episodes,
        progress_bar=not args.no_progress_bar,
        env_kwargs={} if args.params is None else {"params": args.params},
        threads=args.threads,
    )
    out = train(cfg)
    print(f"saved {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
