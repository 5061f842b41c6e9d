"""Property-based checks of the envs' input handling (hypothesis; issue 10).

Drawn constructor arguments, disturbance options, reset options and actions, good and bad mixed: every call
either raises a ``ValueError``/``TypeError`` whose message names the offending argument, or it works and the
step is finite (observation inside its Box, finite reward). A rejected call changes nothing.
"""

import math

import gymnasium as gym
import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import rwvtol_gym
from rwvtol_gym import spatial

# The env classes themselves, not gym.make: its passive checker warns about the bad input this test feeds.
ENV_CLASSES = {env_id: type(gym.make(env_id).unwrapped) for env_id in rwvtol_gym.ENV_IDS}

# Scalars that are wrong in kind or value, mixed with plausible ones.
BAD_SCALARS = st.sampled_from([float("nan"), float("inf"), -1.0, 0.0, "1", 1j, True, None, [1.0]])


def _maybe_bad(good: st.SearchStrategy, bad: st.SearchStrategy = BAD_SCALARS) -> st.SearchStrategy:
    # Bad one time in ten: with several arguments drawn at once, most envs must still get built.
    return st.integers(0, 9).flatmap(lambda k: bad if k == 0 else good)


RATES = st.sampled_from([(100.0, 1000.0), (50, 1000), (100.0, 400.0), (25.0, 500.0)])
WEIGHT_NAMES = ("position", "attitude", "velocity", "rates", "effort", "smoothness", "termination")
REWARD_WEIGHTS = _maybe_bad(
    st.one_of(st.none(), st.dictionaries(st.sampled_from(WEIGHT_NAMES), _maybe_bad(st.floats(0.0, 1e3)), max_size=3)),
    st.sampled_from([{"bogus": 1.0}, 5.0, "position"]),
)
UNIT = st.floats(0.0, 5.0)
DISTURBANCES = st.one_of(
    st.none(),
    _maybe_bad(st.sampled_from(["nominal", "wind", "gusts", "mismatch", "noise", "lag"]), st.just("hurricane")),
    st.fixed_dictionaries(
        {},
        optional={
            "wind": _maybe_bad(st.tuples(UNIT, UNIT, UNIT), st.sampled_from([(1.0, 2.0), (1j, 0.0, 0.0), ("1", 0, 0)])),
            "gust_intensity": _maybe_bad(st.tuples(UNIT, UNIT, UNIT), st.just((-1.0, 0.0, 0.0))),
            "drag_area": _maybe_bad(st.sampled_from([0.05, np.float32(0.1), None]) | st.floats(0.0, 0.5)),
            "impulse_rate": _maybe_bad(st.floats(0.0, 20.0)),
            "impulse_force": _maybe_bad(st.floats(0.0, 20.0)),
            "mass_range": _maybe_bad(st.floats(0.0, 0.6)),
            "inertia_range": _maybe_bad(st.floats(0.0, 0.5)),
            "noise_attitude": _maybe_bad(st.floats(0.0, 0.5)),
            "observation_delay": _maybe_bad(st.integers(0, 5), st.sampled_from([-1, 1.5])),
            "actuator_time_constant": _maybe_bad(st.floats(0.0, 0.2)),
        },
    ),
)
ENTRY = st.one_of(st.floats(-10.0, 10.0), st.sampled_from([float("nan"), float("inf"), 1e300, -1e300]))


