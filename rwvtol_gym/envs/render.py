"""Rendering of a vehicle: body and thrust axes, rotor arms, its trail, the reference and the last action.

Matplotlib, imported lazily. The env draws one frame per control step (its ``metadata["render_fps"]`` is the
control rate); ``docs/make_gifs.py`` keeps every 4th for the README's GIFs.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled

# Short labels of the command entries (the report's symbols where it has them) for the action bars.
_SHORT_NAMES = {
    "main_rotor_thrust": "$T$",
    "longitudinal_flapping": "$a$",
    "lateral_flapping": "$b$",
    "tail_rotor_thrust": "$T_t$",
}
_PREFIXES = (("rotor_speed_", r"\omega"), ("tilt_rate_", r"\dot\alpha"))
# Coordinates of a hidden 3D line (mplot3d wants arrays, not lists).
_HIDDEN = (np.full(1, np.nan), np.full(1, np.nan), np.full(1, np.nan))


def short_name(name: str) -> str:
    """A command entry's label on the action bars, in mathtext (``rotor_speed_3`` → ω₃, ``tilt_rate_1`` → α̇₁)."""
    for prefix, symbol in _PREFIXES:
        if name.startswith(prefix):
            return f"${symbol}_{{{name[len(prefix) :]}}}$"
    return _SHORT_NAMES.get(name, name)


def thrust_axes(spec: Any, state: np.ndarray, n_rotors: int) -> np.ndarray | None:
    """Unit thrust directions of the rotors in body axes, ``(k, 3)``, or ``None`` where the view has none.

    The TiltQuad's propellers tilt about their arms (``R_Pi = Rz·Rx(α_i)``, thrust along its z column), the
    Hexacopter's all point along body z. The helicopter's main-rotor tilt is its flapping command, shown on the
    action bars instead.
    """
    if spec.name == "TiltQuad":
        v = spec.module
        return v.propeller_rotations(v.tilt_angles(state))[..., :, 2]
    if spec.name == "Hexacopter":
        return np.tile([0.0, 0.0, 1.0], (n_rotors, 1))
    return None


