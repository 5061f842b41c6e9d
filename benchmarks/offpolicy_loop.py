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
step, as the sample-efficient recipes use) and 0.25, and the share of the time the gradient update takes.

``--plain-torch`` also times the same TD3 update (twin critics, target policy smoothing, delayed actor and
target updates, Adam) written directly in torch with no SB3 code, on the same sizes, and prints SB3's rate as a
ratio of it: the share of the update that is SB3's own overhead rather than torch's. The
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


def plain_torch_td3(obs_size: int, action_size: int, net: list[int], batch: int, updates: int) -> float:
    """Gradient steps/s of a minimal TD3 update in plain torch (the reference for SB3's ``TD3.train``)."""
    import copy

    import torch
    from torch import nn

    def mlp(n_in: int, n_out: int) -> nn.Sequential:
        layers, width = [], n_in
        for h in net:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        return nn.Sequential(*layers, nn.Linear(width, n_out))

    actor = nn.Sequential(mlp(obs_size, action_size), nn.Tanh())
    q1, q2 = mlp(obs_size + action_size, 1), mlp(obs_size + action_size, 1)
    targets = [copy.deepcopy(m) for m in (actor, q1, q2)]
    critic_opt = torch.optim.Adam([*q1.parameters(), *q2.parameters()], 1e-3)
    actor_opt = torch.optim.Adam(actor.parameters(), 1e-3)
    online = [p for m in (actor, q1, q2) for p in m.parameters()]
    target = [p for m in targets for p in m.parameters()]
    size = 100_000
    obs, next_obs = torch.randn(size, obs_size), torch.randn(size, obs_size)
    act, rew, done = torch.rand(size, action_size) * 2 - 1, torch.randn(size, 1), torch.zeros(size, 1)

    def step(k: int) -> None:
        i = torch.randint(0, size, (batch,))
        o, a, r, d, o2 = obs[i], act[i], rew[i], done[i], next_obs[i]
        with torch.no_grad():
            a2 = (targets[0](o2) + (0.2 * torch.randn_like(a)).clamp(-0.5, 0.5)).clamp(-1, 1)
            x2 = torch.cat([o2, a2], 1)
            y = r + 0.99 * (1 - d) * torch.min(targets[1](x2), targets[2](x2))
        x = torch.cat([o, a], 1)
        loss = ((q1(x) - y) ** 2).mean() + ((q2(x) - y) ** 2).mean()
        critic_opt.zero_grad(set_to_none=True)
        loss.backward()
        critic_opt.step()
        if k % 2 == 0:  # policy_delay 2, as SB3's default
            actor_loss = -q1(torch.cat([o, actor(o)], 1)).mean()
            actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward()
            actor_opt.step()
            with torch.no_grad():
                torch._foreach_lerp_(target, online, 0.005)  # Polyak averaging, tau 0.005

    for k in range(10):
        step(k)
    t0 = time.perf_counter()
    for k in range(updates):
        step(k)
    return updates / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="rwvtol/Hexacopter-Hover-v1")
    p.add_argument("--algos", nargs="+", default=["sac", "td3", "tqc", "crossq"])
    p.add_argument("--net", nargs="+", type=int, default=[64, 64], help="hidden layer widths of actor and critic")
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--n-envs", type=int, default=8)
    p.add_argument("--updates", type=int, default=300, help="gradient steps timed per algorithm")
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--plain-torch", action="store_true", help="also time a plain-torch TD3 update (see above)")
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(args.threads)
    print(
        f"{args.env}, {args.n_envs} envs, net {args.net}, batch {args.batch}, {args.threads} torch thread(s), "
        f"load average {os.getloadavg()[0]:.2f}"
    )
    print(
        f"{'algo':>7} | {'collect env-steps/s':>19} | {'gradient steps/s':>16} | {'env-steps/s at UTD 1':>20} | "
        f"{'at UTD 0.25':>11} | {'update share at UTD 1':>21}"
    )
    rates = {}
    for algo in args.algos:
        r = rates[algo] = measure(algo, args.env, args.net, args.batch, args.n_envs, args.updates)
        # at update-to-data ratio u, one env step costs 1/collect + u/update seconds
        utd1 = 1.0 / (1.0 / r["collect"] + 1.0 / r["update"])
        utd025 = 1.0 / (1.0 / r["collect"] + 0.25 / r["update"])
        share = (1.0 / r["update"]) / (1.0 / r["collect"] + 1.0 / r["update"])
        print(
            f"{algo:>7} | {r['collect']:>19,.0f} | {r['update']:>16,.0f} | {utd1:>20,.0f} | {utd025:>11,.0f} | "
            f"{share:>20.0%}"
        )
    if args.plain_torch:
        import gymnasium as gym

        import rwvtol_gym  # noqa: F401  (registers the env ids)

        env = gym.make(args.env)
        sizes = env.observation_space.shape[0], env.action_space.shape[0]
        env.close()
        plain = plain_torch_td3(*sizes, args.net, args.batch, args.updates)
        line = f"plain-torch TD3 update: {plain:,.0f} gradient steps/s"
        if "td3" in rates:
            line += f"; SB3's TD3 runs at {rates['td3']['update'] / plain:.2f}x of it"
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
