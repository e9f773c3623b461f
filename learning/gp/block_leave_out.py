"""Leave-window-out predictions of an exact GP at its own training inputs, in closed form.

``GaussianProcess.predict_excluding`` predicts every query x from the training set without
the samples S of its window: with P = K^-1 and u = P k(X_train, x),

    mean = k^T alpha - u_S^T P_SS^-1 alpha_S,   var = sigma_y^2 - k^T u + u_S^T P_SS^-1 u_S,

which needs k and u = P k for every query: an (n, q) kernel block and an n x n x q product
per call, most of the SEM's leave-window-out time (issue 18, benchmarks/bench_classify_rig.py).
In ``leave_out.leave_window_out`` most queries *are* training samples (the nominal ones), and a
training sample j lies in its own window (j in S).  For such a query the block form of R&W
eq. 5.12 (leave-S-out cross-validation, R&W Sec. 5.4.2 with a block instead of one point)
needs no k at all: the noisy targets y_S given the rest have

    E[y_S | y_R] = y_S - P_SS^-1 alpha_S,   Cov[y_S | y_R] = P_SS^-1   (sigma_n^2 included),

so mean_j = y_j - c^T alpha_S and var_j = c_j with c = P_SS^-1 e_j, one w x w solve.  The
same numbers as the general formula up to rounding (tests/learning/test_block_leave_out.py);
the other queries (perturbed or standstill samples) keep the general formula.
"""
from __future__ import annotations

import numpy as np

from .kernels import se_ard

__all__ = ["leave_window_out_exact"]


def _window_blocks(P, ex):
    """The (q, w, w) blocks P_SS of the rows of ``ex`` (-1 padded: identity rows there) and the mask."""
    valid = ex >= 0
    idx = np.where(valid, ex, 0)
    M = np.take(P, idx[:, :, None] * P.shape[0] + idx[:, None, :])  # P[idx_a, idx_b] by flat index: faster
    vv = valid[:, :, None] & valid[:, None, :]
    return np.where(vv, M, np.eye(ex.shape[1])), valid, idx


def _at_training_samples(gp, P, ex_t, centre: int):
    """Standardised mean and variance (noise included) of training samples whose window rows
    are ``ex_t``; ``centre`` is the column of ``ex_t`` holding the sample itself."""
    M, valid, idx = _window_blocks(P, ex_t)
    e = np.zeros(ex_t.shape + (1,))
    e[:, centre, 0] = 1.0
    c = np.linalg.solve(M, e)[:, :, 0]  # column j of P_SS^-1
    a_S = np.where(valid, gp.alpha_[idx], 0.0)
    mean = gp._ys[ex_t[:, centre]] - np.sum(c * a_S, axis=1)
    return mean, np.maximum(c[:, centre], gp.sigma_n_ ** 2)


def _elsewhere(gp, P, Zs, ex_o):
    """The general block-inverse formula (``predict_excluding``) at queries ``Zs`` off the training set."""
    Ks = se_ard(gp._Xs, Zs, gp.lengthscale_, gp.sigma_y_)
    U = P @ Ks
    mean = Ks.T @ gp.alpha_
    var = gp.sigma_y_ ** 2 - np.sum(Ks * U, axis=0)
    if ex_o.shape[1] > 0:
        M, valid, idx = _window_blocks(P, ex_o)
        a_S = np.where(valid, gp.alpha_[idx], 0.0)
        u_S = np.where(valid, U[idx, np.arange(Zs.shape[0])[:, None]], 0.0)
        sol = np.linalg.solve(M, np.stack([a_S, u_S], axis=2))
        mean = mean - np.sum(u_S * sol[:, :, 0], axis=1)
        var = var + np.sum(u_S * sol[:, :, 1], axis=1)
    return mean, np.maximum(var, 0.0) + gp.sigma_n_ ** 2


def leave_window_out_exact(gp, X: np.ndarray, nominal: np.ndarray, ex: np.ndarray, query=None):
    """Mean (N m) and variance (N m^2, noise included) of every row of ``X`` from the exact
    ``gp`` fitted on ``X[nominal]`` (in order) without the training samples of the matching row
    of ``ex`` (``leave_out.window_exclusions``, whose middle column is the sample itself).
    ``query`` (bool (n,), None: all): rows off the training set and outside it are not
    predicted (mean NaN, variance inf), e.g. the standstill samples whose emission is 0."""
    nominal = np.asarray(nominal, dtype=bool)
    ex = np.asarray(ex, dtype=np.int64)
    if ex.ndim != 2 or ex.shape[0] != nominal.shape[0] or ex.shape[1] % 2 != 1:
        raise ValueError(f"ex must be (n={nominal.shape[0]}, 2 window + 1), got {ex.shape}")
    if int(nominal.sum()) != gp.alpha_.shape[0]:
        raise ValueError(f"gp has {gp.alpha_.shape[0]} training samples but nominal marks {int(nominal.sum())}; "
                         "fit it on X[nominal]")
    P = gp.precision_matrix()
    mean = np.empty(nominal.shape[0])
    var = np.empty(nominal.shape[0])
    mean[nominal], var[nominal] = _at_training_samples(gp, P, ex[nominal], ex.shape[1] // 2)
    other = ~nominal if query is None else ~nominal & np.asarray(query, dtype=bool)
    mean[~nominal & ~other], var[~nominal & ~other] = np.nan, np.inf
    if np.any(other):
        mean[other], var[other] = _elsewhere(gp, P, gp._scale_x(X[other]), ex[other])
    return gp.y_mean_ + gp.y_scale_ * mean, var * gp.y_scale_ ** 2
