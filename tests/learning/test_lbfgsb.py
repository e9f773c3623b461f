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
