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


def _broadcast_rotation(R: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    return np.broadcast_to(np.asarray(R, dtype=float), shape + (3, 3))


class Trajectory:
    """A reference trajectory ``t -> Reference`` with analytic derivatives (base class).

    Subclasses implement :meth:`__call__` for times of shape ``(N,)``.
    """

    name: str = "trajectory"

    def __call__(self, t: np.ndarray) -> Reference:  # pragma: no cover - interface
        raise NotImplementedError


class Setpoint(Trajectory):
    """Hold one pose: p_d and R_d constant, zero derivatives.

    Args:
        position: p_d (m), shape ``(3,)``.
        rotation: R_d, shape ``(3, 3)``; level by default.
    """

    name = "setpoint"

    def __init__(self, position: np.ndarray = (0.0, 0.0, 0.0), rotation: np.ndarray | None = None) -> None:
        self.position = np.asarray(position, dtype=float)
        self.rotation = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)

    def __call__(self, t: np.ndarray) -> Reference:
        t = np.asarray(t, dtype=float)
        p = np.broadcast_to(self.position, t.shape + (3,))
        return Reference.setpoint(p, _broadcast_rotation(self.rotation, t.shape))


class Sinusoid(Trajectory):
    """Per-axis sinusoids ``p_d,i(t) = c_i + A_i cos(Ω_i t + φ_i)`` with a constant attitude R_d.

    Covers the report's references: hexacopter ``z_d = cos t`` (A = (0, 0, 1), φ = 0) and tilting quadrotor
    ``x_d = cos t, z_d = sin t`` (A = (1, 0, 1), φ = (0, 0, −π/2)).

    Args:
        amplitude: A (m), shape ``(3,)``.
        frequency: Ω (rad/s), shape ``(3,)``.
        phase: φ (rad), shape ``(3,)``.
        center: c (m), shape ``(3,)``.
        rotation: Constant R_d.
        name: Label used in plots and tables.
    """

    def __init__(
        self,
        amplitude: np.ndarray,
        frequency: np.ndarray,
        phase: np.ndarray = (0.0, 0.0, 0.0),
        center: np.ndarray = (0.0, 0.0, 0.0),
        rotation: np.ndarray | None = None,
        name: str = "sinusoid",
    ) -> None:
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.frequency = np.asarray(frequency, dtype=float)
        self.phase = np.asarray(phase, dtype=float)
        self.center = np.asarray(center, dtype=float)
        self.rotation = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
        self.name = name

    def __call__(self, t: np.ndarray) -> Reference:
        t = np.asarray(t, dtype=float)[..., None]
        A, W = self.amplitude, self.frequency
        arg = W * t + self.phase
        c, s = np.cos(arg), np.sin(arg)
        z = np.zeros(t.shape[:-1] + (3,))
        return Reference(
            position=self.center + A * c,
            velocity=-A * W * s,
            acceleration=-A * W**2 * c,
            jerk=A * W**3 * s,
            rotation=np.array(_broadcast_rotation(self.rotation, t.shape[:-1])),
            body_rates=z,
            body_accel=z,
        )


class Circle(Trajectory):
    """Horizontal circle of radius ``r`` at angular rate ``Ω`` starting at the origin heading +x, level R_d.

    ``p_d(t) = (r sin Ωt, r (1 − cos Ωt), 0)``: starts at rest position 0 with velocity ``(rΩ, 0, 0)``.

    Args:
        radius: r (m).
        rate: Ω (rad/s).
        rotation: Constant R_d (level by default).
    """

    name = "circle"

    def __init__(
        self, radius: float = 2.0, rate: float = 2.0 * np.pi / 20.0, rotation: np.ndarray | None = None
    ) -> None:
        self.radius = float(radius)
        self.rate = float(rate)
        self.rotation = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)

    def __call__(self, t: np.ndarray) -> Reference:
        t = np.asarray(t, dtype=float)
        r, w = self.radius, self.rate
        c, s = np.cos(w * t), np.sin(w * t)
        z = np.zeros_like(t)
        stack = lambda x, y: np.stack([x, y, z], axis=-1)  # noqa: E731 - local shorthand for 3-vectors
        zeros3 = np.zeros(t.shape + (3,))
        return Reference(
            position=stack(r * s, r * (1.0 - c)),
            velocity=stack(r * w * c, r * w * s),
            acceleration=stack(-r * w**2 * s, r * w**2 * c),
            jerk=stack(-r * w**3 * c, -r * w**3 * s),
            rotation=np.array(_broadcast_rotation(self.rotation, t.shape)),
            body_rates=zeros3,
            body_accel=zeros3,
        )
