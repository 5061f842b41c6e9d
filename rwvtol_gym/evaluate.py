"""Command line of the evaluation harness: score one policy on one env, print and save the metrics.

Usage::

    python -m rwvtol_gym.evaluate --env rwvtol/Hexacopter-Hover-v1 --policy baseline --episodes 20
    python -m rwvtol_gym.evaluate --env rwvtol/Hexacopter-Hover-v1 \\
        --policy agents/ppo/rwvtol/Hexacopter-Hover-v1/seed-0 --json results/ppo_hex.json --video results/videos

``--policy`` is ``baseline`` (the report's controller for the env's vehicle) or a run directory written by
``train.py``; an agent is scored and filmed on the env of its run, made with the ``env_kwargs`` of its
``config.yml`` (reward weights, disturbances, ``integral_observation``, ...), which the JSON record names.
``--video DIR`` also records the first episode as an MP4 through Gymnasium's ``RecordVideo`` over ``rgb_array``
frames (needs ``moviepy``, installed with the ``dev``/``zoo`` extras).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym

import rwvtol_gym
from rwvtol_gym.evaluation import aggregate, evaluate, metrics_to_dicts


def json_text(record: Any, indent: int | None = 2) -> str:
    """``record`` as strict JSON: non-finite floats (a settle time that never came: NaN) become ``null``.

    ``json.dumps`` alone writes a bare ``NaN``, which is not JSON and which strict parsers (``jq``, browsers,
    ``json.loads(..., parse_constant=...)``) reject.
    """

    def finite(x: Any) -> Any:
        if isinstance(x, float):
            return x if math.isfinite(x) else None
        if isinstance(x, dict):
            return {k: finite(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return [finite(v) for v in x]
        return x

    return json.dumps(finite(record), indent=indent, allow_nan=False)


def load_policy(spec: str, env_id: str) -> Any:
    """``"baseline"`` → the report's controller for ``env_id``; otherwise a trained agent's run directory."""
    if spec == "baseline":
        from baselines import make_baseline  # top of the stack, as in rwvtol_gym.benchmark

        return make_baseline(gym.make(env_id))
    from rwvtol_gym.training import load_agent

    return load_agent(spec)


def policy_env_kwargs(policy: Any) -> dict[str, Any]:
    """The env keyword arguments ``policy`` was made for: a trained agent's run ``env_kwargs``, else none.

    :func:`rwvtol_gym.training.load_agent` sets ``AgentPolicy.env_kwargs`` from the run's ``config.yml``;
    an agent flown on the default env instead may see other dynamics or observations of another width
    (``integral_observation``), and a baseline has no such attribute.
    """
    return dict(getattr(policy, "env_kwargs", None) or {})


def record_video(
    policy: Any,
    env_id: str,
    seed: int,
    folder: Path,
    max_steps: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
) -> Path:
    """Record one episode of ``policy`` on ``env_id`` (reset with ``seed``) as an MP4 in ``folder``.

    Args:
        policy: The policy (``predict``).
        env_id: The env.
        seed: Reset seed.
        folder: Output folder.
        max_steps: Cut the episode after this many steps (default: the registered length).
        env_kwargs: Keyword arguments for the env; ``None``: :func:`policy_env_kwargs` (a trained agent's
            run ``env_kwargs``, so the video shows the env it was trained and evaluated on).
    """
    from gymnasium.wrappers import RecordVideo

    kwargs = policy_env_kwargs(policy) if env_kwargs is None else dict(env_kwargs)
    if max_steps is not None:
        kwargs["max_episode_steps"] = max_steps
    env = RecordVideo(
        gym.make(env_id, render_mode="rgb_array", **kwargs),
        str(folder),
        episode_trigger=lambda _: True,
        name_prefix=env_id.replace("/", "-"),
    )
    obs, _ = env.reset(seed=seed)
    start, state = True, None
    done = False
    while not done:
        # the state carried, as in the harness: a policy with memory flies the video as it is scored
        action, state = policy.predict(obs[None], state=state, episode_start=[start], deterministic=True)
        start = False
        obs, _, terminated, truncated, _ = env.step(action[0])
        done = terminated or truncated
    env.close()
    return folder


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", required=True, help=f"env id, one of {list(rwvtol_gym.ENV_IDS)}")
    p.add_argument("--policy", required=True, help="'baseline' or a trained agent's run directory")
    p.add_argument("--episodes", type=int, default=20, help="number of episodes (seeds seed..seed+N−1)")
    p.add_argument("--seed", type=int, default=0, help="first reset seed")
    p.add_argument("--json", type=Path, default=None, help="write the metrics to this JSON file")
    p.add_argument("--video", type=Path, default=None, help="record the first episode into this folder")
    p.add_argument("--video-steps", type=int, default=None, help="cut the recorded episode after N steps")
    args = p.parse_args(argv)
    if args.env not in gym.registry:
        p.error(f"unknown env id {args.env!r}; choose from {list(rwvtol_gym.ENV_IDS)}")
    if args.episodes < 1:
        p.error("--episodes must be >= 1")
    policy = load_policy(args.policy, args.env)
    env_kwargs = policy_env_kwargs(policy)
    seeds = list(range(args.seed, args.seed + args.episodes))
    metrics = evaluate(policy, args.env, seeds, env_kwargs=env_kwargs)
    summary = aggregate(metrics)
    record = {"env_id": args.env, "env_kwargs": env_kwargs, "policy": args.policy, "seeds": seeds}
    record |= {"deterministic": True, "aggregate": summary, "episodes": metrics_to_dicts(metrics)}
    print(json_text({k: record[k] for k in ("env_id", "policy", "aggregate")}, indent=2))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json_text(record, indent=2))
    if args.video is not None:
        # reset the controller's state: the same object just ran the batched evaluation
        policy = load_policy(args.policy, args.env)
        print(f"video: {record_video(policy, args.env, seeds[0], args.video, args.video_steps, env_kwargs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
