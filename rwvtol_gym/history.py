"""Observation history for policies with memory: the stack SB3's ``VecFrameStack`` keeps, kept by the policy.

An agent trained inside ``VecFrameStack(venv, K)`` acts on the concatenation of its last ``K`` observations,
``[o_{t-K+1}, ..., o_t]`` (oldest first, along the last axis). Outside that wrapper (in the evaluation harness,
on a single env) the policy keeps the stack itself, one row per episode of the batch, as its ``predict``
state. :func:`stack_observations` updates it exactly as SB3 does (``StackedObservations.reset``/``update``):
at an episode's first step the row is zeros with the observation in the newest slot; afterwards the row
shifts by one observation and the newest slot takes the new one.

A history lets a memoryless network see how the vehicle responds to its commands (rotor speeds, velocities
over the last ``K`` steps), from which it can infer a mass or thrust mismatch, as rapid motor adaptation
(Kumar et al. 2021) does with its history encoder.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np


class HistoryState(NamedTuple):
    """``predict`` state of a policy with an observation history.

    Attributes:
        observations: The stacks, shape ``(N, K * obs_dim)``, one row per episode of the batch.
        model_state: The wrapped model's own state (a recurrent policy's LSTM state; ``None`` otherwise).
    """

    observations: np.ndarray
    model_state: Any = None


def stack_observations(
    stack: np.ndarray | None,
    observation: np.ndarray,
    episode_start: np.ndarray | None,
    n_stack: int,
    dtype: Any = np.float32,
) -> np.ndarray:
    """The stacks after one more step, as ``VecFrameStack`` forms them.

    Args:
        stack: The previous stacks, shape ``(N, n_stack * obs_dim)``; ``None``: every row starts an episode.
        observation: The new observations, shape ``(N, obs_dim)``.
        episode_start: ``(N,)`` flags: ``True`` where ``observation`` is the first of an episode, whose row is
            then cleared to zeros (SB3's padding) before the observation goes in; ``None``: no row starts.
        n_stack: Observations per stack, ``K`` ≥ 1.
        dtype: The stack's dtype (the observation space's, as in SB3).

    Returns:
        A new array of the stacks, shape ``(N, n_stack * obs_dim)``; ``stack`` is not modified.

    Raises:
        ValueError: For a stack of another shape than ``n_stack`` observations per row of the batch, or flags
            that are not one per row.
    """
    observation = np.asarray(observation)
    n, width = observation.shape
    shape = (n, n_stack * width)
    if stack is None:
        return _fresh(observation, shape, dtype)
    if np.shape(stack) != shape:
        raise ValueError(
            f"observation history of shape {np.shape(stack)} does not fit {n} observation(s) of width {width} "
            f"stacked {n_stack} times {shape}: a state from another batch?"
        )
    # np.roll copies, so the caller's stack stays as it was (a state can be replayed)
    new = np.roll(stack, -width, axis=-1)
    if episode_start is not None:
        starts = np.asarray(episode_start, dtype=bool).reshape(-1)
        if starts.size != n:
            raise ValueError(f"episode_start must be {n} flag(s), one per observation, got {starts.size}")
        new[starts] = 0
    new[:, -width:] = observation
    return new


def _fresh(observation: np.ndarray, shape: tuple[int, int], dtype: Any) -> np.ndarray:
    """Stacks of episodes that all start with ``observation``: zeros, the observation in the newest slot."""
    new = np.zeros(shape, dtype=dtype)
    new[:, -observation.shape[1] :] = observation
    return new