class Renderer:
    """Draws one vehicle in a 3D axes, with its last action as bars; ``rgb_array`` returns frames.

    The figure and its artists are made once and updated in place on every frame (a redraw from scratch, axes
    cleared and replotted, took about 1.7 times as long: 73 against 43 ms here).

    Shown: the body axes (red, green, blue: x, y, z), the rotor arms and, for the multirotors, each rotor's
    thrust axis (the TiltQuad's follow its tilt angles); the vehicle's trail (blue); the reference position
    (red cross), its path so far (red, dashed) and its attitude (thin dashed axes); and the last action of each
    command entry in [−1, 1] (rotor speeds, tilt rates, or the helicopter's T, a, b, T_t).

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
        self.ax = self.fig.add_axes((0.0, 0.17, 1.0, 0.83), projection="3d")
        self.bar_ax = self.fig.add_axes((0.12, 0.04, 0.84, 0.12))
        self.trail: list[np.ndarray] = []
        self.ref_trail: list[np.ndarray] = []
        self.max_trail = trail
        self._artists: dict[str, Any] | None = None
        #: ``(center, half_width)`` of a fixed view cube (m); ``None`` (default) follows the vehicle. A fixed view
        #: changes few pixels from frame to frame, which keeps GIFs small.
        self.view: tuple[Any, float] | None = None
        if render_mode == "human":
            plt.ion()
            plt.show(block=False)

    def clear(self) -> None:
        """Forget the trails (a new episode)."""
        self.trail.clear()
        self.ref_trail.clear()

    def _make_artists(self, n_rotors: int, n_actions: int) -> dict[str, Any]:
        ax, nan3 = self.ax, _HIDDEN
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(self.plt.MaxNLocator(4))  # fewer ticks: less to draw, easier to read
        artists = {
            "arms": [ax.plot(*nan3, color="0.3", lw=2)[0] for _ in range(n_rotors)],
            "hubs": ax.plot(*nan3, color="0.1", marker="o", ms=4, ls="none")[0],
            "thrust": [ax.plot(*nan3, color="tab:orange", lw=1.5)[0] for _ in range(n_rotors)],
            "body": [ax.plot(*nan3, color=c, lw=1.5)[0] for c in "rgb"],
            "ref_body": [ax.plot(*nan3, color=c, lw=0.8, ls="--")[0] for c in "rgb"],
            "trail": ax.plot(*nan3, color="tab:blue", lw=1)[0],
            "ref_trail": ax.plot(*nan3, color="tab:red", lw=0.8, ls="--")[0],
            "ref": ax.plot(*nan3, color="tab:red", marker="x", ms=7, ls="none")[0],
            # A figure text, not the 3D axes' title, which sits above the figure's top edge here.
            "title": self.fig.text(0.5, 0.965, "", ha="center", va="top", fontsize=10),
        }
        bar = self.bar_ax
        artists["bars"] = bar.bar(np.arange(n_actions), np.zeros(n_actions), color="tab:orange", width=0.6)
        bar.axhline(0.0, color="0.5", lw=0.5)
        bar.set_ylim(-1.05, 1.05)
        bar.set_yticks([-1.0, 0.0, 1.0])
        bar.set_xticks(np.arange(n_actions), [short_name(n) for n in self.spec.command_names], fontsize=8)
        bar.tick_params(axis="y", labelsize=7)
        bar.set_ylabel("action", fontsize=8)
        return artists

    def draw(
        self,
        state: np.ndarray,
        ref_position: np.ndarray,
        time: float,
        ref_rotation: np.ndarray | None = None,
        action: np.ndarray | None = None,
    ) -> np.ndarray | None:
        """Draw ``state``; returns an ``(H, W, 3)`` uint8 frame in ``rgb_array`` mode.

        Args:
            state: The vehicle's physical state.
            ref_position: Reference position (m).
            time: Simulated time (s), in the title.
            ref_rotation: Reference attitude (body-to-world); ``None`` draws no reference axes.
            action: The last action in [−1, 1]; ``None`` draws the bars at 0.
        """
        v = self.spec.module
        p = v.position(state)
        R = v.rotation(state)
        ref_position = np.asarray(ref_position, dtype=float)
        self.trail.append(p.copy())
        self.ref_trail.append(ref_position.copy())
        del self.trail[: -self.max_trail], self.ref_trail[: -self.max_trail]
        arms = np.asarray(self.spec.rotor_positions(state, self.params))
        n_actions = len(self.spec.command_names)
        if self._artists is None:
            self._artists = self._make_artists(len(arms), n_actions)
        a = self._artists
        span = max(float(np.max(np.linalg.norm(arms, axis=-1))), 0.2)
        tips = p + arms @ R.T
        for line, tip in zip(a["arms"], tips, strict=True):
            line.set_data_3d(*np.stack([p, tip]).T)
        a["hubs"].set_data_3d(*tips.T)
        axes = thrust_axes(self.spec, state, len(arms))
        for i, line in enumerate(a["thrust"]):
            if axes is None or i >= len(axes):
                line.set_data_3d(*_HIDDEN)
            else:
                line.set_data_3d(*np.stack([tips[i], tips[i] + 0.5 * span * (R @ axes[i])]).T)
        for j, line in enumerate(a["body"]):
            line.set_data_3d(*np.stack([p, p + 0.8 * span * R[:, j]]).T)
        for j, line in enumerate(a["ref_body"]):
            if ref_rotation is None:
                line.set_data_3d(*_HIDDEN)
            else:
                line.set_data_3d(*np.stack([ref_position, ref_position + 0.6 * span * ref_rotation[:, j]]).T)
        a["trail"].set_data_3d(*np.array(self.trail).T)
        a["ref_trail"].set_data_3d(*np.array(self.ref_trail).T)
        a["ref"].set_data_3d(*ref_position[:, None])
        values = np.zeros(n_actions) if action is None else np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        for rect, value in zip(a["bars"], values, strict=True):
            rect.set_height(value)
        if self.view is None:
            c = 0.5 * (p + ref_position)
            # Zoomed on the vehicle (a few arm spans) while it is near the reference, out to keep both in view.
            half = max(4.0 * span, 0.6 * float(np.max(np.abs(p - ref_position))) + 2.0 * span)
        else:
            c, half = np.asarray(self.view[0], dtype=float), float(self.view[1])
        ax = self.ax
        ax.set_xlim(c[0] - half, c[0] + half)
        ax.set_ylim(c[1] - half, c[1] + half)
        ax.set_zlim(c[2] - half, c[2] + half)
        error = float(np.linalg.norm(p - ref_position))
        a["title"].set_text(f"{self.spec.name}  t = {time:5.2f} s  |p − p_d| = {error:.3f} m")
        self.fig.canvas.draw()
        if self.mode == "rgb_array":
            return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()
        self.plt.pause(1e-3)
        return None

    def close(self) -> None:
        """Close the figure."""
        self.plt.close(self.fig)
