"""Where an off-policy training step goes: the env, or SB3's gradient update?

Usage::

    python benchmarks/offpolicy_loop.py [--env rwvtol/Hexacopter-Hover-v1] [--algos sac td3 tqc crossq]
        [--net 64 64] [--batch 256] [--n-envs 8] [--updates 300] [--threads 1]

For each algorithm it times, in one process and on the same batched env (the SB3 adapter of the native
VectorEnv, as ``train.py`` builds it):

- **collect**: ``model.collect_rollouts`` with learning off (``learning_starts`` beyond the run), so it is the
  env step, the policy's forward pass and the replay-buffer insert: env steps per second;
- **update**: ``model.train(gradient_steps=K, batch_size=B)`` on a filled buffer: gradient steps per second
  (one gradient step = critic and, on the delayed steps, actor and target updates);

and prints the env-steps-per-second the run reaches at an update-to-data ratio of 1 (one gradient step per env
step, as the sample-efficient recipes use) and 0.25, and the share of the time the gradient update takes. The
ratio, not the absolute figure, is what carries over to another machine: the absolute figures depend on what
else the machine runs (the script prints the load average).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np


def _model(algo: str, env, net: list[int], batch: int, seed: int):
    from rwvtol_gym.training import algo_class

    kwargs = {"buffer_size": 100_000, "batch_size": batch, "learning_starts": 10**9, "gradient_steps": 1}
    if algo == "td3":
        from stable_baselines3.common.noise import NormalActionNoise

        n = env.action_space.shape[0]
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n), 0.1 * np.ones(n))
    return algo_class(algo)("MlpPolicy", env, policy_kwargs={"net_arch": net}, seed=seed, device="cpu", **kwargs)


def measure(algo: str, env_id: str, net: list[int], batch: int, n_envs: int, updates: int) -> dict[str, float]:
    """Env steps/s of collection and gradient steps/s of the update of one algorithm (see the module doc)."""
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import VecMonitor

    from rwvtol_gym.envs.sb3 import make_sb3_vec_env

    env = VecMonitor(make_sb3_vec_env(env_id, n_envs=n_envs, seed=0))
    model = _model(algo, env, net, batch, seed=0)
    model._setup_learn(total_timesteps=10**9, callback=None)
    callback = CallbackList([])
    callback.init_callback(model)
    steps = max(updates, 2 * batch) // n_envs + 1
    model.collect_rollouts(env, callback, model.train_freq, model.replay_buffer, learning_starts=10**9)  # warm-up
    t0 = time.perf_counter()
    for _ in range(steps):
        model.collect_rollouts(env, callback, model.train_freq, model.replay_buffer, learning_starts=10**9)
    collect = steps * n_envs / (time.perf_counter() - t0)
    model.train(gradient_steps=5, batch_size=batch)  # warm-up (first call builds the optimiser state)
    t0 = time.perf_counter()
    model.train(gradient_steps=updates, batch_size=batch)
    update = updates / (time.perf_counter() - t0)
    env.close()
    return {"collect": collect, "update": update}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="rwvtol/Hexacopter-Hover-v1")
    p.add_argument("--algos", nargs="+", default=["sac", "td3", "tqc", "crossq"])
    p.add_argument("--net", nargs="+", type=int, default=[64, 64], help="hidden layer widths of actor and critic")
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--n-envs", type=int, default=8)
    p.add_argument("--updates", type=int, default=300, help="gradient steps timed per algorithm")
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(args.threads)
    print(f"{args.env}, {args.n_envs} envs, net {args.net}, batch {args.batch}, {args.threads} torch thread(s), "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'algo':>7} | {'collect env-steps/s':>19} | {'gradient steps/s':>16} | {'env-steps/s at UTD 1':>20} | "
          f"{'at UTD 0.25':>11} | {'update share at UTD 1':>21}")
    for algo in args.algos:
        r = measure(algo, args.env, args.net, args.batch, args.n_envs, args.updates)
        # at update-to-data ratio u, one env step costs 1/collect + u/update seconds
        utd1 = 1.0 / (1.0 / r["collect"] + 1.0 / r["update"])
        utd025 = 1.0 / (1.0 / r["collect"] + 0.25 / r["update"])
        share = (1.0 / r["update"]) / (1.0 / r["collect"] + 1.0 / r["update"])
        print(f"{algo:>7} | {r['collect']:>19,.0f} | {r['update']:>16,.0f} | {utd1:>20,.0f} | {utd025:>11,.0f} | "
              f"{share:>20.0%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
