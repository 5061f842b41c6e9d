"""Simulator speed: env-steps/s and simulated seconds per wall second, single env and native VectorEnv.

Usage::

    python benchmarks/step_rate.py [--quick] [--sizes 1 64 1024 4096] [--threads-from N] [--compile-time]
                                   [--profile] [--ppo] [--reference DIR]

For each vehicle (Hover task, default settings: RK4 at 1 kHz, 100 Hz control, so one env-step is 0.01 s of
simulated time): a single env from ``gym.make`` (with its default wrappers) and the native VectorEnv at each
size, stepped with pre-sampled random actions (episodes that end are reset, as training would). Each figure
is the median of ``--repeats`` runs, printed with its target (issue 11: a single env at 1,000 simulated s per
wall s, the VectorEnv at 20,000 from N = 1024), and again per CPU second (``time.process_time``: the code's own
cost, which other processes on a shared machine inflate far less than the wall time) with the CPU time per
derivative evaluation (4 per RK4 step, everything in the step included, resets too). ``--threads-from N``
runs the batches of at least N rows across numba's threads (``rwvtol_gym.integrators.PARALLEL_MIN_ROWS``;
serial by default; the CPU time then counts every thread).

``--reference DIR`` measures another version of the package in the same run and prints the ratio of each
figure to it: ``DIR`` holds a ``rwvtol_gym/`` source tree, e.g. the last commit's from
``git archive HEAD rwvtol_gym | tar -x -C DIR``. Both versions then run in subprocesses, alternating vehicle by
vehicle, so that a change in the machine's load reaches both (the load average is printed at the start and
the end); the ratio is of the CPU-time figures. Compare ratios, not absolute figures, on a shared machine.

``--compile-time`` times a fresh process from import to its first env step, with an empty numba cache (every
kernel compiled) and again with that cache filled. ``--profile`` prints where a single env's step spends its
time (cProfile). ``--ppo`` adds PPO training throughput with the VectorEnv (through the SB3 adapter) against
``DummyVecEnv`` of single envs, same settings, same run. This is a benchmark, not a test.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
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

VEHICLE_IDS = [f"rwvtol/{v}-Hover-v{rwvtol_gym.VERSIONS[v]}" for v in rwvtol_gym.VEHICLES]
CONTROL_DT = 0.01  # s per env-step at the default 100 Hz control
EVALUATIONS_PER_STEP = 40  # 10 RK4 sub-steps of 4 derivative evaluations per env-step at the defaults
#: Targets in simulated seconds per wall second (issue 11): a single env, and the VectorEnv from TARGET_BATCH rows.
TARGET_SINGLE, TARGET_BATCHED, TARGET_BATCH = 1_000.0, 20_000.0, 1024


def single_env_rate(env_id: str, steps: int, repeats: int) -> tuple[float, float]:
    """Median env-steps per wall second and per CPU second of ``gym.make(env_id)``, ``repeats`` runs of ``steps``."""
    env = gym.make(env_id)
    actions = np.random.default_rng(0).uniform(-0.1, 0.1, (steps,) + env.action_space.shape).astype(np.float32)
    env.reset(seed=0)
    env.step(actions[0])  # compile (or load) the kernels outside the timing
    wall, cpu = [], []
    for r in range(repeats):
        env.reset(seed=r)
        t0, c0 = time.perf_counter(), time.process_time()
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        wall.append(steps / (time.perf_counter() - t0))
        cpu.append(steps / (time.process_time() - c0))
    env.close()
    return statistics.median(wall), statistics.median(cpu)


def vector_env_rate(env_id: str, num_envs: int, steps: int, repeats: int) -> tuple[float, float]:
    """Median env-steps per wall second and per CPU second of the native VectorEnv with ``num_envs`` rows."""
    envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.1, 0.1, (steps,) + envs.action_space.shape).astype(np.float32)
    envs.reset(seed=0)
    envs.step(actions[0])
    wall, cpu = [], []
    for r in range(repeats):
        envs.reset(seed=r)
        t0, c0 = time.perf_counter(), time.process_time()
        for a in actions:
            envs.step(a)
        wall.append(steps * num_envs / (time.perf_counter() - t0))
        cpu.append(steps * num_envs / (time.process_time() - c0))
    envs.close()
    return statistics.median(wall), statistics.median(cpu)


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


def measure(env_id: str, sizes: list[int], quick: bool, repeats: int) -> dict[str, tuple[float, float]]:
    """(wall, CPU) env-steps/s of the single env (key ``"single"``) and of the VectorEnv per size (``str(N)``)."""
    rates = {"single": single_env_rate(env_id, 500 if quick else 3000, repeats)}
    for n in sizes:
        steps = max(5, min(200, 40_000 // n)) if quick else max(20, min(1000, 400_000 // n))
        rates[str(n)] = vector_env_rate(env_id, n, steps, repeats)
    return rates


def measure_in_subprocess(tree: str, env_id: str, args: argparse.Namespace, sizes: list[int]) -> dict[str, list]:
    """:func:`measure` in a fresh interpreter that imports ``rwvtol_gym`` from the source tree ``tree``."""
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", env_id, "--repeats", str(args.repeats),
           "--sizes", *map(str, sizes)] + (["--quick"] if args.quick else [])  # fmt: skip
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([tree, os.environ.get("PYTHONPATH", "")]))
    if args.threads_from is not None:
        env["RWVTOL_PARALLEL_MIN_ROWS"] = str(args.threads_from)
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True, cwd=tempfile.gettempdir())
    return json.loads(out.stdout.strip().splitlines()[-1])


def print_rows(env_id: str, rates: dict[str, list], reference: dict[str, list] | None) -> None:
    """The table rows of one vehicle: figures, target, share of the target, ratio to the reference.

    The wall-clock figures are what a user sees; the CPU-time ones (``process_time``) are the code's own cost,
    which other processes on the machine inflate far less, so the ratio to the reference uses them.
    """
    for key, (wall, cpu) in rates.items():
        n = 1 if key == "single" else int(key)
        target = TARGET_SINGLE if key == "single" else (TARGET_BATCHED if n >= TARGET_BATCH else None)
        mode = "single (gym.make)" if key == "single" else "VectorEnv"
        goal = f"{target:,.0f} | {wall * CONTROL_DT / target:.2f}" if target else "– | –"
        ns_eval = f"{1e9 / (cpu * EVALUATIONS_PER_STEP):.0f}"
        ref = f" {cpu / reference[key][1]:.2f}x |" if reference else ""
        print(f"| {env_id} | {mode} | {n} | {wall:,.0f} | {wall * CONTROL_DT:,.1f} | {goal} | {cpu:,.0f} | "
              f"{ns_eval} |{ref}", flush=True)  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="fewer steps and N up to 1024 (a smoke run)")
    p.add_argument("--repeats", type=int, default=3, help="runs per figure (median reported)")
    p.add_argument("--sizes", type=int, nargs="+", help="VectorEnv sizes (default 1 64 1024 4096; quick: to 1024)")
    p.add_argument("--threads-from", type=int, help="run the batches of at least this many rows on threads")
    p.add_argument("--reference", metavar="DIR", help="a rwvtol_gym source tree to measure alongside, for ratios")
    p.add_argument("--compile-time", action="store_true", help="time the first step with an empty numba cache")
    p.add_argument("--profile", action="store_true", help="print a cProfile of the single env's step")
    p.add_argument("--ppo", action="store_true", help="also measure PPO training throughput")
    p.add_argument("--worker", help=argparse.SUPPRESS)  # internal: measure one env id, print JSON
    args = p.parse_args()
    sizes = args.sizes or ([1, 64, 1024] if args.quick else [1, 64, 1024, 4096])
    if args.worker:
        print(json.dumps(measure(args.worker, sizes, args.quick, args.repeats)))
        return
    import scipy
    import torch

    if args.threads_from is not None:
        integrators.PARALLEL_MIN_ROWS = args.threads_from
    print(
        f"machine: {platform.machine()}, {platform.processor() or '?'}, {os.cpu_count()} CPUs, python "
        f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, numba {numba.__version__} "
        f"({numba.config.NUMBA_NUM_THREADS} threads), gymnasium {gym.__version__}, torch {torch.__version__}, "
        f"rwvtol-gym {rwvtol_gym.__version__}; load average {os.getloadavg()[0]:.2f}; RK4 across threads from "
        f"N = {integrators.PARALLEL_MIN_ROWS or 'never'}" + (f"; reference: {args.reference}" if args.reference else "")
    )
    ref_col = " x reference (CPU) |" if args.reference else ""
    print(
        "\n| env | mode | N | env-steps/s | sim-s / wall-s | target sim-s / wall-s | of target | env-steps / CPU-s "
        f"| ns / evaluation (CPU) |{ref_col}\n|---|---|---|---|---|---|---|---|---|{'---|' if args.reference else ''}"
    )
    here = os.path.dirname(os.path.dirname(os.path.abspath(rwvtol_gym.__file__)))
    for env_id in VEHICLE_IDS:
        if args.reference:
            rates = measure_in_subprocess(here, env_id, args, sizes)
            reference = measure_in_subprocess(os.path.abspath(args.reference), env_id, args, sizes)
        else:
            rates, reference = measure(env_id, sizes, args.quick, args.repeats), None
        print_rows(env_id, rates, reference)
    print(f"\nload average at the end: {os.getloadavg()[0]:.2f}")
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
