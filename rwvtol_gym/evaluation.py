"""One evaluation harness for every policy, classical baseline or trained agent.

A policy is anything with SB3's ``predict(observation, state=None, episode_start=None, deterministic=True)``.
:func:`evaluate` runs it on the episodes of a fixed list of seeds, all in one natively batched VectorEnv
(row ``i`` reset with ``seeds[i]``, which equals a single env reset with that seed — tested), so every policy
sees identical initial states and references. Metrics are computed from the per-step ``info`` of the env.

Policies with memory (an observation history, an LSTM) get it carried as SB3's ``evaluate_policy`` carries it:
the state each ``predict`` returns goes into the next call, and ``episode_start`` is true for a row exactly
when its observation is the first of an episode (every row at the first step; a row again once the env has
reset it after its episode ended), so each episode starts from a fresh memory.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

import rwvtol_gym  # noqa: F401  (registers the ids)

#: Reset seeds of the benchmark episodes (nominal and robustness) start here: disjoint from the training seeds
#: (0..4, whose vectorised training envs reset rows with seed + row), from train.py's own evaluation (10000..)
#: and from the snapshot selection's held-out episodes (20000..).
BENCHMARK_SEED = 50_000
# An episode counts as a success if it ends without termination and, averaged over its last second, the
# position error is below SUCCESS_POSITION (m) and the attitude error below SUCCESS_ATTITUDE (rad).
SUCCESS_POSITION = 0.1
SUCCESS_ATTITUDE = 0.1
# The strict criterion: the same, with the thresholds of a precise controller (2 cm, 0.02 rad). The loose one
# counts an agent 9 cm off as a success; the report's controllers end below a millimetre.
STRICT_POSITION = 0.02
STRICT_ATTITUDE = 0.02
# Settling: the first time after which the position error stays below this (m).
SETTLE_POSITION = 0.1
# The worst-case tail: mean of the worst WORST_FRACTION of episodes (CVaR-style).
WORST_FRACTION = 0.1


class Predictor(Protocol):
    """SB3's ``PolicyPredictor``."""

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]: ...


@dataclass(frozen=True)
class EpisodeMetrics:
    """Metrics of one episode (SI units).

    Attributes:
        seed: Reset seed of the episode.
        episode_return: Sum of rewards.
        length: Number of steps.
        failed: Whether the episode terminated (crash, out of bounds, divergence).
        termination_reason: The env's reason, or ``""``.
        success: Not failed and the last second's mean errors below the success thresholds.
        strict_success: Not failed and the last second's mean errors below the strict thresholds.
        rms_position_error: RMS of ‖p − p_d‖ over the episode (m).
        final_position_error: Mean ‖p − p_d‖ over the last second (m).
        max_position_error: Largest ‖p − p_d‖ (m).
        rms_attitude_error: RMS geodesic angle between R and R_d (rad).
        final_attitude_error: Mean geodesic angle over the last second (rad).
        control_effort: Mean squared deviation of the action from the trim action.
        control_smoothness: Mean squared change of the action between steps.
        settle_time: First time after which ‖p − p_d‖ stays below ``SETTLE_POSITION`` (s); NaN if never.
    """

    seed: int
    episode_return: float
    length: int
    failed: bool
    termination_reason: str
    success: bool
    strict_success: bool
    rms_position_error: float
    final_position_error: float
    max_position_error: float
    rms_attitude_error: float
    final_attitude_error: float
    control_effort: float
    control_smoothness: float
    settle_time: float


@dataclass(frozen=True)
class EpisodeTrace:
    """Per-step record of one episode (for plots): time, errors, actions."""

    t: np.ndarray
    position_error: np.ndarray
    attitude_error: np.ndarray
    actions: np.ndarray


def episode_metrics(
    seed: int,
    rewards: np.ndarray,
    position_error: np.ndarray,
    attitude_error: np.ndarray,
    actions: np.ndarray,
    trim_action: np.ndarray,
    control_dt: float,
    termination_reason: str,
) -> EpisodeMetrics:
    """Metrics of one episode from its per-step arrays (the step after each action).

    Args:
        seed: Reset seed.
        rewards: Rewards, shape ``(K,)``.
        position_error: ‖p − p_d‖ after each step (m), shape ``(K,)``.
        attitude_error: Geodesic attitude error after each step (rad), shape ``(K,)``.
        actions: Actions, shape ``(K, m)``.
        trim_action: The hover trim action, shape ``(m,)``.
        control_dt: Control period (s).
        termination_reason: The env's reason, ``""`` if the episode was not terminated.
    """
    K = len(rewards)
    last = max(1, min(K, int(round(1.0 / control_dt))))
    failed = bool(termination_reason)
    final_p = float(np.mean(position_error[-last:]))
    final_R = float(np.mean(attitude_error[-last:]))
    above = np.flatnonzero(position_error >= SETTLE_POSITION)
    if failed:
        settle = math.nan
    elif above.size == 0:
        settle = 0.0
    elif above[-1] == K - 1:
        settle = math.nan
    else:
        settle = float((above[-1] + 1) * control_dt)
    prev = np.vstack([trim_action[None], actions[:-1]])
    return EpisodeMetrics(
        seed=int(seed),
        episode_return=float(np.sum(rewards)),
        length=int(K),
        failed=failed,
        termination_reason=termination_reason,
        success=(not failed) and final_p < SUCCESS_POSITION and final_R < SUCCESS_ATTITUDE,
        strict_success=(not failed) and final_p < STRICT_POSITION and final_R < STRICT_ATTITUDE,
        rms_position_error=float(np.sqrt(np.mean(position_error**2))),
        final_position_error=final_p,
        max_position_error=float(np.max(position_error)),
        rms_attitude_error=float(np.sqrt(np.mean(attitude_error**2))),
        final_attitude_error=final_R,
        control_effort=float(np.mean((actions - trim_action) ** 2)),
        control_smoothness=float(np.mean((actions - prev) ** 2)),
        settle_time=settle,
    )


