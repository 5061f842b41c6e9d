"""The fused nominal step (one compiled call per env step) against the general path of the same per-row kernels.

:class:`rwvtol_gym.envs.core.RotorcraftSim` runs a nominal step through ``_control_steps`` (action map, RK4
sub-steps, observation, reward and termination in one call) and a disturbed one through the vehicle's
``integrate_rows`` and ``_step_rows``. With ``fused`` switched off a nominal sim takes the general path, so the
two can be compared on the same episodes: they must agree bit for bit (the same arithmetic, in one call or in
several), serially and across threads.
"""

from __future__ import annotations

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import rwvtol_gym
from rwvtol_gym import integrators
from rwvtol_gym.envs import core
from rwvtol_gym.envs.core import _INFO_KEYS, _state_entries, info_terms
from rwvtol_gym.vehicles import hexacopter

STEPS = 120  # long enough for random actions to end some episodes (terminations and resets included)


def rollout(env_id: str, fused: bool, num_envs: int = 5, seed: int = 4, disturbances: str | None = None) -> list[tuple]:
    """A VectorEnv rollout with random actions (autoresets included), the fused step on or off."""
    envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", disturbances=disturbances)
    sim = envs.unwrapped.sim
    assert sim.fused
    sim.fused = fused
    rng = np.random.default_rng(seed)
    records = [envs.reset(seed=seed)[0]]
    for _ in range(STEPS):
        a = rng.uniform(-1.3, 1.3, envs.action_space.shape).astype(np.float32)  # some beyond the clip
        obs, reward, terminated, truncated, info = envs.step(a)
        records.append((obs, reward, terminated, {k: info[k] for k in (*_INFO_KEYS, "termination_reason")}))
    records.append((sim.state.copy(), sim.prev_action.copy(), sim.steps.copy()))
    return records


def assert_records_equal(a: list, b: list) -> None:
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x if isinstance(x, tuple) else (x,), y if isinstance(y, tuple) else (y,), strict=True):
            if isinstance(u, dict):
                assert u.keys() == v.keys()
                for key in u:
                    np.testing.assert_array_equal(u[key], v[key], err_msg=key)
            else:
                np.testing.assert_array_equal(u, v)


@pytest.mark.parametrize("env_id", rwvtol_gym.ENV_IDS)
def test_fused_step_equals_the_general_path_bit_for_bit(env_id):
    fused = rollout(env_id, fused=True)
    assert any(np.any(rec[2]) for rec in fused[1:-1]), "no episode ended: the test would miss the reset path"
    assert_records_equal(fused, rollout(env_id, fused=False))


@pytest.mark.parametrize("env_id", rwvtol_gym.ENV_IDS[::2])
def test_fused_step_across_threads_equals_the_serial_loop(env_id, monkeypatch):
    serial = rollout(env_id, fused=True)
    monkeypatch.setattr(integrators, "PARALLEL_MIN_ROWS", 1)
    assert_records_equal(rollout(env_id, fused=True), serial)


@pytest.mark.parametrize("env_id", rwvtol_gym.ENV_IDS[::2])
def test_randomised_fused_step_equals_the_general_path_serially_and_across_threads(env_id, monkeypatch):
    # Parameter randomisation alone keeps the fused step, each row on its own parameter vector.
    fused = rollout(env_id, fused=True, disturbances="mismatch")
    assert any(np.any(rec[2]) for rec in fused[1:-1]), "no episode ended: the test would miss the new draws"
    assert_records_equal(fused, rollout(env_id, fused=False, disturbances="mismatch"))
    assert not np.array_equal(fused[-1][0], rollout(env_id, fused=True)[-1][0])  # the parameters matter
    monkeypatch.setattr(integrators, "PARALLEL_MIN_ROWS", 1)
    assert_records_equal(rollout(env_id, fused=True, disturbances="mismatch"), fused)


@pytest.mark.parametrize("env_id", rwvtol_gym.ENV_IDS[::2])
def test_single_env_fast_path_equals_its_general_path(env_id):
    # float32 actions take the single env's fast path; a list of floats the checked one (same numbers).
    fast, checked = gym.make(env_id), gym.make(env_id)
    rng = np.random.default_rng(1)
    obs_a, info_a = fast.reset(seed=2)
    obs_b, info_b = checked.reset(seed=2)
    for _ in range(60):
        a = rng.uniform(-1.2, 1.2, fast.action_space.shape).astype(np.float32)
        out_a = fast.step(a)
        out_b = checked.step([float(v) for v in a])
        np.testing.assert_array_equal(out_a[0], out_b[0])
        assert out_a[1:4] == out_b[1:4]
        assert out_a[4] == out_b[4] and list(out_a[4]) == list(out_b[4])
        assert all(type(v) is float for k, v in out_a[4].items() if k != "termination_reason")
        if out_a[2]:
            fast.reset()
            checked.reset()


@pytest.mark.parametrize("env_id", rwvtol_gym.ENV_IDS[::2])
def test_non_finite_action_on_the_fast_path_raises_and_changes_nothing(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, np.float32))
    sim = env.unwrapped.sim
    before = (sim.state.copy(), sim.prev_action.copy(), sim.steps.copy())
    for bad in (np.nan, np.inf):
        a = np.zeros(env.action_space.shape, np.float32)
        a[-1] = bad
        with pytest.raises(ValueError, match="finite"):
            env.step(a)
        for x, y in zip(before, (sim.state, sim.prev_action, sim.steps), strict=True):
            np.testing.assert_array_equal(x, y)


def test_info_terms_are_the_info_keys_in_order():
    assert tuple(info_terms(list(range(8)))) == _INFO_KEYS
    assert list(info_terms(list(range(8))).values()) == list(range(8))


def test_extra_blocks_are_gathered_only_when_they_are_state_entries():
    spec = core.get_spec("Hexacopter")
    params = hexacopter.PRESETS["firefly"]
    np.testing.assert_array_equal(_state_entries(spec, params, 19), np.arange(13, 19))
    # Only the extras are read; blocks computed from the state (not entries of it) take the general path.
    computed = SimpleNamespace(extras={"speeds": (lambda state, p: np.abs(state[..., 13:]), 1.0)})
    assert _state_entries(computed, params, 19) is None
    summed = SimpleNamespace(extras={"sum": (lambda state, p: state[..., :1] + state[..., 1:2], 1.0)})
    assert _state_entries(summed, params, 19) is None
