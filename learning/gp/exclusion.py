"""Predictions of a fitted GP from its training set without some training samples, from
one factorisation (the block inverse; with one sample left out at its own input this is
R&W eq. 5.12): what the leave-window-out emissions of the separation use."""
from __future__ import annotations

import numpy as np

from .kernels import se_ard

__all__ = ["predict_excluding"]


def predict_excluding(gp, X, exclude, include_noise: bool = True):
    """``GaussianProcess.predict_excluding`` of the fitted ``gp``: mean (N m) and variance
    (N m^2) at each row of ``X`` without the training indices in the matching row of
    ``exclude`` (int (q, w), padded with -1)."""

    Zs = gp._scale_x(X)
    ex = np.asarray(exclude, dtype=np.int64)
    if ex.ndim != 2 or ex.shape[0] != Zs.shape[0]:
        raise ValueError(
            f"exclude must have shape (n_queries={Zs.shape[0]}, w), got {ex.shape}"
        )
    n = gp.alpha_.shape[0]
    if np.any(ex >= n) or np.any(ex < -1):
        raise ValueError(f"exclude indices must lie in [0, {n}) or be -1 (padding)")
    P = gp.precision_matrix()
    Ks = se_ard(gp._Xs, Zs, gp.lengthscale_, gp.sigma_y_)  # (n, q)
    U = P @ Ks
    mean = Ks.T @ gp.alpha_
    var = gp.sigma_y_ ** 2 - np.sum(Ks * U, axis=0)
    w = ex.shape[1]
    if w > 0:
        valid = ex >= 0
        idx = np.where(valid, ex, 0)
        qi = np.arange(Zs.shape[0])[:, None]
        M = P[idx[:, :, None], idx[:, None, :]]
        vv = valid[:, :, None] & valid[:, None, :]
        eye = np.broadcast_to(np.eye(w, dtype=bool), M.shape)
        M = np.where(vv, M, eye.astype(float))
        a_S = np.where(valid, gp.alpha_[idx], 0.0)
        u_S = np.where(valid, U[idx, qi], 0.0)
        rhs = np.stack([a_S, u_S], axis=2)
        sol = np.linalg.solve(M, rhs)  # batched P_SS^-1 [alpha_S, u_S]
        mean = mean - np.sum(u_S * sol[:, :, 0], axis=1)
        var = var + np.sum(u_S * sol[:, :, 1], axis=1)
    var = np.maximum(var, 0.0)
    if include_noise:
        var = var + gp.sigma_n_ ** 2
    return gp.y_mean_ + gp.y_scale_ * mean, var * gp.y_scale_ ** 2
