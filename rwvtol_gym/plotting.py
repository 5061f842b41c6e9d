"""Figures for the report reproduction and the benchmark (matplotlib, imported lazily, Agg backend)."""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

#: One colour per policy label, the same in every panel of every figure (matplotlib's tab10 hues; the
#: classical controllers in black and grey). Labels not listed get :func:`policy_colour`'s fallback.
POLICY_COLOURS = {
    "baseline": "#000000",
    "rival": "#7f7f7f",
    "PPO": "#1f77b4",
    "PPO-DR": "#ff7f0e",
    "SAC": "#2ca02c",
    "TD3": "#8c564b",
    "TD3-DR": "#e377c2",
    "TQC": "#d62728",
    "CROSSQ": "#9467bd",
}
# Fallback hues for labels outside POLICY_COLOURS (tab20's, minus those already taken above).
_SPARE_COLOURS = (
    "#bcbd22",
    "#17becf",
    "#aec7e8",
    "#ffbb78",
    "#98df8a",
    "#ff9896",
    "#c5b0d5",
    "#c49c94",
    "#f7b6d2",
)


def policy_colour(label: str) -> str:
    """The colour of a policy label: :data:`POLICY_COLOURS`, else a spare colour chosen by the label's CRC-32.

    The fallback depends on the label alone (not on the order of a figure's policies nor on Python's salted
    ``hash``), so an unlisted label keeps its colour across panels, figures and runs.
    """
    if label in POLICY_COLOURS:
        return POLICY_COLOURS[label]
    return _SPARE_COLOURS[zlib.crc32(label.encode()) % len(_SPARE_COLOURS)]


def pyplot():
    """matplotlib's pyplot on the non-interactive Agg backend (imported lazily: figures only)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_timeseries(
    t: np.ndarray,
    series: Mapping[str, np.ndarray],
    ylabel: str,
    title: str,
    path: str | Path,
    logy: bool = False,
    caption: str | None = None,
) -> Path:
    """One axes of named time series; returns the written PNG path.

    Args:
        t: Times (s), shape ``(K,)``.
        series: Label → values of shape ``(K,)``; a label starting with ``ref`` is drawn dashed.
        ylabel: Y-axis label with units.
        title: Figure title.
        path: Output PNG.
        logy: Logarithmic y axis (for errors).
        caption: Optional note printed under the axes (e.g. where the run departs from the report).
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for label, y in series.items():
        style = "--" if label.lower().startswith("ref") else "-"
        ax.plot(t[: len(y)], y, style, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if logy:
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    if caption:
        fig.text(0.01, 0.01, caption, fontsize=7, wrap=True)
        fig.subplots_adjust(bottom=0.22)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_trajectory_3d(
    positions: np.ndarray,
    rotations: np.ndarray,
    title: str,
    path: str | Path,
    reference: np.ndarray | None = None,
    n_frames: int = 12,
    axis_length: float | None = None,
    frames: Sequence[int] | None = None,
) -> Path:
    """3D path with body axes (x red, y green, z blue) drawn at ``n_frames`` instants.

    Args:
        positions: World positions, shape ``(K, 3)``.
        rotations: Body-to-world rotations, shape ``(K, 3, 3)``.
        title: Figure title.
        path: Output PNG.
        reference: Optional reference positions, shape ``(K, 3)``, drawn dashed red.
        n_frames: Number of body-axis triads, evenly spaced (ignored when ``frames`` is given).
        axis_length: Triad length (m); default 10 % of the path's extent.
        frames: Explicit sample indices for the triads.
    """
    plt = pyplot()
    fig = plt.figure(figsize=(6, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*positions.T, "b-", lw=1.2, label="vehicle")
    if reference is not None:
        ax.plot(*reference.T, "r--", lw=1.0, label="reference")
    ax.scatter(*positions[0], color="k", s=15, label="start")
    extent = float(np.ptp(positions, axis=0).max()) or 1.0
    L = axis_length if axis_length is not None else 0.1 * extent
    idx = frames if frames is not None else np.linspace(0, len(positions) - 1, n_frames).astype(int)
    for k in idx:
        for j, color in enumerate("rgb"):
            tip = positions[k] + L * rotations[k][:, j]
            ax.plot(*np.stack([positions[k], tip]).T, color=color, lw=1.0)
    # Equal scales on the three axes, so the body-axis triads are not stretched.
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    if reference is not None:
        lo, hi = np.minimum(lo, reference.min(axis=0)), np.maximum(hi, reference.max(axis=0))
    centre, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo) + 2.0 * L) or 1.0
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
