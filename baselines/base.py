"""The policy wrapper shared by every classical baseline: SB3's ``predict`` over an env's observation.

A baseline sees exactly what an agent sees: it decodes the env's observation vector with the env's public
layout into physical quantities, runs a pure control law, and encodes the physical command with the env's
public ``command_to_action``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


class BaselinePolicy:
    """Base class: subclasses implement :meth:`control` on decoded, batched observations.

    Args:
        env: The environment (wrappers are looked through) whose observations the policy will receive.
    """

    def __init__(self, env: gym.Env) -> None:
        self.env = env.unwrapped
        self.params = self.env.params
        self.control_dt: float = self.env.control_dt
        self._ctrl_state: Any = None

    @classmethod
    def from_env(cls, env: gym.Env, **kwargs: Any) -> BaselinePolicy:
        """Build the policy for ``env`` (reads its parameters, observation layout and action map)."""
        return cls(env, **kwargs)

    def reset_state(self, batch: int, mask: np.ndarray | None = None) -> None:
        """Reset the controller's internal state for the episodes in ``mask`` (all when ``None``)."""

    def control(self, obs: dict[str, Any]) -> np.ndarray:
        """Physical command for decoded observations (batch-first); see the env's ``decode_observation``."""
        raise NotImplementedError

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3's ``PolicyPredictor.predict``.

        Args:
            observation: One observation ``(obs_dim,)`` or a batch ``(N, obs_dim)``, as the env emits it.
            state: Unused (the controller keeps its own state; returned as ``None``).
            episode_start: ``(N,)`` booleans; ``True`` resets that episode's controller state.
            deterministic: Ignored: the controllers are deterministic.

        Returns:
            ``(action, None)`` with the action in ``[-1, 1]`` and the observation's batch shape.
        """
        obs = np.asarray(observation, dtype=float)
        single = obs.ndim == 1
        batch = obs.reshape(1, -1) if single else obs
        n = batch.shape[0]
        if self._ctrl_state is None or self._batch_size() != n:
            self.reset_state(n)
        elif episode_start is not None and np.any(episode_start):
            self.reset_state(n, np.asarray(episode_start, dtype=bool).reshape(n))
        command = self.control(self.env.decode_observation(batch))
        action = self.env.command_to_action(command).astype(np.float32)
        return (action[0] if single else action), None

    def _batch_size(self) -> int:
        s = self._ctrl_state
        return -1 if s is None else int(np.shape(s)[0])
