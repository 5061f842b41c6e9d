#!/usr/bin/env python
"""First steps: make an rwvtol env and fly the report's classical controller through one episode.

python examples/01_fly_baseline.py                      # the tilting quadrotor, hover
python examples/01_fly_baseline.py --env rwvtol/Hexacopter-Track-v1
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import rwvtol_gym  # noqa: F401  (registers the rwvtol/* ids)
from baselines import make_baseline


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="rwvtol/TiltQuad-Hover-v0", choices=rwvtol_gym.ENV_IDS)
    parser.add_argument("--seed", type=int, default=0, help="reset seed (the random initial state and setpoint)")
    args = parser.parse_args(argv)

    env = gym.make(args.env)
    obs, info = env.reset(seed=args.seed)
    # The controller reads the env's parameters and observation layout, and has SB3's predict, so the same
    # loop (and rwvtol_gym.evaluation.evaluate) runs a trained agent.
    controller = make_baseline(env)
    episode_return, steps = 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated):
        action, _ = controller.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        episode_return += reward
        steps += 1
        if steps % 250 == 0:
            print(f"t = {info['time']:5.2f} s   |p - p_d| = {info['position_error']:.4f} m")
    print(
        f"{args.env}: {steps} steps, return {episode_return:.1f}, final position error "
        f"{info['position_error']:.4f} m, termination: {info['termination_reason'] or 'none (time limit)'}"
    )
    env.close()


if __name__ == "__main__":
    main()
