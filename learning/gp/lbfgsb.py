"""L-BFGS-B with bounds, driving scipy's own routine without ``scipy.optimize.minimize``'s wrappers.

The SEM refits its nominal GP's hyperparameters 38 times per fit (15 iterations each, about
18 evaluations of the marginal likelihood at n = 100); ``minimize(method="L-BFGS-B")`` wraps
the objective in a ``ScalarFunction`` (memoisation, copies, scalar checks) and builds an
inverse-Hessian operator for its result, about a quarter of the refits' time on this machine
(issue 18, benchmarks/bench_classify_rig.py).  ``minimize_lbfgsb`` runs the same reverse-
communication loop as scipy's ``_minimize_lbfgsb`` (scipy 1.15-1.17: ``_lbfgsb.setulb`` with
its default memory m = 10, ftol = 2.22e-9, gtol = 1e-5, maxls = 20) and calls the objective at
exactly the points scipy would, so the iterates are the same bit for bit
(tests/learning/test_lbfgsb.py compares them with ``minimize``).  Without the private routine
(another scipy) it falls back to ``minimize`` itself.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

try:  # scipy's compiled L-BFGS-B (Byrd, Lu, Nocedal & Zhu 1995); private, hence the fallback
    from scipy.optimize import _lbfgsb
    _SETULB = getattr(_lbfgsb, "setulb", None)
except ImportError:  # pragma: no cover
    _SETULB = None

__all__ = ["LbfgsbResult", "minimize_lbfgsb"]

_M, _FTOL, _GTOL, _MAXLS = 10, 2.2204460492503131e-09, 1e-5, 20


@dataclass(frozen=True)
class LbfgsbResult:
    """``x`` the minimiser found, ``fun`` its value, ``nfev`` evaluations, ``success`` (converged
    before ``maxiter``), as the fields of the same name of ``scipy.optimize.OptimizeResult``."""
    x: np.ndarray
    fun: float
    nfev: int
    success: bool


def _fallback(fun_and_grad, x0, bounds, maxiter: int) -> LbfgsbResult:
    res = minimize(fun_and_grad, x0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": int(maxiter)})
    return LbfgsbResult(np.asarray(res.x), float(res.fun), int(res.nfev), bool(res.success))


def minimize_lbfgsb(fun_and_grad, x0, bounds, maxiter: int) -> LbfgsbResult:
    """Minimise ``fun_and_grad(x) -> (f, g)`` from ``x0`` (clipped to ``bounds``, an (n, 2)
    array of finite (low, high)) by L-BFGS-B for at most ``maxiter`` iterations, as
    ``minimize(fun_and_grad, x0, jac=True, method="L-BFGS-B", bounds=bounds,
    options={"maxiter": maxiter})`` does."""
    b = np.asarray(bounds, dtype=np.float64)
    if _SETULB is None or not np.all(np.isfinite(b)):
        return _fallback(fun_and_grad, x0, bounds, maxiter)
    n = b.shape[0]
    x = np.array(np.clip(np.asarray(x0, np.float64).ravel(), b[:, 0], b[:, 1]), dtype=np.float64)
    low, high = np.array(b[:, 0]), np.array(b[:, 1])
    nbd = np.full(n, 2, np.int32)  # 2: both bounds
    f, g = np.array(0.0, dtype=np.float64), np.zeros(n, np.float64)
    wa = np.zeros(2 * _M * n + 5 * n + 11 * _M * _M + 8 * _M, np.float64)
    iwa = np.zeros(3 * n, np.int32)
    task, ln_task = np.zeros(2, np.int32), np.zeros(2, np.int32)
    lsave, isave, dsave = np.zeros(4, np.int32), np.zeros(44, np.int32), np.zeros(29, np.float64)
    factr = _FTOL / np.finfo(float).eps
    nfev = iters = 0
    last = None  # the point of the last evaluation: asked again, its values (as ScalarFunction memoises)
    while True:
        g = g.astype(np.float64)
        _SETULB(_M, x, low, high, nbd, f, g, factr, _GTOL, wa, iwa, task, lsave, isave, dsave, _MAXLS, ln_task)
        if task[0] == 3:  # evaluate f and g at x
            if last is None or not (x == last[0]).all():  # np.array_equal's test (same shapes), cheaper
                fx, gx = fun_and_grad(x.copy())
                last = (x.copy(), fx, np.atleast_1d(gx))
                nfev += 1
            f, g = last[1], last[2]
        elif task[0] == 1:  # a new iterate
            iters += 1
            if iters >= int(maxiter):
                task[0], task[1] = 5, 504
        else:
            break
    return LbfgsbResult(x, float(f), nfev, bool(task[0] == 4))