def evaluate(
    policy: Predictor,
    env_id: str,
    seeds: Sequence[int],
    env_kwargs: dict[str, Any] | None = None,
    deterministic: bool = True,
    reset_options: dict[str, Any] | None = None,
    return_traces: bool = False,
) -> list[EpisodeMetrics] | tuple[list[EpisodeMetrics], list[EpisodeTrace]]:
    """Run ``policy`` for one episode per seed and return the per-episode metrics.

    Args:
        policy: Anything with SB3's ``predict``; it receives batched observations ``(len(seeds), obs_dim)``,
            the state its previous call returned (``None`` at the first) and per-row ``episode_start`` flags,
            exactly as an SB3 agent would.
        env_id: A registered ``rwvtol/*`` id.
        seeds: One reset seed per episode; the same seeds give every policy the same episodes.
        env_kwargs: Keyword arguments for the env (e.g. ``params``).
        deterministic: Passed to ``predict``.
        reset_options: Passed to ``reset`` (e.g. ``{"initial_state": "nominal"}``).
        return_traces: Also return per-step traces.

    Returns:
        The metrics, in the order of ``seeds`` (and the traces, if asked).
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must name at least one episode")
    if env_id not in gym.registry:
        raise ValueError(f"unknown env id {env_id!r}; registered rwvtol ids: {list(rwvtol_gym.ENV_IDS)}")
    n = len(seeds)
    envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **(env_kwargs or {}))
    sim = envs.unwrapped.sim
    obs, _ = envs.reset(seed=seeds, options=reset_options)
    max_steps = envs.unwrapped.max_episode_steps or 1000
    rewards = np.zeros((max_steps, n))
    pos_err = np.zeros((max_steps, n))
    att_err = np.zeros((max_steps, n))
    actions = np.zeros((max_steps, n, sim.action_size))
    length = np.zeros(n, dtype=int)
    reasons = [""] * n
    active = np.ones(n, dtype=bool)
    state: Any = None
    episode_start = np.ones(n, dtype=bool)
    done = np.zeros(n, dtype=bool)
    for k in range(max_steps):
        action, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)
        action = np.asarray(action, dtype=np.float32).reshape(n, -1)
        obs, reward, terminated, truncated, info = envs.step(action)
        # NEXT_STEP autoreset (the env's default): the step after a row's episode ends resets that row, so its
        # observation is a new episode's first. Rows that ended are not scored any more; the flag keeps their
        # memory per episode all the same, as SB3's evaluate_policy does.
        episode_start, done = done, terminated | truncated
        rewards[k], pos_err[k], att_err[k], actions[k] = reward, info["position_error"], info["attitude_error"], action
        length[active] += 1
        for i in np.flatnonzero(active & terminated):
            reasons[i] = str(info["termination_reason"][i])
        active &= ~(terminated | truncated)
        if not active.any():
            break
    envs.close()
    trim = sim.trim_action
    metrics, traces = [], []
    for i, seed in enumerate(seeds):
        K = length[i]
        clipped = np.clip(actions[:K, i], -1.0, 1.0)
        metrics.append(
            episode_metrics(
                seed, rewards[:K, i], pos_err[:K, i], att_err[:K, i], clipped, trim, sim.control_dt, reasons[i]
            )
        )
        if return_traces:
            traces.append(EpisodeTrace(np.arange(1, K + 1) * sim.control_dt, pos_err[:K, i], att_err[:K, i], clipped))
    return (metrics, traces) if return_traces else metrics


def aggregate(metrics: Sequence[EpisodeMetrics]) -> dict[str, Any]:
    """Mean, median, standard deviation and worst-10 % tail of each metric, plus success and failure rates.

    The tail is the mean of the worst ``ceil(10 %)`` episodes (highest errors, lowest return), CVaR-style.
    Errors of failed episodes are included as measured up to the failure.
    """
    if not metrics:
        raise ValueError("no episodes to aggregate")
    n = len(metrics)
    k = max(1, math.ceil(WORST_FRACTION * n))
    out: dict[str, Any] = {
        "episodes": n,
        "success_rate": float(np.mean([m.success for m in metrics])),
        "strict_success_rate": float(np.mean([m.strict_success for m in metrics])),
        "failure_rate": float(np.mean([m.failed for m in metrics])),
    }
    higher_is_better = {"episode_return"}
    for name in (
        "episode_return",
        "rms_position_error",
        "final_position_error",
        "max_position_error",
        "rms_attitude_error",
        "final_attitude_error",
        "control_effort",
        "control_smoothness",
        "settle_time",
    ):
        values = np.array([getattr(m, name) for m in metrics], dtype=float)
        finite = values[np.isfinite(values)]
        worst = np.sort(finite)[:k] if name in higher_is_better else np.sort(finite)[::-1][:k]
        out[name] = {
            "mean": float(np.mean(finite)) if finite.size else math.nan,
            "median": float(np.median(finite)) if finite.size else math.nan,
            "std": float(np.std(finite)) if finite.size else math.nan,
            "worst10": float(np.mean(worst)) if worst.size else math.nan,
        }
        if name == "settle_time":
            out[name]["settled_fraction"] = float(finite.size / n)
    return out


def metrics_to_dicts(metrics: Sequence[EpisodeMetrics]) -> list[dict[str, Any]]:
    """Per-episode metrics as JSON-ready dicts."""
    return [asdict(m) for m in metrics]
