"""Simulator speed: env-steps/s and simulated seconds per wall second, single env and native VectorEnv.

Usage::

    python benchmarks/step_rate.py [--quick] [--sizes 1 64 1024 4096] [--threads-from N] [--compile-time]
                                   [--profile] [--ppo] [--peers] [--randomised] [--reference DIR]
                                   [--update-readme README.md]

For each vehicle (Hover task, default settings: RK4 at 1 kHz, 100 Hz control, so one env-step is 0.01 s of
simulated time): a single env from ``gym.make`` (with its default wrappers) and the native VectorEnv at each
size, stepped with pre-sampled random actions (episodes that end are reset, as training would). Each figure
is the median of ``--repeats`` runs, printed with its target (issue 11: a single env at 1,000 simulated s per
wall s, the VectorEnv at 20,000 from N = 1024), and again per CPU second (``time.process_time``: the code's own
cost, which other processes on a shared machine inflate far less than the wall time) with the CPU time per
derivative evaluation (4 per RK4 step, everything in the step included, resets too). ``--threads-from N``
sets the batch size from which the RK4 runs across numba's threads (``rwvtol_gym.integrators.PARALLEL_MIN_ROWS``;
default 1024 with two or more threads; ``never``: serial; the CPU time then counts every thread).

``--reference DIR`` measures another version of the package in the same run and prints the ratio of each
figure to it: ``DIR`` holds a ``rwvtol_gym/`` source tree, e.g. the last commit's from
``git archive HEAD rwvtol_gym | tar -x -C DIR``. Both versions then run in subprocesses, alternating vehicle by
vehicle, so that a change in the machine's load reaches both (the load average is printed at the start and
the end); the ratio is of the CPU-time figures. Compare ratios, not absolute figures, on a shared machine.

``--randomised`` measures the VectorEnv at N = 1024 (``TARGET_BATCH``) per vehicle under per-episode parameter
randomisation (``disturbances="mismatch"``: ±20 % mass, inertias, thrust and drag coefficients, arm length)
against the nominal env, alternating run by run, and prints both rates and their ratio (CPU time) against the
target of issue 14 (randomised within 1.5x of nominal).

``--compile-time`` times a fresh process from import to its first env step, with an empty numba cache (every
kernel compiled) and again with that cache filled. ``--profile`` prints where a single env's step spends its
time (cProfile).

``--ppo`` measures PPO training on Hexacopter-Hover with the shipped recipe (``agents/hyperparams/ppo.yml``:
its n_envs, n_steps, batch size, epochs, gSDE, network and VecNormalize; one torch thread, as ``train.py``):
env-steps/s of ``model.learn`` over 3 rollouts (2 with ``--quick``) with the native VectorEnv through the SB3
adapter against SB3's ``DummyVecEnv`` of ``gym.make`` copies, alternating, and the ratio (target 2x). Each
run's time is split into collection (``env.step``; the policy's forward pass and the buffer) and the update
(``train()``), which says what torch costs; then a table of settings at equal work (torch threads 1 vs 2,
batch size, network size), each one change to the recipe.

``--peers`` measures the peers that are installed, each in its own interpreter, and prints rwvtol's
Hexacopter figures over theirs (a peer that is not installed gets a line saying so). They are optional,
benchmark-only installs, not dependencies of this project:

- crazyflow (JAX): ``pip install crazyflow`` (about 60 packages, JAX and MuJoCo among them);
- PyFlyt (PyBullet): ``pip install --no-deps PyFlyt pybullet pettingzoo`` (PyFlyt's own requirements would
  downgrade numpy below 2; it runs with numpy 2). gym-pybullet-drones is not on PyPI.

``--update-readme README.md`` also writes the run's output (the tables and the load) into the README's
section between ``<!-- speed:start -->`` and ``<!-- speed:end -->``. This is a benchmark, not a test.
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
from pathlib import Path
from typing import Any

import gymnasium as gym
import numba
import numpy as np

import rwvtol_gym
from rwvtol_gym import integrators
from rwvtol_gym.tables import update_readme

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


def single_step_layers(env_id: str, steps: int, repeats: int) -> dict[str, float | None]:
    """CPU µs per single-env step, layer by layer from ``gym.make``'s wrappers down to the compiled step.

    Each layer flies ``steps`` steps (at most an episode's 1,000) of a hover at the trim action from the nominal
    initial state, so that no episode ends inside a timing; median of ``repeats`` interleaved runs: ``gym.make``
    (the default wrappers), ``env.step`` (the env alone: the action checks and the ``info`` dict),
    ``sim.advance`` (the Python around the compiled call: the buffers and its 18 arguments), the compiled call
    through numba's dispatcher, and the same call through its compiled entry point, which skips the
    dispatcher's typing of the arguments (``None`` where numba does not expose it). The differences between
    layers are what each costs.
    """
    env = gym.make(env_id)
    core = env.unwrapped
    sim = core.sim
    action = sim.trim_action.astype(np.float32)
    batch = action[None]

    def kernel_call() -> tuple[Any, tuple[Any, ...]]:
        return sim.control_step_call(batch, np.empty((1, sim._obs_base_size), np.float32), core._out, core._reason)

    kernel, args = kernel_call()
    kernel(*args)  # compile (or load) outside the timing
    try:
        entry = kernel.overloads[tuple(numba.typeof(a) for a in args)].entry_point
    except (AttributeError, KeyError):
        entry = None
    layers = {"gym.make": env.step, "env.step": core.step, "sim.advance": None, "compiled, dispatched": kernel}
    if entry is not None:
        layers["compiled, no dispatch"] = entry
    times: dict[str, list[float]] = {name: [] for name in layers}
    for _ in range(repeats):
        for name, fn in layers.items():  # interleaved, so that a change in the machine's load reaches each
            env.reset(seed=0, options={"initial_state": "nominal"})
            _, args = kernel_call()  # the sim's buffers after the reset, built outside the timing
            c0 = time.process_time()
            if name in ("gym.make", "env.step"):
                for _ in range(steps):
                    fn(action)
            elif name == "sim.advance":
                for _ in range(steps):
                    sim.advance(batch, core._out, core._reason)
            else:
                for _ in range(steps):
                    fn(*args)
            times[name].append((time.process_time() - c0) / steps * 1e6)
    env.close()
    out: dict[str, float | None] = {name: statistics.median(t) for name, t in times.items()}
    out.setdefault("compiled, no dispatch", None)
    return out


def layers_report(steps: int, repeats: int) -> str:
    """The single-env step split into layers (see :func:`single_step_layers`), per vehicle."""
    lines = [
        f"Single env, where a step's CPU time goes ({steps} steps of a hover at the trim action per layer, median of "
        f"{repeats} interleaved runs; each column adds one layer around the one to its right; µs per step):\n",
        "| env | gym.make | env.step | sim.advance | compiled, dispatched | compiled, no dispatch | wrappers "
        "| env shell (checks, info) | advance's Python | numba dispatch |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for env_id in VEHICLE_IDS:
        t = single_step_layers(env_id, steps, repeats)
        bare = t["compiled, no dispatch"]
        cells = [
            t["gym.make"],
            t["env.step"],
            t["sim.advance"],
            t["compiled, dispatched"],
            bare,
            t["gym.make"] - t["env.step"],
            t["env.step"] - t["sim.advance"],
            t["sim.advance"] - t["compiled, dispatched"],
            None if bare is None else t["compiled, dispatched"] - bare,
        ]
        lines.append(f"| {env_id} | " + " | ".join("–" if c is None else f"{c:.2f}" for c in cells) + " |")
    return "\n".join(lines) + "\n"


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


PPO_ENV_ID = "rwvtol/Hexacopter-Hover-v1"
PPO_HYPERPARAMS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "agents", "hyperparams",
                               "ppo.yml")  # fmt: skip
TARGET_PPO_RATIO = 2.0  # issue 11: PPO env-steps/s with the native VectorEnv over DummyVecEnv
#: Settings compared at equal work (the same rollouts of the same samples, the same epochs), each a change to the
#: shipped recipe: torch threads, minibatch size (fewer or more gradient steps per epoch), hidden layer widths.
PPO_SETTINGS = [
    ("recipe (1 thread, batch 1024, net 64-64)", {}),
    ("2 torch threads", {"threads": 2}),
    ("batch 256", {"batch_size": 256}),
    ("batch 4096", {"batch_size": 4096}),
    ("net 128-128", {"net_arch": [128, 128]}),
    ("net 256-256", {"net_arch": [256, 256]}),
]


def ppo_model(env_id: str, native: bool, threads: int = 1, batch_size: int | None = None,
              net_arch: list[int] | None = None, seed: int = 0) -> Any:  # fmt: skip
    """PPO with the shipped recipe for ``env_id`` (``agents/hyperparams/ppo.yml``) as ``train.py`` builds it.

    The same n_envs, n_steps, batch size, epochs, learning-rate schedule, gSDE, network, env kwargs and
    ``VecNormalize``; without the evaluation, checkpoint and curriculum callbacks (they do not run in a rollout
    or an update). ``native`` picks the VectorEnv through the SB3 adapter (``VecMonitor`` over it, as training
    does) or SB3's ``DummyVecEnv`` of ``gym.make`` copies (``make_vec_env``: a ``Monitor`` each).
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from rwvtol_gym.envs.sb3 import make_sb3_vec_env
    from rwvtol_gym.training import ALGO_KWARGS, learning_rate, load_hyperparams, resolve_policy

    torch.set_num_threads(threads)
    hp = load_hyperparams(PPO_HYPERPARAMS, env_id, "ppo")
    n_envs, env_kwargs = int(hp["n_envs"]), dict(hp.get("env_kwargs") or {})
    if native:
        venv = VecMonitor(make_sb3_vec_env(env_id, n_envs=n_envs, seed=seed, **env_kwargs))
    else:
        venv = make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs)
    normalize = hp.get("normalize", True)
    if normalize:
        venv = VecNormalize(venv, gamma=hp.get("gamma", 0.99), **(normalize if isinstance(normalize, dict) else {}))
    layout = venv.get_attr("observation_layout")[0]  # as train() reads it, from the env it built
    policy, policy_kwargs = resolve_policy("ppo", hp.get("policy", "MlpPolicy"), hp.get("policy_kwargs"), layout)
    if net_arch is not None:
        policy_kwargs["net_arch"] = net_arch
    kwargs = {k: v for k, v in hp.items() if k in ALGO_KWARGS["ppo"] and k not in ("policy_kwargs", "learning_rate")}
    if batch_size is not None:
        kwargs["batch_size"] = batch_size
    return PPO(policy, venv, seed=seed, device="cpu", policy_kwargs=policy_kwargs,
               learning_rate=learning_rate(hp.get("learning_rate", 3e-4)), **kwargs)  # fmt: skip


