"""A time-correlated disturbance in vector form: the switching Kalman filter of
``engine.ar_disturbance_loglik`` (the 1-DOF walk model) for an n-joint residual (docs/arm.md section 10).

While perturbed, the residual r_t = tau_t - f(x_t) (n,) is

    r_t = d_t + e_t,   d_t = a d_{t-1} + u_t,  u_t ~ sum_i w_i N(0, Q_i)   (within a push)
    d_t ~ N(0, S0)                                                        (entering a push)

with e_t ~ N(0, diag(v_t)) the GPs' predictive noise, and nominal r_t = e_t; the label
is the sticky two-state chain (stay ``pi``).  A push's weak edge after strong samples is
then the end of a smooth excursion (predicted near a d_{t-1}), not an outlier of a
white N(0, S0) to be weighed against the nominal noise alone.  The filter keeps one
Gaussian for d (GPB1, Bar-Shalom & Li 1993, Sec. 11.6): its predictive mixes "entered"
and each "continued" branch by their filtered weights and is collapsed to its first two
moments.  A joint at standstill (v_t infinite) is not observed at t: only the moving
joints' rows enter the update (the separation's standstill rule).

``direction="both"`` also runs the filter on the reversed residuals (a stationary AR(1)
reversed is the same AR(1)) and averages the two log-likelihoods per sample, so that a
push's weak leading edge, explained by what follows, counts as well as its trailing one.
"""
from __future__ import annotations

import numpy as np

__all__ = ["vector_ar_loglik"]

_LOG_2PI = np.log(2.0 * np.pi)


def _gauss(r, S):
    """log N(r; 0, S) and S^-1 r, by Cholesky (S small, positive definite)."""
    L = np.linalg.cholesky(S)
    z = np.linalg.solve(L, r)
    return -0.5 * (r.size * _LOG_2PI + 2.0 * np.log(np.diag(L)).sum() + z @ z), np.linalg.solve(L.T, z)


def _forward(R, V, S0, a, Qs, ws, pi):
    n_t, n = R.shape
    out = np.zeros(n_t)
    pn, m, P = 1.0, np.zeros(n), S0.copy()  # P(nominal | past); d's collapsed posterior
    log_ws = np.log(ws)
    for t in range(n_t):
        A = np.flatnonzero(np.isfinite(V[t]))
        wc, we = max((1.0 - pn) * pi, 1e-300), max(pn * (1.0 - pi), 1e-300)
        branches = [(np.log(we), np.zeros(n), S0)] + \
                   [(np.log(wc) + lw, a * m, a * a * P + Q) for lw, Q in zip(log_ws, Qs)]
        if A.size == 0:  # no joint observed: the prediction only, no evidence
            ls = np.array([b[0] for b in branches])
            means = [b[1] for b in branches]
            covs = [b[2] for b in branches]
            lp = ln = 0.0
        else:
            r, v = R[t, A], V[t, A]
            ls, means, covs = [], [], []
            for lw, mu, C in branches:  # Kalman update on the moving joints' rows
                ll, alpha = _gauss(r - mu[A], C[np.ix_(A, A)] + np.diag(v))
                K = C[:, A]
                ls.append(lw + ll)
                means.append(mu + K @ alpha)
                covs.append(C - K @ np.linalg.solve(C[np.ix_(A, A)] + np.diag(v), K.T))
            ls = np.array(ls)
            top = ls.max()
            lp = top + np.log(np.exp(ls - top).sum()) - np.log(wc + we)  # log p(r_t | perturbed, past)
            ln = -0.5 * (A.size * _LOG_2PI + np.log(v).sum() + (r * r / v).sum())
        out[t] = lp
        p = np.exp(ls - ls.max())
        p /= p.sum()
        m = sum(pi_ * mi for pi_, mi in zip(p, means))
        P = sum(pi_ * (Ci + np.outer(mi - m, mi - m)) for pi_, mi, Ci in zip(p, means, covs))
        prior_n = pn * pi + (1.0 - pn) * (1.0 - pi)
        top = max(ln, lp)
        an, ap = prior_n * np.exp(ln - top), (1.0 - prior_n) * np.exp(lp - top)
        pn = an / (an + ap)
    return out


def vector_ar_loglik(R, V, S0, a: float, Q, pi: float, weights=None, direction: str = "forward") -> np.ndarray:
    """log p(r_t | perturbed at t, the rest) per sample (N,) (module doc): residuals R and
    noise variances V (N, n), N m and N m^2 (inf where a joint is at standstill); S0 (n, n)
    the entering disturbance's covariance; ``a`` the AR coefficient per sample; Q one
    (n, n) step covariance or a list with ``weights``; ``pi`` the chain's stay
    probability; ``direction`` "forward" (the past only) or "both" (module doc)."""
    R, V, S0 = np.asarray(R, float), np.asarray(V, float), np.asarray(S0, float)
    Qs = [np.asarray(q, float) for q in (Q if isinstance(Q, (list, tuple)) else [Q])]
    ws = np.full(len(Qs), 1.0 / len(Qs)) if weights is None else np.asarray(weights, float)
    if R.shape != V.shape or R.ndim != 2 or S0.shape != (R.shape[1],) * 2 or len(ws) != len(Qs):
        raise ValueError(f"R and V must be (N, n), S0 and each Q (n, n) with one weight per Q; got R {R.shape}, "
                         f"V {V.shape}, S0 {S0.shape}, {len(Qs)} Q and {len(ws)} weights")
    if direction not in ("forward", "both"):
        raise ValueError(f"direction must be 'forward' or 'both', got {direction!r}")
    fwd = _forward(R, V, S0, float(a), Qs, ws, float(pi))
    if direction == "forward":
        return fwd
    return 0.5 * (fwd + _forward(R[::-1], V[::-1], S0, float(a), Qs, ws, float(pi))[::-1])
