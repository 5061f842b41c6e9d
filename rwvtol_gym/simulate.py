"""Plain open- and closed-loop simulation of a vehicle, without Gymnasium (used to reproduce the report).

A controller here is any callable ``controller(t, state) -> inputs``; the inputs are held over each control
period (zero-order hold) while the vehicle is integrated with ``substeps`` fixed steps.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from rwvtol_gym.integrators import integrate


@dataclass(frozen=True)
class Trajectory:
    """A simulated run, sampled at the control instants.

    Attributes:
        t: Times (s), shape ``(K + 1,)``.
        states: States at those times, shape ``(K + 1, n)``.
        inputs: Inputs held over ``[t_k, t_{k+1})``, shape ``(K, m)``.
    """

    t: np.ndarray
    states: np.ndarray
    inputs: np.ndarray


def simulate(
    vehicle: ModuleType,
    state0: np.ndarray,
    controller: Callable[[float, np.ndarray], np.ndarray],
    params: Any,
    t_final: float,
    control_dt: float,
    substeps: int = 1,
    method: str = "rk4",
) -> Trajectory:
    """Simulate ``vehicle`` from ``state0`` under ``controller`` until ``t_final``.

    Args:
        vehicle: A module of :mod:`rwvtol_gym.vehicles` (provides ``derivative`` and ``project``).
        state0: Initial state, shape ``(n,)``.
        controller: ``controller(t, state) -> inputs``; called once per control period.
        params: The vehicle's ``Params``.
        t_final: End time (s).
        control_dt: Control period (s); the inputs are held over it.
        substeps: Integrator steps per control period.
        method: ``"rk4"`` or ``"euler"``.

    Returns:
        The sampled :class:`Trajectory`. The run stops early if the state becomes non-finite.
    """
    n = int(round(t_final / control_dt))
    x = np.asarray(state0, dtype=float).copy()
    states = [x]
    inputs = []
    h = control_dt / substeps
    for k in range(n):
        u = np.asarray(controller(k * control_dt, x), dtype=float)
        x = integrate(vehicle.derivative, x, u, params, h, substeps, vehicle.project, method)
        inputs.append(u)
        states.append(x)
        if not np.all(np.isfinite(x)):
            break
    K = len(inputs)
    return Trajectory(t=np.arange(K + 1) * control_dt, states=np.array(states), inputs=np.array(inputs))
