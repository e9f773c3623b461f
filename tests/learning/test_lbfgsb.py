"""``learning.gp.lbfgsb.minimize_lbfgsb`` against scipy's ``minimize(method="L-BFGS-B")`` (the peer it
replaces in the GP's fit): the same iterates bit for bit, the same evaluation count and verdict."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize, rosen, rosen_der

from learning.gp import lbfgsb
from learning.gp.regressor import GaussianProcess
from learning.gp.kernels import pairwise_sq_diffs


def _marginal(seed):
    """The GP's negative log marginal likelihood and its bounds on a random 4-input problem."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(30, 90))
    X = rng.standard_normal((n, 4))
    y = np.sin(X[:, 0] * rng.uniform(0.5, 3)) + 0.2 * rng.standard_normal(n)
    Xs, ys = (X - X.mean(0)) / X.std(0), (y - y.mean()) / y.std()
    gp = GaussianProcess(feature_names=["theta", "theta_dot", "theta_ddot", "sgn_theta_dot"])
    bounds = gp._resolve_bounds(gp._resolve_feature_names(4))
    d2 = pairwise_sq_diffs(Xs)

    def neg(p):
        v, g = gp._objective(p, Xs, ys, "marginal", True, d2)
        return -v, -g
    x0 = rng.uniform(bounds[:, 0], bounds[:, 1]) if seed % 2 else np.log([1, 1, 1, 1, 1, 0.1])
    return neg, x0, bounds


def _same(a, b):
    return np.array_equal(a.x, b.x) and a.fun == b.fun and a.nfev == b.nfev and a.success == b.success


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("maxiter", [3, 15, 200])
def test_the_gp_objective_takes_scipys_path(seed, maxiter):
    neg, x0, bounds = _marginal(seed)
    ref = minimize(neg, x0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": maxiter})
    assert _same(ref, lbfgsb.minimize_lbfgsb(neg, x0, bounds, maxiter))


def test_bounded_rosenbrock_converges_as_scipy_does():
    """A start outside the box (clipped), an active bound at the solution, convergence before maxiter."""
    f = lambda x: (rosen(x), rosen_der(x))  # noqa: E731
    bounds = np.array([[-2.0, 0.8], [-1.0, 3.0], [-3.0, 3.0]])
    x0 = np.array([-4.0, 2.0, 0.5])
    ref = minimize(f, x0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": 500})
    got = lbfgsb.minimize_lbfgsb(f, x0, bounds, 500)
    assert _same(ref, got) and got.success and got.x[0] == pytest.approx(0.8)


def test_without_the_private_routine_it_is_scipys_minimize(monkeypatch):
    neg, x0, bounds = _marginal(3)
    ref = minimize(neg, x0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": 15})
    monkeypatch.setattr(lbfgsb, "_SETULB", None)
    assert _same(ref, lbfgsb.minimize_lbfgsb(neg, x0, bounds, 15))


# Survivors of tools/mutants.py on learning/gp/lbfgsb.py (issue 22, seed-1 sample): each test names
# the mutants it kills; the oracle is scipy's own driver, ``minimize(method="L-BFGS-B")``.

def _setulb_spy(monkeypatch):
    """Record the argument shapes, dtypes and scalar values of every call of scipy's setulb, by
    scipy's ``minimize`` and by ``minimize_lbfgsb`` alike (both call the same routine)."""
    from scipy.optimize import _lbfgsb
    real, calls = _lbfgsb.setulb, []

    def spy(*args):
        calls.append(tuple((np.shape(a), np.asarray(a).dtype.kind, np.asarray(a).itemsize,
                            a if np.ndim(a) == 0 and not isinstance(a, np.ndarray) else None) for a in args))
        return real(*args)
    monkeypatch.setattr(_lbfgsb, "setulb", spy)
    monkeypatch.setattr(lbfgsb, "_SETULB", spy)
    return calls


def test_scipys_routine_is_called_with_scipys_arguments(monkeypatch):
    """Kills the work arrays ``lsave`` (4) and ``isave`` (44) made shorter (the routine writes
    past them unnoticed) and the memory m, tolerances or ``maxls`` changed: every call of setulb
    gets arrays of the shapes and dtypes, and scalars of the values, that scipy's own driver passes."""
    calls = _setulb_spy(monkeypatch)
    neg, x0, bounds = _marginal(2)
    minimize(neg, x0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": 15})
    ref = list(calls)
    calls.clear()
    lbfgsb.minimize_lbfgsb(neg, x0, bounds, 15)
    assert len(ref) > 10 and calls == ref


def test_a_line_search_that_never_decreases_stops_after_scipys_maxls():
    """Kills ``maxls`` 20 -> 19: f(x) = x with a gradient that claims descent along +x, so every
    trial step of the first line search fails; scipy gives up after maxls = 20 trials (21
    evaluations with the start), and so must the driver."""
    f = lambda x: (float(x[0]), np.array([-1.0]))  # noqa: E731
    ref = minimize(f, np.zeros(1), jac=True, method="L-BFGS-B", bounds=[[-10.0, 10.0]], options={"maxiter": 15})
    got = lbfgsb.minimize_lbfgsb(f, np.zeros(1), np.array([[-10.0, 10.0]]), 15)
    assert ref.nfev == 21 and not ref.success and _same(ref, got)


def test_a_point_asked_twice_is_evaluated_once_as_scipy_does():
    """Kills the memo's comparison made against the stored value instead of the stored point
    (every request evaluated again): on sum |x - 1/4| from (-0.19, -0.88) in [-1, 2]^2 the
    routine asks for one point twice in a row; scipy's ScalarFunction evaluates it once, and the
    driver must call the objective exactly as often as ``minimize`` does."""
    n_calls = []

    def f(x):
        n_calls.append(1)
        return float(np.sum(np.abs(x - 0.25))), np.sign(x - 0.25)
    b, x0 = np.array([[-1.0, 2.0], [-1.0, 2.0]]), np.array([-0.19, -0.88])
    ref = minimize(f, x0, jac=True, method="L-BFGS-B", bounds=b, options={"maxiter": 50})
    scipy_calls = len(n_calls)
    n_calls.clear()
    got = lbfgsb.minimize_lbfgsb(f, x0, b, 50)
    assert _same(ref, got) and len(n_calls) == scipy_calls == got.nfev


@pytest.mark.parametrize("bounds", [[[-np.inf, np.inf], [-2.0, 2.0]], [(None, None), (-2.0, 2.0)]])
def test_an_unbounded_coordinate_is_scipys_minimize(bounds):
    """Kills the fallback's test ``not all finite`` inverted: a bound of inf or None is
    scipy's business (the private routine is called with both bounds active), so the answer
    is ``minimize``'s: x, f, evaluations, success."""
    f = lambda x: (float(np.sum((x - 0.3) ** 2)), 2.0 * (x - 0.3))  # noqa: E731
    x0 = np.full(2, 5.0)
    ref = minimize(f, x0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": 15})
    assert _same(ref, lbfgsb.minimize_lbfgsb(f, x0, bounds, 15))


def test_without_the_private_module_it_still_imports_and_is_scipys_minimize(monkeypatch):
    """Kills the ``except ImportError`` of the private import replaced: with
    scipy.optimize._lbfgsb absent (another scipy), the module imports and falls back."""
    import importlib.util
    import sys
    import scipy.optimize
    monkeypatch.delattr(scipy.optimize, "_lbfgsb", raising=False)
    monkeypatch.setitem(sys.modules, "scipy.optimize._lbfgsb", None)
    spec = importlib.util.spec_from_file_location("lbfgsb_without_private", lbfgsb.__file__)
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, mod)  # dataclasses look their module up
    spec.loader.exec_module(mod)
    assert mod._SETULB is None
    neg, x0, bounds = _marginal(5)
    monkeypatch.undo()
    ref = minimize(neg, x0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": 15})
    assert _same(ref, mod.minimize_lbfgsb(neg, x0, bounds, 15))
