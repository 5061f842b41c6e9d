"""Integrators: orders of accuracy on a known solution, input validation."""

import numpy as np
import pytest

from rwvtol_gym.integrators import integrate


def oscillator(x, u, params):
    # ẍ = −ω² x + u, exact solution known.
    w = params
    return np.stack([x[..., 1], -(w**2) * x[..., 0] + u[..., 0]], axis=-1)


def exact(t, w=2.0):
    return np.array([np.cos(w * t), -w * np.sin(w * t)])


@pytest.mark.parametrize(("method", "order"), [("rk4", 4.0), ("euler", 1.0)])
def test_convergence_order(method, order):
    x0, u, t_end = np.array([1.0, 0.0]), np.zeros(1), 2.0
    errors = []
    for n in (200, 400):
        x = integrate(oscillator, x0, u, 2.0, t_end / n, n, method=method)
        errors.append(np.linalg.norm(x - exact(t_end)))
    assert np.log2(errors[0] / errors[1]) == pytest.approx(order, abs=0.15)


def test_batch_and_projection():
    x0 = np.array([[1.0, 0.0], [0.5, 0.1]])
    calls = []

    def project(x):
        calls.append(x.shape)
        return x

    xb = integrate(oscillator, x0, np.zeros((2, 1)), 2.0, 1e-3, 5, project=project)
    for i in range(2):
        np.testing.assert_allclose(xb[i], integrate(oscillator, x0[i], np.zeros(1), 2.0, 1e-3, 5), atol=1e-15)
    assert calls == [(2, 2)] * 5


@pytest.mark.parametrize(
    ("kwargs", "name"), [({"dt": 0.0}, "dt"), ({"n_steps": 0}, "n_steps"), ({"method": "x"}, "method")]
)
def test_bad_arguments_raise(kwargs, name):
    args = {"dt": 1e-3, "n_steps": 1, "method": "rk4"} | kwargs
    with pytest.raises(ValueError, match=name):
        integrate(oscillator, np.zeros(2), np.zeros(1), 2.0, **args)


def test_threaded_batches_from_1024_rows_by_default_and_the_variable_overrides():
    from rwvtol_gym.integrators import DEFAULT_PARALLEL_MIN_ROWS, parallel_min_rows

    assert DEFAULT_PARALLEL_MIN_ROWS == 1024
    assert parallel_min_rows(None, threads=2) == 1024
    assert parallel_min_rows("", threads=8) == 1024
    assert parallel_min_rows(None, threads=1) is None  # one thread: nothing to split across
    assert parallel_min_rows("4096", threads=2) == 4096
    for never in ("never", "None", " 0 "):
        assert parallel_min_rows(never, threads=2) is None
    for bad in ("-3", "many", "1.5"):
        with pytest.raises(ValueError, match="RWVTOL_PARALLEL_MIN_ROWS"):
            parallel_min_rows(bad, threads=2)
