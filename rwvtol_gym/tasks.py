"""References for the tasks: setpoints and trajectories with the derivatives a controller needs.

A :class:`Reference` is batch-first: every field has leading dimensions ``(...)`` shared by the batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Reference:
    """Desired pose and its derivatives at one instant (world frame, SI units).

    Attributes:
        position: p_d (m), shape ``(..., 3)``.
        velocity: ṗ_d (m/s), shape ``(..., 3)``.
        acceleration: p̈_d (m/s²), shape ``(..., 3)``.
        jerk: p⃛_d (m/s³), shape ``(..., 3)``.
        rotation: R_d, body-to-world, shape ``(..., 3, 3)``.
        body_rates: ω_d = vee(R_dᵀ Ṙ_d) (rad/s), shape ``(..., 3)``.
        body_accel: ω̇_d (rad/s²), shape ``(..., 3)``.
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    rotation: np.ndarray
    body_rates: np.ndarray
    body_accel: np.ndarray

    @staticmethod
    def setpoint(position: np.ndarray, rotation: np.ndarray | None = None) -> Reference:
        """A constant pose: zero derivatives; ``rotation`` defaults to level (identity)."""
        p = np.asarray(position, dtype=float)
        R = np.broadcast_to(np.eye(3), p.shape[:-1] + (3, 3)) if rotation is None else np.asarray(rotation)
        z = np.zeros_like(p)
        return Reference(p, z, z, z, np.array(R, dtype=float), z, z)
