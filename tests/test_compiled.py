"""The compiled (numba) simulation path against the same source run interpreted, and against the numpy parts.

The reference for every kernel is its own source executed by the Python interpreter: a subprocess imports the
package with ``NUMBA_DISABLE_JIT=1`` (numba then returns the plain functions) and evaluates the same inputs.
That exercises the interpreted version of every compiled function, including the row loops and the env's
observation/reward pass, and catches a stale numba cache. In-process checks cover what needs no interpreter:
the compiled integrator against :func:`rwvtol_gym.integrators.integrate` over the public ``derivative``, batch
against single rows, the parallel loop against the serial one, the projection against the SVD of
:func:`rwvtol_gym.spatial.project_to_so3`, the external wrench by known answers, and divergence handling.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import rwvtol_gym
from rwvtol_gym import disturbances, integrators, spatial
from rwvtol_gym.integrators import integrate
from rwvtol_gym.vehicles import helicopter, hexacopter, tiltquad

CASES = {
    "helicopter-report": (helicopter, helicopter.PRESETS["report"]),
    "helicopter-xcell60": (helicopter, helicopter.PRESETS["xcell60"]),
    "hexacopter-report": (hexacopter, hexacopter.PRESETS["report"]),
    "hexacopter-report-lag": (hexacopter, dataclasses.replace(hexacopter.PRESETS["report"], motor_time_constant=0.02)),
    "hexacopter-firefly": (hexacopter, hexacopter.PRESETS["firefly"]),
    "hexacopter-firefly-no-lag": (
        hexacopter,
        dataclasses.replace(hexacopter.PRESETS["firefly"], motor_time_constant=0.0),
    ),
    "tiltquad-report": (tiltquad, tiltquad.PRESETS["report"]),
    "tiltquad-realistic": (tiltquad, tiltquad.PRESETS["realistic"]),
}
N_ROWS = 12
DT, N_STEPS = 1e-3, 5
ENV_STEPS = 6
RTOL = 1e-12
RATES = {helicopter: slice(15, 18), hexacopter: slice(10, 13), tiltquad: slice(15, 18)}  # ω in each layout


def random_case(name: str, n: int = N_ROWS, seed: int = 0) -> dict[str, np.ndarray]:
    """Random states (away from hover, tilt stops included), inputs around trim and external wrenches."""
    mod, p = CASES[name]
    rng = np.random.default_rng([seed, sorted(CASES).index(name)])
    R = spatial.euler_zyx_to_rot(rng.uniform(-1.2, 1.2, (n, 3)))
    extras = {}
    if mod is tiltquad:
        alpha = rng.uniform(-1.2, 1.2, (n, 4))
        alpha[:2] = np.sign(alpha[:2]) * p.tilt_limit  # at the stops: the rate must be blocked one way
        extras["tilt_angles"] = alpha
    if mod is hexacopter and p.has_motor_lag:
        extras["rotor_speeds"] = hexacopter.hover_rotor_speed(p) * rng.uniform(0.5, 1.5, (n, 6))
    x = mod.make_state(rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), R, rng.normal(size=(n, 3)), p, **extras)
    u0 = mod.hover_inputs(p)
    u = u0 * rng.uniform(0.6, 1.4, (n, u0.size)) + 0.05 * rng.normal(size=(n, u0.size))
    if mod is tiltquad:
        u[:, 4:] = rng.uniform(-3.0, 3.0, (n, 4))
    scale = np.r_[np.full(3, p.mass * 9.81), np.full(3, 0.1)]
    external = scale * rng.normal(size=(n, 6))
    return {"state": x, "inputs": u, "external": external}


# The reference: this script runs in a subprocess with NUMBA_DISABLE_JIT=1 on inputs written by the test.
REFERENCE_SCRIPT = textwrap.dedent(
    """
    import sys
    import numpy as np
    import numba
    assert numba.config.DISABLE_JIT, "the reference must run interpreted"
    import gymnasium as gym
    import rwvtol_gym
    sys.path.insert(0, sys.argv[3])
    import test_compiled as t
    from rwvtol_gym.envs import core
    for fn in (t.helicopter._derivative_row, t.hexacopter._derivative_row, t.tiltquad._derivative_row, core._step_rows):
        assert not hasattr(fn, "py_func"), "a compiled function in the interpreted reference"

    data = np.load(sys.argv[1])
    out = {}
    for name, (mod, p) in t.CASES.items():
        x, u, e = (data[f"{name}/{k}"] for k in ("state", "inputs", "external"))
        out[f"{name}/derivative"] = mod.derivative(x, u, p)
        out[f"{name}/derivative_external"] = mod.derivative(x, u, p, e)
        y, d = mod.integrate_rows(x, u, p, t.DT, t.N_STEPS, external=e)
        out[f"{name}/integrate"], out[f"{name}/diverged"] = y, d
        out[f"{name}/project"] = mod.project(x + 1e-4 * data[f"{name}/noise"])
        out[f"{name}/kinematics"] = mod.kinematics(x)
    for env_id, obs, rew in t.env_rollout(data):
        out[f"{env_id}/obs"], out[f"{env_id}/reward"] = obs, rew
    np.savez(sys.argv[2], **out)
    """
)


def env_rollout(data: dict[str, np.ndarray]):  # noqa: ANN201 - a generator of (env_id, obs, rewards)
    """A few steps of every env with fixed actions (used by the reference script and by the test)."""
    for env_id in rwvtol_gym.ENV_IDS:
        env = gym.make(env_id)
        obs, _ = env.reset(seed=3)
        observations, rewards = [obs], []
        for a in data[f"{env_id}/actions"]:
            obs, r, term, _, _ = env.step(a.astype(np.float32))
            observations.append(obs)
            rewards.append(r)
            if term:
                break
        yield env_id, np.array(observations), np.array(rewards)


@pytest.fixture(scope="module")
def interpreted(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict]:
    """Inputs, and the outputs of the interpreted source on them (one subprocess for the whole module)."""
    tmp = tmp_path_factory.mktemp("compiled")
    data = {}
    for name in CASES:
        for key, value in random_case(name).items():
            data[f"{name}/{key}"] = value
        data[f"{name}/noise"] = np.random.default_rng(7).normal(size=data[f"{name}/state"].shape)
    rng = np.random.default_rng(5)
    for env_id in rwvtol_gym.ENV_IDS:
        size = gym.make(env_id).action_space.shape
        data[f"{env_id}/actions"] = rng.uniform(-0.7, 0.7, (ENV_STEPS,) + size)
    np.savez(tmp / "inputs.npz", **data)
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    script = tmp / "reference.py"
    script.write_text(REFERENCE_SCRIPT)
    subprocess.run(
        [sys.executable, str(script), str(tmp / "inputs.npz"), str(tmp / "out.npz"), str(Path(__file__).parent)],
        env=env,
        check=True,
        timeout=300,
    )
    with np.load(tmp / "out.npz") as out:
        return data, dict(out)


def assert_close(actual: np.ndarray, desired: np.ndarray, rtol: float = RTOL) -> None:
    # Relative to each row's scale: entries that cancel to ~0 are compared at the size of their row.
    scale = np.max(np.abs(desired), axis=-1, keepdims=True)
    np.testing.assert_array_less(np.abs(actual - desired), rtol * np.maximum(np.abs(desired), scale) + 1e-300)


# ----------------------------------------------------------------------------------------------------------------
# compiled == interpreted (the same source)
@pytest.mark.parametrize("name", sorted(CASES))
def test_compiled_kernels_equal_interpreted_source(name, interpreted):
    data, ref = interpreted
    mod, p = CASES[name]
    x, u, e = (data[f"{name}/{k}"] for k in ("state", "inputs", "external"))
    assert_close(mod.derivative(x, u, p), ref[f"{name}/derivative"])
    assert_close(mod.derivative(x, u, p, e), ref[f"{name}/derivative_external"])
    y, d = mod.integrate_rows(x, u, p, DT, N_STEPS, external=e)
    assert_close(y, ref[f"{name}/integrate"])
    np.testing.assert_array_equal(d, ref[f"{name}/diverged"])
    assert_close(mod.project(x + 1e-4 * data[f"{name}/noise"]), ref[f"{name}/project"])
    assert_close(mod.kinematics(x), ref[f"{name}/kinematics"])


def test_env_step_pass_equals_interpreted_source(interpreted):
    """The compiled observation/reward/termination pass of the envs against its interpreted source."""
    data, ref = interpreted
    for env_id, obs, rew in env_rollout(data):
        np.testing.assert_allclose(obs, ref[f"{env_id}/obs"], rtol=1e-6, atol=1e-6)  # float32 observations
        np.testing.assert_allclose(rew, ref[f"{env_id}/reward"], rtol=1e-12, atol=1e-12)


# ----------------------------------------------------------------------------------------------------------------
# the compiled integrator against the numpy RK4 over the public derivative
@pytest.mark.parametrize("name", sorted(CASES))
def test_compiled_integrator_equals_numpy_rk4_with_projection(name):
    mod, p = CASES[name]
    c = random_case(name, seed=1)
    x, u, e = c["state"], c["inputs"], c["external"]
    y, diverged = mod.integrate_rows(x, u, p, DT, 10)
    assert not diverged.any()
    assert_close(y, integrate(mod.derivative, x, u, p, DT, 10, mod.project))
    # The external wrench is held over the steps, as the inputs.
    y_e, _ = mod.integrate_rows(x, u, p, DT, 10, external=e)
    f_e = lambda s, v, q: mod.derivative(s, v, q, e)  # noqa: E731
    assert_close(y_e, integrate(f_e, x, u, p, DT, 10, mod.project))
    assert not np.allclose(y_e, y)
    # The input state is not modified.
    np.testing.assert_array_equal(x, c["state"])


@pytest.mark.parametrize("name", sorted(CASES))
def test_batch_equals_single_rows_and_parallel_equals_serial(name, monkeypatch):
    mod, p = CASES[name]
    c = random_case(name, seed=2)
    x, u, e = c["state"], c["inputs"], c["external"]
    d = mod.derivative(x, u, p, e)
    y, _ = mod.integrate_rows(x, u, p, DT, 3, external=e)
    for i in range(N_ROWS):
        np.testing.assert_array_equal(d[i], mod.derivative(x[i], u[i], p, e[i]))
        np.testing.assert_array_equal(y[i], mod.integrate_rows(x[i], u[i], p, DT, 3, external=e[i])[0])
    # Broadcasting one input row against the batch, and batch shapes beyond (N,).
    np.testing.assert_array_equal(mod.derivative(x, u[0], p)[5], mod.derivative(x[5], u[0], p))
    xs = x.reshape(3, 4, -1)
    np.testing.assert_array_equal(mod.derivative(xs, u.reshape(3, 4, -1), p).reshape(d.shape), mod.derivative(x, u, p))
    monkeypatch.setattr(integrators, "PARALLEL_MIN_ROWS", 1)
    y_parallel, _ = mod.integrate_rows(x, u, p, DT, 3, external=e)
    np.testing.assert_array_equal(y_parallel, y)


@pytest.mark.parametrize("name", sorted(CASES))
def test_per_row_params_in_one_call_equal_one_call_per_row(name, monkeypatch):
    """Parameter rows ``(N, P)``: row i of the one batched call equals its own call with its own Params, exactly."""
    mod, p = CASES[name]
    c = random_case(name, seed=3)
    x, u, e = c["state"], c["inputs"], c["external"]
    options = disturbances.CONDITIONS["mismatch"]
    rngs = [np.random.default_rng([4, i]) for i in range(N_ROWS)]
    drawn = [disturbances.randomise_params(p, options, rng) for rng in rngs]
    rows = np.stack([mod.params_vector(q) for q in drawn])
    assert len({q.mass for q in drawn}) == N_ROWS  # every row its own vehicle
    y, diverged = mod.integrate_rows(x, u, rows, DT, 3, external=e)
    for i in range(N_ROWS):
        y_i, d_i = mod.integrate_rows(x[i : i + 1], u[i : i + 1], drawn[i], DT, 3, external=e[i : i + 1])
        np.testing.assert_array_equal(y[i], y_i[0])
        assert diverged[i] == d_i[0]
    # One row of parameters broadcasts to every state row, as one Params does.
    np.testing.assert_array_equal(
        mod.integrate_rows(x, u, rows[:1], DT, 3)[0], mod.integrate_rows(x, u, drawn[0], DT, 3)[0]
    )
    monkeypatch.setattr(integrators, "PARALLEL_MIN_ROWS", 1)
    np.testing.assert_array_equal(mod.integrate_rows(x, u, rows, DT, 3, external=e)[0], y)
    for bad in (rows[:, :-1], rows[:2], rows[0], np.where(np.arange(rows.shape[1]) == 0, np.nan, rows)):
        with pytest.raises(ValueError, match="params|pvecs"):
            mod.integrate_rows(x, u, bad, DT, 3)


# ----------------------------------------------------------------------------------------------------------------
# the external wrench, by known answers
@pytest.mark.parametrize("name", sorted(CASES))
def test_external_world_force_cancels_gravity_and_body_torque_gives_inverse_inertia(name):
    mod, p = CASES[name]
    c = random_case(name, seed=3)
    n = N_ROWS
    spun_down = {"rotor_speeds": np.zeros((n, 6))} if mod is hexacopter and p.has_motor_lag else {}
    zeros = np.zeros((n, 3))
    rest = mod.make_state(c["state"][:, :3], zeros, mod.rotation(c["state"]), zeros, p, **spun_down)
    idle = np.zeros((n, mod.INPUT_SIZE))  # no thrust (and, for the helicopter, no tail or flapping)
    g = 9.81
    lift = np.zeros((n, 6))
    lift[:, 2] = p.mass * g
    # At rest with no thrust the body falls at g; a world force m·g·e3 holds it: zero linear acceleration.
    free = mod.derivative(rest, idle, p)
    held = mod.derivative(rest, idle, p, lift)
    lin = slice(3, 6)  # world velocity, or the helicopter's body velocity
    if mod is helicopter:
        # A helicopter at zero thrust still feels its rotor's profile drag torque, but no force.
        np.testing.assert_allclose(np.einsum("nij,nj->ni", mod.rotation(rest), free[:, lin]), [[0, 0, -g]] * n,
                                   atol=1e-12)  # fmt: skip
    else:
        np.testing.assert_allclose(free[:, lin], [[0.0, 0.0, -g]] * n, atol=1e-12)
    np.testing.assert_allclose(held[:, lin], 0.0, atol=1e-12)
    # A body torque τ adds I⁻¹τ to the angular acceleration (at rest: exactly I⁻¹τ more than without it).
    tau = np.zeros((n, 6))
    tau[:, 3:] = c["external"][:, 3:]
    inertia = np.array([p.inertia_xx, p.inertia_yy, p.inertia_zz])
    rates = RATES[mod]
    np.testing.assert_allclose(mod.derivative(rest, idle, p, tau)[:, rates] - free[:, rates], tau[:, 3:] / inertia,
                               rtol=1e-12, atol=1e-15)  # fmt: skip
    # Any external wrench enters linearly, also away from rest, and None costs nothing (equals zeros).
    x, u, e = c["state"], c["inputs"], c["external"]
    np.testing.assert_array_equal(mod.derivative(x, u, p, np.zeros((n, 6))), mod.derivative(x, u, p))
    twice = mod.derivative(x, u, p, 2.0 * e) - mod.derivative(x, u, p)
    once = mod.derivative(x, u, p, e) - mod.derivative(x, u, p)
    np.testing.assert_allclose(twice, 2.0 * once, rtol=1e-9, atol=1e-9 * np.max(np.abs(once)))


# ----------------------------------------------------------------------------------------------------------------
# the projection and the kinematics against the numpy rotation helpers
def test_projection_equals_svd_with_determinant_fix():
    rng = np.random.default_rng(4)
    R = spatial.euler_zyx_to_rot(rng.uniform(-3.0, 3.0, (200, 3)))
    cases = {
        "after a step": R + 1e-12 * rng.normal(size=R.shape),
        "perturbed": R + 1e-3 * rng.normal(size=R.shape),
        "far (SVD fallback)": R + 0.5 * rng.normal(size=R.shape),
        "reflection (SVD fallback)": R * np.array([1.0, 1.0, -1.0]) + 1e-3 * rng.normal(size=R.shape),
    }
    for label, M in cases.items():
        for mod in (helicopter, tiltquad):
            x = mod.hover_state(mod.PRESETS[sorted(mod.PRESETS)[0]])
            states = np.repeat(x[None], len(M), axis=0)
            states[:, 6:15] = M.reshape(-1, 9)
            got = mod.rotation(mod.project(states))
            np.testing.assert_allclose(got, spatial.project_to_so3(M), atol=2e-14, err_msg=label)
            np.testing.assert_allclose(np.linalg.det(got), 1.0, atol=1e-14, err_msg=label)
            # Everything but R is left as it was.
            np.testing.assert_array_equal(np.delete(mod.project(states), np.s_[6:15], axis=1),
                                          np.delete(states, np.s_[6:15], axis=1))  # fmt: skip


def test_hexacopter_projection_normalises_the_quaternion_as_spatial():
    rng = np.random.default_rng(6)
    p = hexacopter.PRESETS["firefly"]
    x = random_case("hexacopter-firefly", seed=4)["state"]
    x[:, 6:10] *= rng.uniform(0.5, 2.0, (N_ROWS, 1))
    np.testing.assert_array_equal(hexacopter.project(x)[:, 6:10], spatial.normalize_quat(x[:, 6:10]))
    assert hexacopter.state_size(p) == x.shape[1]


@pytest.mark.parametrize("name", sorted(CASES))
def test_kinematics_equal_the_accessors(name):
    mod, _ = CASES[name]
    x = random_case(name, seed=5)["state"]
    k = mod.kinematics(x)
    np.testing.assert_array_equal(k[:, 0:3], mod.position(x))
    np.testing.assert_array_equal(k[:, 15:18], mod.body_rates(x))
    R = mod.rotation(x)
    np.testing.assert_array_equal(k[:, 6:15], R.reshape(-1, 9))
    if mod is hexacopter:
        np.testing.assert_array_equal(R, spatial.quat_to_rot(hexacopter.quaternion(x)))
    if mod is helicopter:
        np.testing.assert_allclose(k[:, 3:6], np.einsum("nij,nj->ni", R, helicopter.body_velocity(x)), rtol=1e-14,
                                   atol=1e-15)  # fmt: skip
    else:
        np.testing.assert_array_equal(k[:, 3:6], mod.velocity(x))
    np.testing.assert_array_equal(mod.kinematics(x.reshape(3, 4, -1)).reshape(k.shape), k)


# ----------------------------------------------------------------------------------------------------------------
# divergence
@pytest.mark.parametrize("name", sorted(CASES))
def test_a_diverging_row_keeps_its_last_finite_state_and_others_are_unaffected(name):
    mod, p = CASES[name]
    c = random_case(name, seed=6)
    x, u = c["state"].copy(), c["inputs"]
    x[2, RATES[mod]] = (1e200, -1e200, 1e200)  # ω × Iω overflows within a step
    y, diverged = mod.integrate_rows(x, u, p, DT, 4)
    np.testing.assert_array_equal(diverged, np.arange(N_ROWS) == 2)
    assert np.all(np.isfinite(y))
    np.testing.assert_array_equal(y[2], mod.project(mod.project(mod.project(mod.project(x[2])))))
    healthy = np.arange(N_ROWS) != 2
    np.testing.assert_array_equal(y[healthy], mod.integrate_rows(x[healthy], u[healthy], p, DT, 4)[0])


def test_bad_integrator_arguments_raise():
    p = helicopter.PRESETS["report"]
    x, u = helicopter.hover_state(p), helicopter.hover_inputs(p)
    with pytest.raises(ValueError, match="dt"):
        helicopter.integrate_rows(x, u, p, 0.0, 1)
    with pytest.raises(ValueError, match="n_steps"):
        helicopter.integrate_rows(x, u, p, 1e-3, 0)
    with pytest.raises(ValueError, match="external"):
        helicopter.derivative(x, u, p, np.zeros(5))
    with pytest.raises(ValueError, match="19 entries"):
        hexacopter.integrate_rows(np.zeros(13), np.zeros(6), hexacopter.PRESETS["firefly"], 1e-3, 1)


# ----------------------------------------------------------------------------------------------------------------
# the env's compiled observation and errors against the numpy rotation helpers
@pytest.mark.parametrize("env_id", rwvtol_gym.ENV_IDS)
def test_observation_and_errors_equal_the_spatial_formulas(env_id):
    envs = gym.make_vec(env_id, num_envs=8, vectorization_mode="vector_entry_point")
    envs.reset(seed=1)
    obs, *_ = envs.step(np.random.default_rng(0).uniform(-0.5, 0.5, envs.action_space.shape))
    sim = envs.unwrapped.sim
    v, x = sim.vehicle, sim.state
    ref = sim.reference(sim.t)
    R = v.rotation(x)
    blocks = {
        "position_error": v.position(x) - ref.position,
        "velocity_error": v.velocity(x) - ref.velocity,
        "rotation": R.reshape(-1, 9),
        "attitude_error": spatial.attitude_error(R, ref.rotation),
        "body_rates": v.body_rates(x),
        "ref_position": ref.position,
        "ref_rotation": ref.rotation.reshape(-1, 9),
    }
    for name, value in blocks.items():
        expected = np.clip(
            value, -sim.obs_high[sim.observation_layout[name]], sim.obs_high[sim.observation_layout[name]]
        )
        np.testing.assert_allclose(obs[:, sim.observation_layout[name]], expected, rtol=1e-6, atol=1e-7, err_msg=name)
    err = sim.errors(ref)
    np.testing.assert_allclose(err["attitude_error"], spatial.geodesic_angle(R, ref.rotation), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(err["position_error"], np.linalg.norm(v.position(x) - ref.position, axis=-1),
                               rtol=1e-14)  # fmt: skip
    np.testing.assert_allclose(err["rate_error"], np.linalg.norm(v.body_rates(x) - ref.body_rates, axis=-1),
                               rtol=1e-14)  # fmt: skip
    envs.close()
