"""Fixed-step integrators over batch-first state arrays.

A vehicle is integrated as ``x_{k+1} = project(step(f, x_k, u_k, h))`` with the inputs held constant over the
step (zero-order hold) and the attitude re-orthonormalised after the step (report §3.2.2, §3.3.3).

:func:`integrate` does this with any batch-first ``derivative``. The envs' hot path uses the compiled twin,
:func:`integrate_compiled`: the same RK4 arithmetic over rows in one numba call, on the vehicles' compiled
per-row kernels (each vehicle module's ``integrate_rows``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numba import njit

Derivative = Callable[[np.ndarray, np.ndarray, Any], np.ndarray]
Projection = Callable[[np.ndarray], np.ndarray]


def rk4_step(f: Derivative, state: np.ndarray, inputs: np.ndarray, params: Any, dt: float) -> np.ndarray:
    """One classical fourth-order Runge-Kutta step of ``ẋ = f(x, u, params)`` with ``u`` held.

    Args:
        f: Pure derivative ``f(state, inputs, params) -> state_dot``, batch-first.
        state: States, shape ``(..., n)``.
        inputs: Inputs, shape ``(..., m)``, constant over the step.
        params: Vehicle parameters passed through to ``f``.
        dt: Step (s).

    Returns:
        States after ``dt``, shape ``(..., n)``; not projected.
    """
    k1 = f(state, inputs, params)
    k2 = f(state + 0.5 * dt * k1, inputs, params)
    k3 = f(state + 0.5 * dt * k2, inputs, params)
    k4 = f(state + dt * k3, inputs, params)
    return state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def euler_step(f: Derivative, state: np.ndarray, inputs: np.ndarray, params: Any, dt: float) -> np.ndarray:
    """One explicit Euler step of ``ẋ = f(x, u, params)``; first order, kept for comparison with RK4."""
    return state + dt * f(state, inputs, params)


STEPPERS = {"rk4": rk4_step, "euler": euler_step}


def integrate(
    f: Derivative,
    state: np.ndarray,
    inputs: np.ndarray,
    params: Any,
    dt: float,
    n_steps: int = 1,
    project: Projection | None = None,
    method: str = "rk4",
) -> np.ndarray:
    """Advance ``n_steps`` fixed steps of ``dt`` with the inputs held, projecting after each step.

    Args:
        f: Pure derivative, batch-first.
        state: States, shape ``(..., n)``.
        inputs: Inputs, shape ``(..., m)``.
        params: Vehicle parameters.
        dt: Step (s), positive.
        n_steps: Number of steps, at least 1.
        project: Attitude projection applied after every step (``None``: no projection).
        method: ``"rk4"`` or ``"euler"``.

    Returns:
        The state after ``n_steps * dt``.

    Raises:
        ValueError: For a non-positive ``dt``, ``n_steps < 1`` or an unknown ``method``.
    """
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt}")
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps}")
    if method not in STEPPERS:
        raise ValueError(f"method must be one of {sorted(STEPPERS)}, got {method!r}")
    step = STEPPERS[method]
    x = np.asarray(state, dtype=float)
    for _ in range(n_steps):
        x = step(f, x, inputs, params, dt)
        if project is not None:
            x = project(x)
    return x


# ----------------------------------------------------------------------------------------------------------------
# Compiled fixed-step RK4 over rows (the env hot path)
#
# A vehicle module provides two compiled (numba) functions over ONE vehicle, its equations:
#
#     derivative_row(x, u, e, has_e, p, out)   # writes ẋ of state row x, input row u, external wrench e
#     project_row(x)                           # re-orthonormalises the attitude of x in place
#
# where ``p`` is the vehicle's packed float64 parameter vector and ``e`` (6,) holds a WORLD force and a BODY
# torque, read only when ``has_e``. The loops below take them as first-class function arguments, so they are
# written once for every vehicle. They take the parameters as ROWS, ``(N, P)`` or one row ``(1, P)`` broadcast
# to every state row: a batch of vehicles with their own parameters (per-episode randomisation) integrates in
# the same one call as a batch of identical ones. A function argument cannot be cached (its value is a pointer
# to a Python object), so the loops are inlined (``inline="always"``) into each vehicle's own cached wrappers,
# which name the kernels as globals; a ``prange`` loop must live in such a wrapper too.
#
# numba caches by source file (keyed on that file's contents): after editing this file (or
# rwvtol_gym/vehicles/_compiled.py), delete the vehicle modules' ``__pycache__/*.nbi`` (and those of
# rwvtol_gym/envs/core.py, whose fused step embeds the vehicle kernels), or their cached wrappers keep the old code.
# tests/test_compiled.py compares the compiled path with the same source run interpreted (NUMBA_DISABLE_JIT),
# which catches a stale cache.

#: Decorator of the per-row kernels (the equations): compiled and cached, with NumPy's float error model
#: (x/0 gives inf or NaN, not an exception), and without numba's reference counting (the ``_nrt`` option): a
#: kernel neither allocates nor keeps an array, and the atomic reference-count updates of its array arguments
#: would cost more than its arithmetic (measured 1–2 µs of a 3–4 µs ten-step RK4 control step per row).
row_kernel = njit(cache=True, error_model="numpy", _nrt=False)
#: Decorator of the compiled functions that allocate (scratch, outputs): these keep reference counting (set
#: explicitly: a callee inherits the option of its first caller otherwise).
row_loop = njit(cache=True, error_model="numpy", _nrt=True)

#: Scratch rows per vehicle row of :func:`rk4_row`: k1..k4 and the stage state.
RK4_WORK_ROWS = 5

#: Default of :data:`PARALLEL_MIN_ROWS` where numba has two or more threads. Measured on this project's 2-core
#: machine with nothing else running (``benchmarks/step_rate.py --quick --sizes 1024 4096``, with and without
#: ``--threads-from 1024``, 2026-12-20): two threads ran N = 1024 at 1.61x / 1.56x / 1.32x the serial rate
#: (helicopter / hexacopter / TiltQuad) and N = 4096 at 1.53x / 1.20x / 0.97x. Beside other work on every core
#: (two PPO trainings) a parallel region waited ~8 ms for its descheduled second thread and N = 4096 ran at
#: 0.6-0.7x: set ``RWVTOL_PARALLEL_MIN_ROWS=never`` there. The project's trainings (8-32 envs) stay serial either way.
DEFAULT_PARALLEL_MIN_ROWS = 1024


def parallel_min_rows(setting: str | None, threads: int) -> int | None:
    """The batch size from which the compiled RK4 runs across threads, from ``RWVTOL_PARALLEL_MIN_ROWS``.

    Args:
        setting: The variable's value: a row count ≥ 1, ``never`` (or ``none``, ``0``) for serial always, or
            ``None`` / empty for the default.
        threads: numba's thread count (``numba.config.NUMBA_NUM_THREADS``).

    Returns:
        The smallest threaded batch, or ``None`` for never; the default is :data:`DEFAULT_PARALLEL_MIN_ROWS`
        with two or more threads, never with one.

    Raises:
        ValueError: For any other value, naming the variable.
    """
    if setting is None or not setting.strip():
        return DEFAULT_PARALLEL_MIN_ROWS if threads > 1 else None
    if setting.strip().lower() in ("never", "none", "0"):
        return None
    try:
        rows = int(setting)
    except ValueError:
        rows = -1
    if rows < 1:
        raise ValueError(f"RWVTOL_PARALLEL_MIN_ROWS must be a row count >= 1 or 'never', got {setting!r}")
    return rows


#: Smallest batch that :func:`integrate_compiled` and the envs' fused step run across numba's threads
#: (``prange``); ``None``: never. From the environment variable ``RWVTOL_PARALLEL_MIN_ROWS`` (read at import;
#: see :func:`parallel_min_rows`), else :data:`DEFAULT_PARALLEL_MIN_ROWS`. Rows equal the serial ones bit for
#: bit either way: each thread runs the same row kernel on its rows.
PARALLEL_MIN_ROWS: int | None = parallel_min_rows(
    os.environ.get("RWVTOL_PARALLEL_MIN_ROWS"), numba.config.NUMBA_NUM_THREADS
)


@njit(inline="always", error_model="numpy")
def map_rows(derivative_row, state, inputs, external, has_external, pvec, out):
    """``out[i] = derivative_row(state[i], inputs[i], external[i])`` over rows; a 1-row input broadcasts."""
    n_rows = out.shape[0]
    for i in range(n_rows):
        xi = state[i] if state.shape[0] > 1 else state[0]
        ui = inputs[i] if inputs.shape[0] > 1 else inputs[0]
        ei = external[i] if external.shape[0] > 1 else external[0]
        derivative_row(xi, ui, ei, has_external, pvec, out[i])


@njit(inline="always", error_model="numpy")
def rk4_row(derivative_row, project_row, x, u, e, has_external, pvec, dt, n_steps, work):
    """``n_steps`` RK4 steps of one row in place, each followed by ``project_row``; True if any step diverged.

    The arithmetic is :func:`rk4_step`'s, term by term. A step whose result is not finite is discarded: the
    row keeps its last finite state (then projected again, as the env always did) and the function reports
    divergence, so the caller can terminate the episode with a finite final observation.

    Args:
        work: Scratch, shape ``(RK4_WORK_ROWS, n)``.
    """
    n = x.shape[0]
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    half = 0.5 * dt
    sixth = dt / 6.0
    diverged = False
    for _ in range(n_steps):
        derivative_row(x, u, e, has_external, pvec, k1)
        for j in range(n):
            xs[j] = x[j] + half * k1[j]
        derivative_row(xs, u, e, has_external, pvec, k2)
        for j in range(n):
            xs[j] = x[j] + half * k2[j]
        derivative_row(xs, u, e, has_external, pvec, k3)
        for j in range(n):
            xs[j] = x[j] + dt * k3[j]
        derivative_row(xs, u, e, has_external, pvec, k4)
        finite = True
        for j in range(n):
            y = x[j] + sixth * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            xs[j] = y
            if not math.isfinite(y):
                finite = False
        if finite:
            for j in range(n):
                x[j] = xs[j]
        else:
            diverged = True
        project_row(x)
    return diverged


#: Scratch rows of :func:`control_row`: those of :func:`rk4_row`, then the input row and an (unread) wrench row.
CONTROL_WORK_ROWS = RK4_WORK_ROWS + 2


@njit(inline="always", error_model="numpy")
def control_row(derivative_row, project_row, inputs_row, kinematics_row, x, command, command_pvec, pvec, dt, n_steps,
                work, kin):  # fmt: skip
    """One control period of one row in place: inputs of the held command, ``n_steps`` RK4 steps, kinematics.

    The env's per-step kernel calls this once per row, so mapping the command, integrating and reading the
    kinematics back cost no calls from Python. ``inputs_row(command, command_pvec, out)`` is the vehicle's
    ``command_to_inputs`` and ``kinematics_row(x, out)`` its ``kinematics`` for one row.

    Args:
        command_pvec: The parameter vector that maps the command to inputs: the NOMINAL one (the flight
            software's model), also when the row's physics runs on randomised parameters.
        pvec: The row's parameter vector, which the RK4 sub-steps integrate.
        work: Scratch, shape ``(CONTROL_WORK_ROWS, w)`` with ``w`` at least the state and input sizes.
        kin: The row's kinematics ``(18,)``, written after the step.

    Returns:
        Whether a step diverged (see :func:`rk4_row`).
    """
    u = work[RK4_WORK_ROWS]
    inputs_row(command, command_pvec, u)
    diverged = rk4_row(derivative_row, project_row, x, u, work[RK4_WORK_ROWS + 1], False, pvec, dt, n_steps, work)
    kinematics_row(x, kin)
    return diverged


@njit(inline="always", error_model="numpy")
def rk4_rows(derivative_row, project_row, state, inputs, external, has_external, pvecs, dt, n_steps, diverged):
    """:func:`rk4_row` over every row of ``state`` (in place), serially; ``diverged[i]`` set per row.

    ``pvecs`` is ``(N, P)`` (row ``i`` integrates with ``pvecs[i]``) or ``(1, P)`` (one vector for every row).
    """
    n_rows, n = state.shape
    work = np.empty((RK4_WORK_ROWS, n))
    for i in range(n_rows):
        ui = inputs[i] if inputs.shape[0] > 1 else inputs[0]
        ei = external[i] if external.shape[0] > 1 else external[0]
        pi = pvecs[i] if pvecs.shape[0] > 1 else pvecs[0]
        diverged[i] = rk4_row(derivative_row, project_row, state[i], ui, ei, has_external, pi, dt, n_steps, work)


# ----- Python side: batch-first arrays <-> the rows the compiled functions take -----
_NO_EXTERNAL = np.zeros((1, 6))


def params_rows(params: Any, params_vector: Callable[[Any], np.ndarray], size: int) -> np.ndarray:
    """The parameter rows the compiled loops take: ``(1, P)`` of one ``Params``, or per-row vectors as given.

    Args:
        params: The vehicle's ``Params`` (for every row), or per-row parameter vectors ``(N, P)``: rows of
            ``params_vector``, e.g. of each episode's randomised ``Params``.
        params_vector: The vehicle's packing function.
        size: P, the length of the vehicle's parameter vector.

    Raises:
        ValueError: For an array that is not real, finite and of shape ``(N, size)``.
    """
    if not isinstance(params, np.ndarray):
        return params_vector(params)[None]
    if params.ndim != 2 or params.shape[1] != size or params.dtype.kind not in "iuf" or not np.all(np.isfinite(params)):
        raise ValueError(
            f"per-row params must be a finite real array of shape (N, {size}) (rows of params_vector), "
            f"got {params.dtype} of shape {params.shape}"
        )
    return np.ascontiguousarray(params, dtype=np.float64)


def as_rows(array: Any, size: int, batch: tuple[int, ...], name: str) -> np.ndarray:
    """``array`` (``(..., size)``, broadcastable to ``batch``) as C-contiguous float64 rows for the kernels.

    An array of the full batch becomes ``(N, size)``; a single row stays ``(1, size)`` (the compiled loops
    broadcast it without a copy); anything else is broadcast and copied.
    """
    a = np.asarray(array, dtype=np.float64)
    if a.shape[-1:] != (size,):
        raise ValueError(f"{name} must have {size} entries in its last axis, got shape {a.shape}")
    if a.ndim == 1:
        a = a[None]
    elif a.shape[:-1] == batch:
        a = a.reshape(-1, size)
    else:
        a = np.broadcast_to(a, batch + (size,)).reshape(-1, size)
    return a if a.flags.c_contiguous else np.ascontiguousarray(a)


def _batch_of(*arrays: Any) -> tuple[int, ...]:
    return np.broadcast_shapes(*(np.shape(a)[:-1] for a in arrays if a is not None))


def evaluate_compiled(
    derivative_rows: Callable[..., None],
    state: np.ndarray,
    inputs: np.ndarray,
    external: np.ndarray | None,
    pvec: np.ndarray,
    state_size: int,
    input_size: int,
) -> np.ndarray:
    """Batch-first ``derivative(state, inputs, params, external)`` through a vehicle's compiled row loop.

    Args:
        derivative_rows: The vehicle's cached ``(x, u, e, has_e, p, out)`` loop (a wrapper of :func:`map_rows`).
        state: States ``(..., state_size)``.
        inputs: Inputs ``(..., input_size)``.
        external: External wrench ``(..., 6)`` (world force N, body torque N·m) or ``None`` (none).
        pvec: The vehicle's parameter vector.
        state_size: Length of a state row.
        input_size: Length of an input row.

    Returns:
        ``ẋ`` with the broadcast batch shape, ``(..., state_size)``.
    """
    batch = _batch_of(state, inputs, external)
    x = as_rows(state, state_size, batch, "state")
    u = as_rows(inputs, input_size, batch, "inputs")
    e = _NO_EXTERNAL if external is None else as_rows(external, 6, batch, "external")
    out = np.empty((math.prod(batch), state_size))
    derivative_rows(x, u, e, external is not None, pvec, out)
    return out.reshape(batch + (state_size,))


def integrate_compiled(
    integrate_serial: Callable[..., None],
    integrate_parallel: Callable[..., None] | None,
    state: np.ndarray,
    inputs: np.ndarray,
    pvecs: np.ndarray,
    dt: float,
    n_steps: int,
    external: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance a batch ``n_steps`` RK4 steps of ``dt`` with inputs and external wrench held (compiled).

    Equal to ``integrate(derivative, state, inputs, params, dt, n_steps, project)`` row by row, except that a
    row whose step is not finite keeps its last finite state and is flagged (see :func:`rk4_row`).

    Args:
        integrate_serial: The vehicle's cached serial loop (a wrapper of :func:`rk4_rows`).
        integrate_parallel: Its ``prange`` twin, used from :data:`PARALLEL_MIN_ROWS` rows (``None``: never);
            its rows equal the serial loop's bit for bit.
        state: States ``(N, n)`` or ``(n,)``; not modified.
        inputs: Inputs ``(N, m)`` or ``(m,)``.
        pvecs: The vehicle's parameter vector ``(P,)`` or ``(1, P)`` for every row, or one per row ``(N, P)``
            (see :func:`params_rows`); row ``i`` equals its own one-row call bit for bit either way.
        dt: Step (s), positive.
        n_steps: Number of steps, at least 1.
        external: External wrench ``(N, 6)`` or ``(6,)`` (world force N, body torque N·m), or ``None``.

    Returns:
        ``(state, diverged)``: the new states (same shape as ``state``) and a bool per row.

    Raises:
        ValueError: For a non-positive ``dt``, ``n_steps < 1`` or parameter rows that are neither 1 nor N.
    """
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt}")
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps}")
    s = np.asarray(state, dtype=np.float64)
    x = s.reshape(-1, s.shape[-1]).copy()  # C-contiguous; integrated in place
    batch = (x.shape[0],)
    u = np.asarray(inputs, dtype=np.float64)
    if u.shape[:-1] != batch or not u.flags.c_contiguous:
        u = as_rows(u, u.shape[-1], batch, "inputs")
    e = _NO_EXTERNAL if external is None else as_rows(external, 6, batch, "external")
    p = np.asarray(pvecs, dtype=np.float64)
    if p.ndim == 1:
        p = p[None]
    if p.ndim != 2 or p.shape[0] not in (1, x.shape[0]):
        raise ValueError(f"pvecs must be (P,), (1, P) or ({x.shape[0]}, P) for {x.shape[0]} state rows, got {p.shape}")
    if not p.flags.c_contiguous:
        p = np.ascontiguousarray(p)
    diverged = np.zeros(x.shape[0], dtype=np.bool_)
    threads = PARALLEL_MIN_ROWS is not None and integrate_parallel is not None and x.shape[0] >= PARALLEL_MIN_ROWS
    run = integrate_parallel if threads else integrate_serial
    run(x, u, e, external is not None, p, float(dt), int(n_steps), diverged)
    return x.reshape(s.shape), diverged.reshape(s.shape[:-1])