def timed_learn(model: Any, rollouts: int) -> dict[str, float]:
    """Wall and CPU seconds of ``model.learn`` for ``rollouts`` rollouts and updates, split into their parts.

    One untimed rollout and update first (kernels, torch's first calls). Then ``learn`` runs ``rollouts``
    times collection then ``train()``: ``update`` is the time in ``train()`` (the epochs of minibatch gradient
    steps), ``rollout`` the rest (collection: the policy's forward pass per step, the buffer, the env), of which
    ``env`` is in ``env.step`` (the VecEnv with its wrappers, normalisation included). CPU times
    (``process_time``) count every thread of the process.
    """
    per_rollout = model.n_envs * model.n_steps
    model.learn(total_timesteps=per_rollout)
    spent = dict.fromkeys(("update", "update_cpu", "env"), 0.0)
    train, step = model.train, model.env.step

    def timed(fn: Any, key: str, cpu_key: str | None) -> Any:
        def wrapper(*a: Any) -> Any:
            t0, c0 = time.perf_counter(), time.process_time()
            out = fn(*a)
            spent[key] += time.perf_counter() - t0
            if cpu_key:
                spent[cpu_key] += time.process_time() - c0
            return out

        return wrapper

    model.train, model.env.step = timed(train, "update", "update_cpu"), timed(step, "env", None)
    t0, c0 = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=rollouts * per_rollout)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    model.train, model.env.step = train, step
    model.env.close()
    steps = rollouts * per_rollout
    return {
        "steps": steps, "rate": steps / wall, "rate_cpu": steps / cpu,
        "rollout": (wall - spent["update"]) / rollouts, "env": spent["env"] / rollouts,
        "update": spent["update"] / rollouts, "update_cpu": spent["update_cpu"] / rollouts,
        "update_share": spent["update"] / wall,
    }  # fmt: skip


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table (header, separator, rows), one line each, ending in a newline."""
    lines = [header, ["---"] * len(header), *rows]
    return "".join("| " + " | ".join(cells) + " |\n" for cells in lines)


def ppo_report(env_id: str, rollouts: int, repeats: int) -> str:
    """PPO throughput, native VectorEnv against DummyVecEnv (recipe settings), and the settings at equal work.

    The two VecEnvs alternate ``repeats`` times (medians), so a change of the machine's load reaches both.
    """
    import torch

    threads_before = torch.get_num_threads()
    runs: dict[bool, list[dict[str, float]]] = {True: [], False: []}
    for _ in range(repeats):
        for native in (True, False):
            runs[native].append(timed_learn(ppo_model(env_id, native), rollouts))
    med = {native: {k: statistics.median(r[k] for r in rs) for k in rs[0]} for native, rs in runs.items()}
    probe = ppo_model(env_id, True)
    n_envs, n_steps, batch, epochs = probe.n_envs, probe.n_steps, probe.batch_size, probe.n_epochs
    net = "-".join(map(str, probe.policy.net_arch["pi"] if isinstance(probe.policy.net_arch, dict)
                        else probe.policy.net_arch))  # fmt: skip
    probe.env.close()
    ratio = med[True]["rate"] / med[False]["rate"]
    ratio_cpu = med[True]["rate_cpu"] / med[False]["rate_cpu"]
    collect = med[False]["rollout"] / med[True]["rollout"]
    torch_time = med[True]["rollout"] - med[True]["env"] + med[True]["update"]
    torch_share = torch_time / (med[True]["rollout"] + med[True]["update"])
    bound = (med[False]["rollout"] + med[False]["update"]) / torch_time
    text = (
        f"PPO on {env_id}, the shipped recipe ({n_envs} envs, n_steps {n_steps}, batch {batch}, {epochs} epochs, "
        f"net {net}, gSDE, VecNormalize; 1 torch thread): {rollouts} rollouts of {n_envs * n_steps} steps after one "
        f"untimed, median of {repeats} alternating runs.\n\n"
    )
    rows = []
    for native in (True, False):
        m = med[native]
        rows.append([
            "native VectorEnv (SB3 adapter)" if native else "DummyVecEnv of gym.make", f"{m['rate']:,.0f}",
            f"{m['rate_cpu']:,.0f}", f"{m['rollout'] * 1e3:,.0f}", f"{m['env'] * 1e3:,.0f}",
            f"{(m['rollout'] - m['env']) * 1e3:,.0f}", f"{m['update'] * 1e3:,.0f}", f"{m['update_share']:.0%}",
        ])  # fmt: skip
    text += markdown_table(
        ["VecEnv", "env-steps/s", "env-steps / CPU-s", "rollout (ms)", "of it env.step (ms)",
         "of it policy + buffer (ms)", "update (ms)", "update share of time"], rows)  # fmt: skip
    verdict = "met" if ratio >= TARGET_PPO_RATIO else "not met"
    text += (
        f"\nRatio native / DummyVecEnv: {ratio:.2f}x wall ({ratio_cpu:.2f}x CPU), target {TARGET_PPO_RATIO:.0f}x: "
        f"{verdict}. Collection alone is {collect:.1f}x faster; the update (torch, identical for both) is "
        f"{med[True]['update'] * 1e3:,.0f} ms per rollout of {n_envs * n_steps} steps, "
        f"{med[True]['update'] * 1e3 / (epochs * -(-n_envs * n_steps // batch)):.1f} ms per gradient step of "
        f"{batch} samples, and the policy's forward pass and the buffer "
        f"{(med[True]['rollout'] - med[True]['env']) * 1e3:,.0f} ms: torch is {torch_share:.0%} of the native "
        f"run's time, so even an env.step that cost nothing would reach {bound:.2f}x.\n\n"
    )
    rows = []
    base = None
    for name, change in PPO_SETTINGS:
        r = timed_learn(ppo_model(env_id, True, **change), rollouts)
        base = base or r
        grad_steps = epochs * -(-n_envs * n_steps // change.get("batch_size", batch))
        rows.append([name, f"{grad_steps}", f"{r['rate']:,.0f}", f"{r['rate'] / base['rate']:.2f}x",
                     f"{r['rollout'] * 1e3:,.0f}", f"{r['update'] * 1e3:,.0f}", f"{r['update_cpu'] * 1e3:,.0f}",
                     f"{r['update'] * 1e3 / grad_steps:.1f}"])  # fmt: skip
    torch.set_num_threads(threads_before)
    text += (
        f"Settings at equal work (native VectorEnv; each row changes one setting of the recipe; {rollouts} rollouts, "
        f"{epochs} epochs over each; a smaller batch means more gradient steps, which can change what training "
        "reaches: equal work, not equal quality):\n\n"
    )
    text += markdown_table(
        ["setting", "gradient steps / update", "env-steps/s", "x recipe", "rollout (ms)", "update (ms)",
         "update CPU (ms)", "ms / gradient step"], rows)  # fmt: skip
    return text


#: Crazyflow's Crazyflie 2.1 hover rotor speed (RPM): its rpm2thrust polynomial equal to m g / 4 (43.4 g).
CRAZYFLOW_HOVER_RPM = 15_900.0


def crazyflow_rate(n_worlds: int, control_steps: int, repeats: int) -> tuple[float, float]:
    """Median simulated seconds per wall second and per CPU second of crazyflow's ``Sim`` with ``n_worlds``.

    First-principles dynamics driven by rotor speeds, RK4 at crazyflow's default 500 Hz; each control step sets
    the hover rotor speeds and advances 0.01 s (5 sub-steps), as an env-step at 100 Hz control would. JAX on the
    CPU in float32 (its default); compiled outside the timing; ``block_until_ready`` before the clock stops.
    """
    import jax
    import jax.numpy as jnp
    from crazyflow.control import Control
    from crazyflow.dynamics import Dynamics
    from crazyflow.sim import Sim
    from crazyflow.sim.integration import Integrator

    sim = Sim(n_worlds=n_worlds, dynamics=Dynamics.first_principles, control=Control.rotor_vel,
              integrator=Integrator.rk4, freq=500)  # fmt: skip
    sub_steps = sim.freq // 100
    command = jnp.full((n_worlds, 1, 4), CRAZYFLOW_HOVER_RPM)
    sim.rotor_vel_control(command)
    sim.step(sub_steps)
    jax.block_until_ready(sim.data)
    wall, cpu = [], []
    for _ in range(repeats):
        sim.reset()
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(control_steps):
            sim.rotor_vel_control(command)
            sim.step(sub_steps)
        jax.block_until_ready(sim.data)
        simulated = control_steps * CONTROL_DT * n_worlds
        wall.append(simulated / (time.perf_counter() - t0))
        cpu.append(simulated / (time.process_time() - c0))
    return statistics.median(wall), statistics.median(cpu)


def pyflyt_rate(steps: int, repeats: int) -> tuple[float, float]:
    """Median simulated seconds per wall and per CPU second of PyFlyt's ``QuadX-Hover-v4`` through ``gym.make``.

    Flight mode 7 (position setpoint; the action holds the start point, so the quadrotor hovers), the default
    40 Hz agent rate over PyBullet at 240 Hz; episodes that end (10 s) are reset.
    """
    import PyFlyt.gym_envs  # noqa: F401  (registers the ids)

    env = gym.make("PyFlyt/QuadX-Hover-v4", flight_mode=7)
    agent_dt = 1.0 / env.unwrapped.agent_hz if hasattr(env.unwrapped, "agent_hz") else 1.0 / 40
    action = np.array([0.0, 0.0, 0.0, 1.0])
    env.reset(seed=0)
    env.step(action)
    wall, cpu = [], []
    for r in range(repeats):
        env.reset(seed=r)
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()
        wall.append(steps * agent_dt / (time.perf_counter() - t0))
        cpu.append(steps * agent_dt / (time.process_time() - c0))
    env.close()
    return statistics.median(wall), statistics.median(cpu)


PEER_RATES = {"crazyflow": crazyflow_rate, "pyflyt": lambda n, steps, repeats: pyflyt_rate(steps, repeats)}


def peer_in_subprocess(peer: str, n: int, steps: int, repeats: int) -> tuple[float, float]:
    """A :data:`PEER_RATES` figure measured in a fresh interpreter.

    Crazyflow must see ``SCIPY_ARRAY_API=1`` before scipy is imported (rwvtol_gym imports scipy), and JAX's
    threads and memory then stay out of this process.
    """
    cmd = [sys.executable, os.path.abspath(__file__), "--peer-worker", peer, str(n), str(steps), "--repeats",
           str(repeats)]  # fmt: skip
    env = dict(os.environ, SCIPY_ARRAY_API="1")
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True, cwd=tempfile.gettempdir())
    wall, cpu = json.loads(out.stdout.strip().splitlines()[-1])
    return wall, cpu


def _installed(module: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(module) is not None


def peers_report(ours: dict[str, list], quick: bool, repeats: int) -> str:
    """Peers measured in this run, side by side with rwvtol's Hexacopter figures (``ours``, from :func:`measure`).

    Each peer that is installed is measured at N = 1 and, where it batches, at the largest N of ``ours``; one
    that is not installed gets a line saying so. The ratio is rwvtol's simulated seconds per second over the
    peer's, wall and CPU time.
    """
    n_big = max(int(k) for k in ours if k != "single")
    peers: list[tuple[str, int, str, Any]] = [
        ("crazyflow Sim (JAX, rotor speeds)", 1, "RK4 500 Hz, float32",
         lambda: peer_in_subprocess("crazyflow", 1, 200 if quick else 1000, repeats)),
        ("crazyflow Sim (JAX, rotor speeds)", n_big, "RK4 500 Hz, float32",
         lambda: peer_in_subprocess("crazyflow", n_big, 20 if quick else 100, repeats)),
        ("PyFlyt QuadX-Hover-v4, gym.make", 1, "PyBullet 240 Hz",
         lambda: peer_in_subprocess("pyflyt", 1, 200 if quick else 800, repeats)),
    ]  # fmt: skip
    modules = {"crazyflow": "crazyflow", "PyFlyt": "PyFlyt"}
    rows, skipped = [], []
    for name, n, physics, rate in peers:
        module = modules[name.split()[0]]
        if not _installed(module):
            if module not in skipped:
                skipped.append(module)
            continue
        wall, cpu = rate()
        key = "single" if n == 1 else str(n)
        our_wall, our_cpu = (x * CONTROL_DT for x in ours[key])
        rows.append([name, f"{n}", physics, f"{wall:,.1f}", f"{cpu:,.1f}", f"{our_wall:,.0f}",
                     f"{our_wall / wall:,.1f}x", f"{our_cpu / cpu:,.1f}x"])  # fmt: skip
    text = (
        "Peers, same run (rwvtol: Hexacopter-Hover, RK4 at 1 kHz in float64, N = 1 through gym.make, the batch "
        "through the native VectorEnv):\n\n"
    )
    text += markdown_table(
        ["peer", "N", "physics", "sim-s / wall-s", "sim-s / CPU-s", "rwvtol sim-s / wall-s", "rwvtol / peer (wall)",
         "rwvtol / peer (CPU)"], rows)  # fmt: skip
    for module in skipped:
        text += f"\n{module}: not installed, skipped (pip install {module}; see the module docstring).\n"
    return text


class Tee(io.StringIO):
    """A text stream that writes through to ``stream`` and keeps a copy (the README section is the run's output)."""

    def __init__(self, stream: Any) -> None:
        super().__init__()
        self.stream = stream

    def write(self, text: str) -> int:
        self.stream.write(text)
        return super().write(text)

    def flush(self) -> None:
        self.stream.flush()


def speed_section(output: str, argv: list[str]) -> str:
    """The README's generated speed section: how it was produced, then the run's ``output`` (its tables)."""
    command = " ".join(["python benchmarks/step_rate.py", *argv])
    return f"<!-- generated by {command}; do not edit -->\n{output.strip()}\n"


#: Issue 14: a randomised VectorEnv at TARGET_BATCH rows within this factor of the nominal one (CPU time).
TARGET_RANDOMISED_RATIO = 1.5


def randomised_rates(env_id: str, num_envs: int, steps: int, repeats: int) -> dict[str, tuple[float, float]]:
    """Median (wall, CPU) env-steps/s of the native VectorEnv, ``"nominal"`` and ``"mismatch"``.

    The same pre-sampled random actions for both; the two envs alternate run by run, so a change in the
    machine's load reaches both. Rows that end reset (NEXT_STEP autoreset): under ``mismatch`` each reset draws
    new parameters, so their cost is included.
    """
    envs = {
        condition: gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                                disturbances=condition)
        for condition in ("nominal", "mismatch")
    }  # fmt: skip
    shape = envs["nominal"].action_space.shape
    actions = np.random.default_rng(0).uniform(-0.1, 0.1, (steps,) + shape).astype(np.float32)
    for e in envs.values():
        e.reset(seed=0)
        e.step(actions[0])  # compile (or load) the kernels outside the timing
    wall: dict[str, list[float]] = {c: [] for c in envs}
    cpu: dict[str, list[float]] = {c: [] for c in envs}
    for r in range(repeats):
        for condition, e in envs.items():
            e.reset(seed=r)
            t0, c0 = time.perf_counter(), time.process_time()
            for a in actions:
                e.step(a)
            wall[condition].append(steps * num_envs / (time.perf_counter() - t0))
            cpu[condition].append(steps * num_envs / (time.process_time() - c0))
    for e in envs.values():
        e.close()
    return {c: (statistics.median(wall[c]), statistics.median(cpu[c])) for c in envs}


