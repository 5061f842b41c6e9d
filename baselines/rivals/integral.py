"""Integral action shared by the rival controllers: the clamped integrator and the policy state around it.

Each rival keeps one integral state per episode, ``ξ`` of shape ``(N, k)`` in ``BaselinePolicy._ctrl_state``
(so the base class's batch bookkeeping applies unchanged), advanced once per control step by forward Euler::

    ξ_{k+1} = clip(ξ_k + Δt·e_k, −ξ_max, +ξ_max)

The clamp is the anti-windup: ``ξ_max`` is chosen per controller as the integral that cancels a stated
largest constant disturbance, so the integrator can reject any disturbance up to that size but never winds up
past it during a large transient (a saturated actuator or a big initial offset). It resets to 0 at
``episode_start``, exactly where the report's controllers reset their own state.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from baselines.base import BaselinePolicy
from baselines.tiltquad import cubic_coefficients


def integrate_clamped(integral: np.ndarray, error: np.ndarray, dt: float, limit: np.ndarray) -> np.ndarray:
    """One forward-Euler step of ``ξ̇ = e`` clipped to ``±limit`` (the anti-windup clamp).

    Args:
        integral: ξ, shape ``(..., k)``.
        error: e, shape ``(..., k)``, in the units of ξ per second.
        dt: Step (s).
        limit: ξ_max per entry, shape ``(k,)`` (``inf`` for no clamp).

    Returns:
        The next ξ, shape ``(..., k)``.
    """
    limit = np.asarray(limit, dtype=float)
    return np.clip(np.asarray(integral, dtype=float) + dt * np.asarray(error, dtype=float), -limit, limit)


def cubic_gains(poles: np.ndarray) -> tuple[float, float, float]:
    """``(k_d, k_p, k_i)`` of the chain ``ë = −k_d ė − k_p e − k_i ∫e`` with closed-loop ``poles``.

    The characteristic polynomial is ``s³ + k_d s² + k_p s + k_i = Π (s − λ_j)``, so the gains are its
    coefficients (pole placement of a double integrator with integral action).

    Raises:
        ValueError: Unless ``poles`` are three poles in the open left half plane, closed under conjugation.
    """
    return cubic_coefficients(poles)  # the report controller's pole placement, the same third-order chain


class IntegralActionPolicy(BaselinePolicy):
    """A :class:`BaselinePolicy` whose controller state is an integral ``ξ`` of shape ``(N, integral_size)``.

    Subclasses set :attr:`integral_size` and :attr:`integral_limit` and call :meth:`advance_integral` once per
    :meth:`control` with the error to integrate.

    Args:
        env: The environment (wrappers are looked through).
    """

    #: Number of integrated error components.
    integral_size: int = 0

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.integral_limit: np.ndarray = np.full(self.integral_size, np.inf)

    @property
    def integral(self) -> np.ndarray | None:
        """The current ξ, ``(N, integral_size)``, or ``None`` before the first ``predict``."""
        return self._ctrl_state

    def reset_state(self, batch: int, mask: np.ndarray | None = None) -> None:
        """Zero ξ of the masked episodes (all, and re-sized to ``batch``, when ``mask`` is ``None``)."""
        if mask is None or self._ctrl_state is None or self._batch_size() != batch:
            self._ctrl_state = np.zeros((batch, self.integral_size))
        else:
            self._ctrl_state[np.asarray(mask, dtype=bool).reshape(batch)] = 0.0

    def advance_integral(self, error: np.ndarray) -> None:
        """``ξ ← clip(ξ + Δt·e, ±integral_limit)`` (after the command of this step used the old ξ)."""
        self._ctrl_state = integrate_clamped(self._ctrl_state, error, self.control_dt, self.integral_limit)

    def control(self, obs: dict[str, Any]) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError
