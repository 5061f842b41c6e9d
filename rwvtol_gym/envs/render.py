"""Rendering of a vehicle: body axes, rotor arms, its trail and the reference (matplotlib, imported lazily)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled


class Renderer:
    """Draws one vehicle in a 3D axes; ``rgb_array`` returns frames, ``human`` shows a window.

    Args:
        spec: The vehicle's :class:`~rwvtol_gym.envs.core.VehicleSpec` (its module and rotor positions).
        params: The vehicle's ``Params``.
        render_mode: ``"rgb_array"`` or ``"human"``.
        trail: Number of past positions drawn.
    """

    def __init__(self, spec: Any, params: Any, render_mode: str, trail: int = 300) -> None:
        try:
            import matplotlib

            if render_mode == "rgb_array":
                matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError as exc:  # pragma: no cover - matplotlib is a core dependency
            raise DependencyNotInstalled('matplotlib is needed for rendering: pip install "rwvtol-gym"') from exc
        self.plt = plt
        self.spec, self.params, self.mode = spec, params, render_mode
        self.fig = plt.figure(figsize=(4.8, 4.8), dpi=100)
        self.ax = self.fig.add_subplot(projection="3d")
        self.trail: list[np.ndarray] = []
        self.max_trail = trail
        if render_mode == "human":
            plt.ion()
            plt.show(block=False)

    def clear(self) -> None:
        """Forget the trail (a new episode)."""
        self.trail.clear()

    def draw(self, state: np.ndarray, ref_position: np.ndarray, time: float) -> np.ndarray | None:
        """Draw ``state``; returns an ``(H, W, 3)`` uint8 frame in ``rgb_array`` mode."""
        v = self.spec.module
        p = v.position(state)
        R = v.rotation(state)
        self.trail.append(p.copy())
        del self.trail[: -self.max_trail]
        ax = self.ax
        ax.cla()
        arms = np.asarray(self.spec.rotor_positions(state, self.params))
        span = max(float(np.max(np.linalg.norm(arms, axis=-1))), 0.2)
        for arm in arms:
            tip = p + R @ arm
            ax.plot(*np.stack([p, tip]).T, color="0.3", lw=2)
            ax.scatter(*tip, color="0.1", s=25)
        for j, color in enumerate("rgb"):
            ax.plot(*np.stack([p, p + 0.8 * span * R[:, j]]).T, color=color, lw=1.5)
        trail = np.array(self.trail)
        ax.plot(*trail.T, color="tab:blue", lw=1)
        ax.scatter(*ref_position, color="tab:red", marker="x", s=40)
        c = 0.5 * (p + ref_position)
        half = max(1.5, 0.6 * float(np.max(np.abs(p - ref_position))) + 1.0)
        ax.set_xlim(c[0] - half, c[0] + half)
        ax.set_ylim(c[1] - half, c[1] + half)
        ax.set_zlim(c[2] - half, c[2] + half)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.set_title(f"{self.spec.name}  t = {time:5.2f} s")
        self.fig.canvas.draw()
        if self.mode == "rgb_array":
            return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()
        self.plt.pause(1e-3)
        return None

    def close(self) -> None:
        """Close the figure."""
        self.plt.close(self.fig)