def randomised_report(quick: bool, repeats: int, num_envs: int = TARGET_BATCH) -> str:
    """The ``--randomised`` table: nominal and mismatch VectorEnv rates per vehicle, their ratio and the target."""
    steps = max(20, min(1000, (40_000 if quick else 200_000) // num_envs))
    lines = [
        f"Per-episode parameter randomisation (disturbances='mismatch') against nominal, native VectorEnv, N = "
        f"{num_envs}, {steps} steps per run, median of {repeats} alternating runs; target (issue 14): "
        f"nominal / mismatch <= {TARGET_RANDOMISED_RATIO}x (CPU time).\n",
        "| env | N | nominal env-steps/s | mismatch env-steps/s | nominal env-steps / CPU-s "
        "| mismatch env-steps / CPU-s | nominal / mismatch (CPU) | target met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for env_id in VEHICLE_IDS:
        r = randomised_rates(env_id, num_envs, steps, repeats)
        (nom_wall, nom_cpu), (mis_wall, mis_cpu) = r["nominal"], r["mismatch"]
        ratio = nom_cpu / mis_cpu
        met = "yes" if ratio <= TARGET_RANDOMISED_RATIO else "no"
        lines.append(f"| {env_id} | {num_envs} | {nom_wall:,.0f} | {mis_wall:,.0f} | {nom_cpu:,.0f} | {mis_cpu:,.0f} "
                     f"| {ratio:.2f}x | {met} |")  # fmt: skip
    return "\n".join(lines) + "\n"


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
        env["RWVTOL_PARALLEL_MIN_ROWS"] = args.threads_from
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
    p.add_argument(
        "--threads-from",
        metavar="N|never",
        help="run the batches of at least N rows across numba's threads, or never (default: the package's, 1024)",
    )
    p.add_argument("--reference", metavar="DIR", help="a rwvtol_gym source tree to measure alongside, for ratios")
    p.add_argument("--compile-time", action="store_true", help="time the first step with an empty numba cache")
    p.add_argument("--profile", action="store_true", help="print a cProfile of the single env's step")
    p.add_argument("--ppo", action="store_true", help="also measure PPO training throughput")
    p.add_argument("--randomised", action="store_true", help="also: N = 1024 under randomisation against nominal")
    p.add_argument("--worker", help=argparse.SUPPRESS)  # internal: measure one env id, print JSON
    p.add_argument("--peers", action="store_true", help="also measure the peers that are installed (crazyflow, PyFlyt)")
    p.add_argument("--update-readme", metavar="README", help="write the tables into README's speed section")
    p.add_argument("--peer-worker", nargs=3, help=argparse.SUPPRESS)  # internal: peer, N, steps; print JSON
    args = p.parse_args()
    if args.peer_worker:
        peer, n, steps = args.peer_worker
        print(json.dumps(PEER_RATES[peer](int(n), int(steps), args.repeats)))
        return
    sizes = args.sizes or ([1, 64, 1024] if args.quick else [1, 64, 1024, 4096])
    if args.worker:
        print(json.dumps(measure(args.worker, sizes, args.quick, args.repeats)))
        return
    import scipy
    import torch

    if args.threads_from is not None:
        try:
            integrators.PARALLEL_MIN_ROWS = integrators.parallel_min_rows(
                args.threads_from, numba.config.NUMBA_NUM_THREADS
            )
        except ValueError as err:
            p.error(f"--threads-from: {err}")
    if args.update_readme and args.profile:
        p.error("--update-readme writes tables: run --profile without it")
    tee = None
    if args.update_readme:
        tee = sys.stdout = Tee(sys.stdout)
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
    measured: dict[str, dict[str, list]] = {}
    for env_id in VEHICLE_IDS:
        if args.reference:
            rates = measure_in_subprocess(here, env_id, args, sizes)
            reference = measure_in_subprocess(os.path.abspath(args.reference), env_id, args, sizes)
        else:
            rates, reference = measure(env_id, sizes, args.quick, args.repeats), None
        print_rows(env_id, rates, reference)
        measured[env_id] = rates
    # Within one episode (1,000 steps): the layers are timed on a hover that neither ends nor truncates.
    print("\n" + layers_report(300 if args.quick else 900, args.repeats), end="", flush=True)
    print(f"\nload average at the end: {os.getloadavg()[0]:.2f}")
    if args.randomised:
        print("\n" + randomised_report(args.quick, args.repeats), end="", flush=True)
        print(f"\nload average after the randomised table: {os.getloadavg()[0]:.2f}")
    if args.compile_time:
        print("\n| env | first step, empty numba cache (s) | first step, cached (s) |\n|---|---|---|")
        for env_id in VEHICLE_IDS:
            cold, warm = compile_times(env_id)
            print(f"| {env_id} | {cold:.1f} | {warm:.2f} |", flush=True)
    if args.profile:
        for env_id in VEHICLE_IDS:
            print(f"\nProfile of {env_id}, single env:\n{profile_single_env(env_id, 3000)}")
    if args.peers:
        print("\n" + peers_report(measured[PPO_ENV_ID], args.quick, args.repeats), end="", flush=True)
    if args.ppo:
        print("\n" + ppo_report(PPO_ENV_ID, 2 if args.quick else 3, args.repeats), end="", flush=True)
    if args.peers or args.ppo:
        print("\nload average (1, 5, 15 min) at the end: " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    if tee is not None:
        sys.stdout = tee.stream
        update_readme(Path(args.update_readme), speed_section(tee.getvalue(), sys.argv[1:]), section="speed")
        print(f"wrote the speed section of {args.update_readme}")


if __name__ == "__main__":
    main()
