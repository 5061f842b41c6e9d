"""Simulator speed: env-steps/s and simulated seconds per wall second, single env and native VectorEnv.

Usage::

    python benchmarks/step_rate.py [--quick] [--sizes 1 64 1024 4096] [--threads-from N] [--compile-time]
                                   [--profile] [--ppo]

For each vehicle (Hover task, default settings: RK4 at 1 kHz, 100 Hz control, so one env-step is 0.01 s of
simulated time): a single env from ``gym.make`` (with its default wrappers) and the native VectorEnv at each
size, stepped with pre-sampled random actions (episodes that end are reset, as training would). Each figure
is the median of ``--repeats`` runs. ``--threads-from N`` runs the RK4 of batches of at least N rows across
numba's threads (``rwvtol_gym.integrators.PARALLEL_MIN_ROWS``; serial by default).

``--compile-time`` times a fresh process from import to its first env step, with an empty numba cache (every
kernel compiled) and again with that cache filled. ``--profile`` prints where a single env's step spends its
time (cProfile). ``--ppo`` adds PPO training throughput with the VectorEnv (through the SB3 adapter) against
``DummyVecEnv`` of single envs, same settings, same run. This is a benchmark, not a test.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import platform
import pstats
import statistics
import subprocess
import sys
import tempfile
import time

import gymnasium as gym
import numba
import numpy as np

import rwvtol_gym
from rwvtol_gym import integrators

VEHICLE_IDS = [f"rwvtol/{v}-Hover-v0" for v in rwvtol_gym.VEHICLES]
CONTROL_DT = 0.01  # s per env-step at the default 100 Hz control


def single_env_rate(env_id: str, steps: int, repeats: int) -> float:
    """Median env-steps/s of ``gym.make(env_id)`` over ``repeats`` runs of ``steps`` steps."""
    env = gym.make(env_id)
    actions = np.random.default_rng(0).uniform(-0.1, 0.1, (steps,) + env.action_space.shape).astype(np.float32)
    env.reset(seed=0)
    env.step(actions[0])  # compile (or load) the kernels outside the timing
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
    envs.reset(seed=0)
    envs.step(actions[0])
    rates = []
    for r in range(repeats):
        envs.reset(seed=r)
        t0 = time.perf_counter()
        for a in actions:
            envs.step(a)
        rates.append(steps * num_envs / (time.perf_counter() - t0))
    envs.close()
    return statistics.median(rates)


def compile_times(env_id: str) -> tuple[float, float]:
    """Seconds from a fresh interpreter's import to its first env step: empty numba cache, then filled."""
    code = (
        "import time; t = time.perf_counter()\n"
        "import gymnasium as gym, numpy as np, rwvtol_gym\n"
        f"env = gym.make({env_id!r}); env.reset(seed=0); env.step(np.zeros(env.action_space.shape, np.float32))\n"
        f"envs = gym.make_vec({env_id!r}, num_envs=2, vectorization_mode='vector_entry_point'); envs.reset(seed=0)\n"
        "envs.step(np.zeros(envs.action_space.shape, np.float32))\n"
        "print(time.perf_counter() - t)\n"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = [float(subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True,
                                    text=True).stdout.split()[-1]) for _ in range(2)]  # fmt: skip
    return out[0], out[1]


def profile_single_env(env_id: str, steps: int) -> str:
    """cProfile of ``steps`` single-env steps, top functions by own time."""
    env = gym.make(env_id)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-0.1, 0.1, (steps,) + env.action_space.shape).astype(np.float32)
    env.step(actions[0])
    profiler = cProfile.Profile()
    profiler.enable()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    profiler.disable()
    text = io.StringIO()
    pstats.Stats(profiler, stream=text).sort_stats("tottime").print_stats(14)
    return text.getvalue()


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
    p.add_argument("--sizes", type=int, nargs="+", help="VectorEnv sizes (default 1 64 1024 4096; quick: to 1024)")
    p.add_argument("--threads-from", type=int, help="run the RK4 of batches of at least this many rows on threads")
    p.add_argument("--compile-time", action="store_true", help="time the first step with an empty numba cache")
    p.add_argument("--profile", action="store_true", help="print a cProfile of the single env's step")
    p.add_argument("--ppo", action="store_true", help="also measure PPO training throughput")
    args = p.parse_args()
    import scipy
    import torch

    if args.threads_from is not None:
        integrators.PARALLEL_MIN_ROWS = args.threads_from
    print(
        f"machine: {platform.machine()}, {platform.processor() or '?'}, {os.cpu_count()} CPUs, python "
        f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, numba {numba.__version__} "
        f"({numba.config.NUMBA_NUM_THREADS} threads), gymnasium {gym.__version__}, torch {torch.__version__}, "
        f"rwvtol-gym {rwvtol_gym.__version__}; load average {os.getloadavg()[0]:.2f}; RK4 across threads from "
        f"N = {integrators.PARALLEL_MIN_ROWS or 'never'}"
    )
    sizes = args.sizes or ([1, 64, 1024] if args.quick else [1, 64, 1024, 4096])
    print("\n| env | mode | N | env-steps/s | sim-s / wall-s |\n|---|---|---|---|---|")
    for env_id in VEHICLE_IDS:
        rate = single_env_rate(env_id, 500 if args.quick else 3000, args.repeats)
        print(f"| {env_id} | single (gym.make) | 1 | {rate:,.0f} | {rate * CONTROL_DT:,.1f} |", flush=True)
        for n in sizes:
            steps = max(5, min(200, 40_000 // n)) if args.quick else max(20, min(1000, 400_000 // n))
            rate = vector_env_rate(env_id, n, steps, args.repeats)
            print(f"| {env_id} | VectorEnv | {n} | {rate:,.0f} | {rate * CONTROL_DT:,.1f} |", flush=True)
    if args.compile_time:
        print("\n| env | first step, empty numba cache (s) | first step, cached (s) |\n|---|---|---|")
        for env_id in VEHICLE_IDS:
            cold, warm = compile_times(env_id)
            print(f"| {env_id} | {cold:.1f} | {warm:.2f} |", flush=True)
    if args.profile:
        for env_id in VEHICLE_IDS:
            print(f"\nProfile of {env_id}, single env:\n{profile_single_env(env_id, 3000)}")
    if args.ppo:
        env_id = "rwvtol/Hexacopter-Hover-v1"
        n_envs, steps = 16, 8192 if args.quick else 32768
        native = ppo_rate(env_id, n_envs, steps, native=True)
        dummy = ppo_rate(env_id, n_envs, steps, native=False)
        print(f"\nPPO on {env_id}, {n_envs} envs, n_steps 128, batch 1024, 5 epochs, {steps} steps:")
        print(
            f"  native VectorEnv: {native:,.0f} steps/s; DummyVecEnv: {dummy:,.0f} steps/s; ratio {native / dummy:.1f}x"
        )


if __name__ == "__main__":
    main()
