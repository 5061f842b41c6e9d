"""Fixed-step integrators over batch-first state arrays.

A vehicle is integrated as ``x_{k+1} = project(step(f, x_k, u_k, h))`` with the inputs held constant over the
step (zero-order hold) and the attitude re-orthonormalised after the step (report §3.2.2, §3.3.3).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

Derivative = Callable[[np.ndarray, np.ndarray, Any], np.ndarray]
Projection = Callable[[np.ndarray], np.ndarray]


def rk4_step(f: Derivative, state: np.ndarray, inputs: np.ndarray, params: Any, dt: float) -> np.ndarray:
    """One classical fourth-order Runge-Kutta step of ``ẋ = f(x, u, params)`` with ``u`` held.

    Args:
        f: Pure derivative ``f(state, inputs, params) -> state_dot``, batch-first.
        state: States, shape ``(..., n)``.
        inputs: Inputs, shape ``(..., m)``, constant over the step.
        params: Vehicle parameters passed through to ``f``.
        dt: Step (s).

    Returns:
        States after ``dt``, shape ``(..., n)``; not projected.
    """
    k1 = f(state, inputs, params)
    k2 = f(state + 0.5 * dt * k1, inputs, params)
    k3 = f(state + 0.5 * dt * k2, inputs, params)
    k4 = f(state + dt * k3, inputs, params)
    return state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def euler_step(f: Derivative, state: np.ndarray, inputs: np.ndarray, params: Any, dt: float) -> np.ndarray:
    """One explicit Euler step of ``ẋ = f(x, u, params)``; first order, kept for comparison with RK4."""
    return state + dt * f(state, inputs, params)


STEPPERS = {"rk4": rk4_step, "euler": euler_step}


def integrate(
    f: Derivative,
    state: np.ndarray,
    inputs: np.ndarray,
    params: Any,
    dt: float,
    n_steps: int = 1,
    project: Projection | None = None,
    method: str = "rk4",
) -> np.ndarray:
    """Advance ``n_steps`` fixed steps of ``dt`` with the inputs held, projecting after each step.

    Args:
        f: Pure derivative, batch-first.
        state: States, shape ``(..., n)``.
        inputs: Inputs, shape ``(..., m)``.
        params: Vehicle parameters.
        dt: Step (s), positive.
        n_steps: Number of steps, at least 1.
        project: Attitude projection applied after every step (``None``: no projection).
        method: ``"rk4"`` or ``"euler"``.

    Returns:
        The state after ``n_steps * dt``.

    Raises:
        ValueError: For a non-positive ``dt``, ``n_steps < 1`` or an unknown ``method``.
    """
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt}")
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps}")
    if method not in STEPPERS:
        raise ValueError(f"method must be one of {sorted(STEPPERS)}, got {method!r}")
    step = STEPPERS[method]
    x = np.asarray(state, dtype=float)
    for _ in range(n_steps):
        x = step(f, x, inputs, params, dt)
        if project is not None:
            x = project(x)
    return x
