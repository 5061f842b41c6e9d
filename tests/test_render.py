"""Rendering: render_fps is the rate of the frames the env delivers, and a frame shows the rotor and tilt state,
the last action and the reference, drawn on one reused figure."""

import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from rwvtol_gym import ENV_IDS
from rwvtol_gym.envs.render import short_name
from rwvtol_gym.envs.rotorcraft_env import RotorcraftEnv


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_fps_is_the_control_rate(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    # One frame per step (what RecordVideo records): a video at render_fps plays in simulated real time.
    assert env.metadata["render_fps"] == pytest.approx(1.0 / env.unwrapped.control_dt) == 100
    env.close()


def test_render_fps_follows_control_hz_without_touching_the_class_attribute():
    env = gym.make("rwvtol/Hexacopter-Hover-v1", render_mode="rgb_array", control_hz=50.0)
    assert env.metadata["render_fps"] == 50
    assert RotorcraftEnv.metadata["render_fps"] == 100
    assert type(env.unwrapped).metadata["render_fps"] == 100  # the class dict was copied, not mutated
    assert gym.make("rwvtol/Hexacopter-Hover-v1").metadata["render_fps"] == 100


def test_recorded_video_lasts_the_simulated_time(tmp_path):
    pytest.importorskip("moviepy", reason="Gymnasium's RecordVideo writes with moviepy (zoo extra)")
    imageio = pytest.importorskip("imageio.v2")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(
        gym.make("rwvtol/TiltQuad-Hover-v0", render_mode="rgb_array", control_hz=50.0, max_episode_steps=25),
        str(tmp_path / "videos"),
        episode_trigger=lambda _: True,
    )
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        done = terminated or truncated
    env.close()
    (video,) = (tmp_path / "videos").glob("*.mp4")
    reader = imageio.get_reader(str(video))
    n_frames = sum(1 for _ in reader)
    fps = reader.get_meta_data()["fps"]
    assert fps == pytest.approx(50)
    assert n_frames / fps == pytest.approx((25 + 1) / 50.0, abs=0.05)  # reset frame + 25 steps of 20 ms


def test_renderer_reuses_its_figure_and_artists():
    env = gym.make("rwvtol/Hexacopter-Hover-v1", render_mode="rgb_array")
    env.reset(seed=0)
    env.render()
    renderer = env.unwrapped._renderer
    fig, n_lines = renderer.fig, len(renderer.ax.lines)
    for _ in range(5):
        env.step(env.action_space.sample())
        frame = env.render()
    assert renderer.fig is fig and len(renderer.ax.lines) == n_lines  # updated in place, nothing added
    env.reset(seed=1)
    assert env.render().shape == frame.shape and len(renderer.trail) == 1  # a new episode's trail
    env.close()


def test_tiltquad_frame_shows_tilted_thrust_axes_and_the_last_action():
    env = gym.make("rwvtol/TiltQuad-Hover-v0", render_mode="rgb_array")
    env.reset(seed=0)
    u = env.unwrapped
    action = np.linspace(-0.9, 0.9, 8).astype(np.float32)  # tilt rates nonzero: the propellers turn
    for _ in range(20):
        env.step(action)
    env.render()
    artists = u._renderer._artists
    np.testing.assert_allclose([bar.get_height() for bar in artists["bars"]], action, atol=1e-6)
    v, state = u.vehicle_spec.module, u.state
    R = v.rotation(state)
    expected = (R @ v.propeller_rotations(v.tilt_angles(state))[..., :, 2].T).T
    assert np.max(np.abs(v.tilt_angles(state))) > 0.05  # tilted enough for the check to mean something
    for line, axis in zip(artists["thrust"], expected, strict=True):
        xs, ys, zs = line.get_data_3d()
        direction = np.array([xs[1] - xs[0], ys[1] - ys[0], zs[1] - zs[0]])
        np.testing.assert_allclose(direction / np.linalg.norm(direction), axis, atol=1e-9)
    ref = u.sim.reference(u.sim.t, slice(0, 1))
    xs, ys, zs = artists["ref"].get_data_3d()
    np.testing.assert_allclose([xs[0], ys[0], zs[0]], ref.position[0])
    env.close()


def test_command_labels():
    assert short_name("rotor_speed_3") == r"$\omega_{3}$"
    assert short_name("tilt_rate_1") == r"$\dot\alpha_{1}$"
    assert short_name("tail_rotor_thrust") == "$T_t$"


def test_readme_gif_script_writes_a_small_real_time_gif(tmp_path):
    from PIL import Image

    path = Path(__file__).resolve().parent.parent / "docs" / "make_gifs.py"
    spec = importlib.util.spec_from_file_location("make_gifs", path)
    make_gifs = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_gifs)
    gif = make_gifs.record_gif("rwvtol/TiltQuad-Track-v0", tmp_path / "t.gif", seconds=0.2)
    with Image.open(gif) as image:
        # every 4th of 20 steps at 100 Hz, 40 ms each: 0.2 s of flight plays in 0.2 s
        assert image.n_frames == 5 and image.info["duration"] == 40
    assert gif.stat().st_size < 60_000
