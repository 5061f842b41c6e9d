"""The policy wrapper shared by every classical baseline: SB3's ``predict`` over an env's observation.

A baseline sees exactly what an agent sees: it decodes the env's observation vector with the env's public
layout into physical quantities, runs a pure control law, and encodes the physical command with the env's
public ``command_to_action``.
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym
import numpy as np


class BaselinePolicy:
    """Base class: subclasses implement :meth:`control` on decoded, batched observations.

    Args:
        env: The environment (wrappers are looked through) whose observations the policy will receive.
    """

    #: The vehicle (``VehicleSpec.name``) whose envs the controller flies; each subclass sets it.
    vehicle: str = ""

    def __init__(self, env: gym.Env) -> None:
        self.env = env.unwrapped
        name = _vehicle_name(self.env)
        # Checked here, not later: another vehicle's Params would fail deep in the gain design
        # (e.g. "'Params' object has no attribute 'hover_w'").
        if self.vehicle and name is not None and name != self.vehicle:
            raise ValueError(f"{type(self).__name__} is the {self.vehicle} controller; env is a {name} env")
        self.params = self.env.params
        self.control_dt: float = self.env.control_dt
        self._ctrl_state: Any = None
        self.observation_size = _observation_size(self.env)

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

        Raises:
            ValueError: For an observation that is not real, not finite, or not of the env's width, or an
                ``episode_start`` that is not one flag per observation. The controller's state is untouched.
        """
        batch, single, starts = self._check_inputs(observation, episode_start)
        n = batch.shape[0]
        if self._ctrl_state is None or self._batch_size() != n:
            self.reset_state(n)
        elif starts is not None and np.any(starts):
            self.reset_state(n, starts)
        command = self.control(self.env.decode_observation(batch))
        action = self.env.command_to_action(command).astype(np.float32)
        return (action[0] if single else action), None

    def _check_inputs(self, observation: Any, episode_start: Any) -> tuple[np.ndarray, bool, np.ndarray | None]:
        """``predict``'s inputs validated: the ``(N, obs_dim)`` batch, whether it was one observation, the flags."""
        try:
            obs = np.asarray(observation)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"observation must be an array of real numbers, got {observation!r}") from exc
        if obs.dtype.kind not in "iuf":
            raise ValueError(f"observation must be an array of real numbers, got dtype {obs.dtype}")
        width = self.observation_size
        expected = "(obs_dim,) or (N, obs_dim)" if width is None else f"({width},) or (N, {width})"
        # Never reshape: a batch of another env's observations would be re-cut into wrong ones.
        if obs.ndim not in (1, 2) or (width is not None and obs.shape[-1] != width) or obs.shape[-1] == 0:
            raise ValueError(f"observation must have shape {expected}, got {obs.shape}")
        if not np.all(np.isfinite(obs)):
            raise ValueError("observation must be finite (got NaN or inf); the controller state is unchanged")
        single = obs.ndim == 1
        batch = obs.astype(float).reshape(1, -1) if single else obs.astype(float)
        if episode_start is None:
            return batch, single, None
        starts = np.asarray(episode_start)
        if starts.dtype.kind not in "biuf" or starts.size != batch.shape[0]:
            raise ValueError(
                f"episode_start must be {batch.shape[0]} boolean flag(s), one per observation, got {episode_start!r}"
            )
        return batch, single, starts.astype(bool).reshape(batch.shape[0])

    def _batch_size(self) -> int:
        s = self._ctrl_state
        return -1 if s is None else int(np.shape(s)[0])


def policy_class(vehicle: str, table: dict[str, str]) -> type[BaselinePolicy]:
    """The class named ``"module:Class"`` in ``table`` for ``vehicle``, imported on first use.

    The controller modules import scipy and design gains at import time; a registry that imports lazily keeps
    ``import baselines`` cheap.
    """
    if vehicle not in table:
        raise ValueError(f"vehicle must be one of {', '.join(repr(v) for v in table)}, got {vehicle!r}")
    module, name = table[vehicle].split(":")
    return getattr(importlib.import_module(module), name)


def make_policy(env: gym.Env, table: dict[str, str], caller: str, **kwargs: Any) -> BaselinePolicy:
    """The controller of ``table`` for ``env``'s vehicle, built from the env (``caller`` names the error)."""
    name = _vehicle_name(env.unwrapped)
    if name is None:
        raise ValueError(f"{caller} needs an rwvtol env (single or vector), got {type(env.unwrapped).__name__}")
    return policy_class(name, table).from_env(env, **kwargs)


def _vehicle_name(env: Any) -> str | None:
    """The vehicle of an rwvtol env (single or vector), or ``None`` for an env that does not say."""
    spec = getattr(getattr(env, "sim", None), "spec", None) or getattr(env, "vehicle_spec", None)
    return getattr(spec, "name", None)


def _observation_size(env: Any) -> int | None:
    """The observation width of an env from its public layout, or ``None`` for an env without one."""
    layout = getattr(env, "observation_layout", None)
    if layout:
        return max(s.stop for s in layout.values())
    return None
