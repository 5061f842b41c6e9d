#!/usr/bin/env python
"""Write the README's GIFs: each vehicle's Track task flown by the report's controller, docs/figures/<env>.gif.

    python docs/make_gifs.py [--seconds 4] [--out docs/figures]

A GIF cannot play the env's 100 frames per second (browsers slow delays under 20 ms down to 100 ms), so every
4th control step is kept and played at 25 fps: real time, as the env's own videos at render_fps are.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
from PIL import Image

import rwvtol_gym  # noqa: F401  (registers the rwvtol/* ids)
from baselines import make_baseline

ENVS = ("rwvtol/Helicopter-Track-v0", "rwvtol/Hexacopter-Track-v1", "rwvtol/TiltQuad-Track-v0")
KEEP_EVERY = 4  # 100 Hz control / 4 = 25 fps
SIZE = 360  # pixels: small files, still legible


def _palette() -> Image.Image:
    """The renderer's colours, each with its antialiasing blends towards white, and 16 greys."""
    from matplotlib.colors import to_rgb

    names = ("r", "g", "b", "tab:blue", "tab:red", "tab:orange")
    colours = [np.array(to_rgb(c)) for c in names]
    rgb = [w + (1.0 - w) * c for c in colours for w in (0.0, 0.25, 0.5, 0.75)]
    rgb += [np.full(3, g) for g in np.linspace(0.0, 1.0, 16)]
    flat = (np.clip(np.array(rgb), 0.0, 1.0) * 255).round().astype(np.uint8).ravel().tolist()
    image = Image.new("P", (1, 1))
    image.putpalette(flat + flat[-3:] * (256 - len(rgb)))  # padded with white
    return image


def record_gif(env_id: str, path: Path, seconds: float, seed: int = 0) -> Path:
    """Fly ``env_id``'s baseline for ``seconds`` and write every ``KEEP_EVERY``-th frame to ``path``."""
    env = gym.make(env_id, render_mode="rgb_array")
    obs, _ = env.reset(seed=seed)
    controller = make_baseline(env)
    fps = env.metadata["render_fps"] / KEEP_EVERY
    env.render()
    # A fixed view over the reference path: the auto-centred one moves the whole picture every frame, which
    # triples the file size.
    t = np.arange(0.0, seconds, 0.05)
    path_points = env.unwrapped.task.trajectory(t).position
    low, high = path_points.min(axis=0), path_points.max(axis=0)
    env.unwrapped._renderer.view = (0.5 * (low + high), 0.5 * float(np.max(high - low)) + 0.4)
    frames: list[Image.Image] = []
    for step in range(int(round(seconds * env.metadata["render_fps"]))):
        if step % KEEP_EVERY == 0:
            frames.append(Image.fromarray(env.render()).resize((SIZE, SIZE), Image.LANCZOS))
        action, _ = controller.predict(obs, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()
    # One fixed palette for all frames, no dithering: the unchanged pixels keep their index, so the GIF stores
    # only the changed region of a frame (an adaptive palette spends itself on the greys of the panes and
    # washes out the few coloured pixels).
    palette = _palette()
    frames = [frame.quantize(palette=palette, dither=Image.Dither.NONE) for frame in frames]
    path.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(
        path, save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)), loop=0, optimize=True
    )
    return path


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=4.0, help="simulated seconds per GIF")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "figures")
    args = parser.parse_args(argv)
    for env_id in ENVS:
        path = record_gif(env_id, args.out / f"{env_id.split('/')[1]}.gif", args.seconds)
        print(f"{path}: {path.stat().st_size / 1024:.0f} KB")


if __name__ == "__main__":
    main()