@st.composite
def initial_states(draw: st.DrawFn, env: gym.Env) -> object:
    """An ``initial_state`` option: absent, nominal, a random rotation, a perturbed hover state or garbage."""
    u = env.unwrapped
    v = u.sim.vehicle
    kind = draw(st.sampled_from(["none", "nominal", "rotation", "perturbed", "length", "garbage"]))
    if kind == "none":
        return None
    if kind == "nominal":
        return "nominal"
    state = v.hover_state(u.params)
    if kind == "rotation":
        euler = np.array(draw(st.tuples(*[st.floats(-math.pi, math.pi)] * 3)))
        p = np.array(draw(st.tuples(*[st.floats(-3.0, 3.0)] * 3)))
        w = np.array(draw(st.tuples(*[st.floats(-5.0, 5.0)] * 3)))
        extra = {"rotor_speeds": state[13:19]} if state.shape[0] == 19 else {}
        return v.make_state(p, np.zeros(3), spatial.euler_zyx_to_rot(euler), w, u.params, **extra)
    if kind == "perturbed":
        idx = draw(st.lists(st.integers(0, state.shape[0] - 1), min_size=1, max_size=3))
        for i in idx:
            state[i] = draw(ENTRY)
        return state
    if kind == "length":
        return state[: draw(st.integers(0, state.shape[0] - 1))]
    return draw(st.sampled_from(["upside-down", [[1.0], [2.0, 3.0]], state + 0.5j, {"p": 1}]))


ACTIONS = st.sampled_from(["uniform", "nan", "huge", "complex", "shape", "strings"])


def _action(kind: str, shape: tuple[int, ...], rng: np.random.Generator) -> object:
    a = rng.uniform(-3.0, 3.0, shape)  # beyond ±1: clipped
    if kind == "nan":
        a[rng.integers(shape[0])] = np.nan
    elif kind == "huge":
        a[rng.integers(shape[0])] = 1e308  # finite in float64 (the env clips it); float32 would make it inf
        return a
    elif kind == "complex":
        return a + 1j * rng.uniform(-1.0, 1.0, shape)
    elif kind == "shape":
        return a[:-1]
    elif kind == "strings":
        return a.astype(str)
    return a.astype(np.float32)


def _names_an_argument(exc: Exception, names: set[str]) -> bool:
    return any(name in str(exc) for name in names)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    env_id=st.sampled_from(rwvtol_gym.ENV_IDS),
    rates=_maybe_bad(RATES),
    reward_weights=REWARD_WEIGHTS,
    disturbances=DISTURBANCES,
    data=st.data(),
)
def test_drawn_arguments_raise_naming_them_or_step_finitely(env_id, rates, reward_weights, disturbances, data):
    kwargs = {"reward_weights": reward_weights, "disturbances": disturbances}
    if isinstance(rates, tuple):
        kwargs["control_hz"], kwargs["physics_hz"] = rates
    else:
        kwargs[data.draw(st.sampled_from(["control_hz", "physics_hz"]))] = rates
    names = set(kwargs)
    for value in (reward_weights, disturbances):
        if isinstance(value, dict):
            names |= set(value)
    try:
        env = ENV_CLASSES[env_id](task=env_id.split("-")[1], **kwargs)
    except (ValueError, TypeError) as exc:
        assert _names_an_argument(exc, names), f"{exc!r} names none of {sorted(names)}"
        return

    initial = data.draw(initial_states(env))
    event("constructed")
    seed = data.draw(st.integers(0, 2**16))
    obs, _ = env.reset(seed=seed)
    state = env.unwrapped.state
    try:
        obs, _ = env.reset(seed=seed + 1, options=None if initial is None else {"initial_state": initial})
    except (ValueError, TypeError) as exc:
        assert "initial_state" in str(exc), repr(exc)
        np.testing.assert_array_equal(env.unwrapped.state, state)  # the rejected reset changed nothing
    assert env.observation_space.contains(obs)

    rng = np.random.default_rng(seed)
    for kind in data.draw(st.lists(ACTIONS, min_size=1, max_size=4)):
        state = env.unwrapped.state
        try:
            obs, reward, terminated, truncated, info = env.step(_action(kind, env.action_space.shape, rng))
        except (ValueError, TypeError) as exc:
            assert kind in ("nan", "complex", "shape", "strings"), repr(exc)
            assert "action" in str(exc), repr(exc)
            np.testing.assert_array_equal(env.unwrapped.state, state)
            continue
        assert kind in ("uniform", "huge")
        event("finite step")
        assert env.observation_space.contains(obs) and math.isfinite(reward)
        assert isinstance(terminated, bool) and truncated is False
        if terminated:
            break
