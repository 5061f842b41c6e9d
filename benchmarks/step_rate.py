"""Simulator speed: env-steps/s and simulated seconds per wall second, single env and native VectorEnv.

Usage::

    python benchmarks/step_rate.py [--quick] [--ppo]

For each vehicle (Hover task, default settings: RK4 at 1 kHz, 100 Hz control): a single env from
``gym.make`` (with its default wrappers) and the native VectorEnv at N = 1, 64, 1024, 4096, stepped with
pre-sampled random actions (episodes that end are reset, as training would). Each figure is the median of
``--repeats`` runs. ``--ppo`` adds PPO training throughput with the VectorEnv (through the SB3 adapter)
against ``DummyVecEnv`` of single envs, same settings, same run. This is a benchmark, not a test.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import gymnasium as gym
import numpy as np

import rwvtol_gym

VEHICLE_IDS = [f"rwvtol/{v}-Hover-v0" for v in rwvtol_gym.VEHICLES]


def single_env_rate(env_id: str, steps: int, repeats: int) -> float:
    """Median env-steps/s of ``gym.make(env_id)`` over ``repeats`` runs of ``steps`` steps."""
    env = gym.make(env_id)
    actions = np.random.default_rng(0).uniform(-0.1, 0.1, (steps,) + env.action_space.shape).astype(np.float32)
    rates = []
    for r in range(repeats):
        env.reset(seed=r)
        t0 = time.perf_counter()
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        rates.append(steps / (time.perf_counter() - t0))
    env.close()
    return statistics.median(rates)


def vector_env_rate(env_id: str, num_envs: int, steps: int, repeats: int) -> float:
    """Median env-steps/s of the native VectorEnv with ``num_envs`` rows."""
    envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.1, 0.1, (steps,) + envs.action_space.shape).astype(np.float32)
    rates = []
    for r in range(repeats):
        envs.reset(seed=r)
        t0 = time.perf_counter()
        for a in actions:
            envs.step(a)
        rates.append(steps * num_envs / (time.perf_counter() - t0))
    envs.close()
    return statistics.median(rates)


def ppo_rate(env_id: str, n_envs: int, timesteps: int, native: bool) -> float:
    """PPO training steps/s with the native VectorEnv or a DummyVecEnv of single envs."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from rwvtol_gym.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(env_id, n_envs=n_envs, seed=0) if native else make_vec_env(env_id, n_envs=n_envs, seed=0)
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=1024, n_epochs=5, seed=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(total_timesteps=timesteps)
    rate = model.num_timesteps / (time.perf_counter() - t0)
    venv.close()
    return rate


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="fewer steps and N up to 1024 (a smoke run)")
    p.add_argument("--repeats", type=int, default=3, help="runs per figure (median reported)")
    p.add_argument("--ppo", action="store_true", help="also measure PPO training throughput")
    args = p.parse_args()
    import scipy
    import torch

    print(
        f"machine: {platform.machine()}, {platform.processor() or '?'}, python {platform.python_version()}, "
        f"numpy {np.__version__}, scipy {scipy.__version__}, gymnasium {gym.__version__}, torch {torch.__version__}, "
        f"rwvtol-gym {rwvtol_gym.__version__}; threads: {torch.get_num_threads()} (torch)"
    )
    sizes = [1, 64, 1024] if args.quick else [1, 64, 1024, 4096]
    control_dt = 0.01
    print("\n| env | mode | N | env-steps/s | sim-s / wall-s |\n|---|---|---|---|---|")
    for env_id in VEHICLE_IDS:
        rate = single_env_rate(env_id, 200 if args.quick else 1000, args.repeats)
        print(f"| {env_id} | single (gym.make) | 1 | {rate:,.0f} | {rate * control_dt:,.1f} |")
        for n in sizes:
            steps = max(5, min(200, 20_000 // n)) if args.quick else max(10, min(500, 100_000 // n))
            rate = vector_env_rate(env_id, n, steps, args.repeats)
            print(f"| {env_id} | VectorEnv | {n} | {rate:,.0f} | {rate * control_dt:,.1f} |")
    if args.ppo:
        env_id = "rwvtol/Hexacopter-Hover-v0"
        n_envs, steps = 16, 8192 if args.quick else 32768
        native = ppo_rate(env_id, n_envs, steps, native=True)
        dummy = ppo_rate(env_id, n_envs, steps, native=False)
        print(f"\nPPO on {env_id}, {n_envs} envs, n_steps 128, batch 1024, 5 epochs, {steps} steps:")
        print(
            f"  native VectorEnv: {native:,.0f} steps/s; DummyVecEnv: {dummy:,.0f} steps/s; ratio {native / dummy:.1f}x"
        )


if __name__ == "__main__":
    main()
