"""The GP's hyperparameter objectives and their gradients, in standardised units (R&W
Ch. 5): the log marginal likelihood (eq. 5.8, gradient eq. 5.9) and the leave-one-out
predictive log likelihood (eq. 5.10-5.11, gradient eq. 5.13, the paper's Sec. IV-C
objective).  ``learning.gp.regressor.GaussianProcess`` optimises them."""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .hyperparameters import split_log_params
from .kernels import pairwise_sq_diffs, se_ard_gradients, se_ard_gram, se_ard_half_trace_gradient
from .linalg import cho_solve_lower, inverse_from_cholesky

__all__ = ["OBJECTIVES", "objective"]

OBJECTIVES = ("marginal", "loo")
_LOG_2PI = math.log(2.0 * math.pi)


def objective(log_params: np.ndarray, Xs: np.ndarray, ys: np.ndarray, name: str, eval_gradient: bool,
              diff2: np.ndarray | None, factor: Callable):
    """Objective ``name`` ("marginal" or "loo") at the log hyperparameters [log l_1..log l_d,
    log sigma_y, log sigma_n] on standardised data (Xs, ys) [and its gradient w.r.t. them];
    ``diff2`` the pairwise squared differences of Xs (None: computed), ``factor(K) -> (L,
    jitter)`` the regressor's Cholesky with its jitter policy."""
    d = Xs.shape[1]
    log_l, log_sy, log_sn = split_log_params(log_params)
    ls = np.exp(log_l)
    sf = math.exp(log_sy)
    sn = math.exp(log_sn)
    n = Xs.shape[0]
    if diff2 is None:
        diff2 = pairwise_sq_diffs(Xs)
    Kf = se_ard_gram(diff2, ls, sf)
    K = Kf.copy()
    K.flat[:: n + 1] += sn * sn
    L, _ = factor(K)
    alpha = cho_solve_lower(L, ys)
    if name == "marginal":
        # R&W eq. 5.8 (Algorithm 2.1): -1/2 y^T K^-1 y - 1/2 log|K| - n/2 log 2pi
        value = -0.5 * ys @ alpha - np.sum(np.log(np.diag(L))) - 0.5 * n * _LOG_2PI
        if not eval_gradient:
            return value
        Kinv = inverse_from_cholesky(L)
        W = np.outer(alpha, alpha)
        W -= Kinv  # R&W eq. 5.9: dL/dtheta_j = 1/2 tr((aa^T - K^-1) dK/dtheta_j)
        return value, se_ard_half_trace_gradient(W, Kf, diff2, ls, sn)
    if name == "loo":
        Kinv = inverse_from_cholesky(L)
        kd = np.diag(Kinv).copy()
        # R&W eq. 5.12: mu_i = y_i - alpha_i / Kinv_ii, s2_i = 1 / Kinv_ii
        # R&W eq. 5.10-5.11: sum_i log p(y_i | X, y_-i)
        value = np.sum(0.5 * np.log(kd) - 0.5 * alpha * alpha / kd) - 0.5 * n * _LOG_2PI
        if not eval_gradient:
            return value
        grad = np.empty(d + 2)

        def _g(dK: np.ndarray) -> float:
            # R&W eq. 5.13 with Z_j = K^-1 dK/dtheta_j
            Za = Kinv @ (dK @ alpha)
            ZK_diag = np.sum((Kinv @ dK) * Kinv, axis=1)
            return float(np.sum((alpha * Za - 0.5 * (1.0 + alpha * alpha / kd) * ZK_diag) / kd))

        for j, dK in enumerate(se_ard_gradients(Kf, diff2, ls, sn)):
            grad[j] = _g(dK)
        return value, grad
    raise ValueError(f"objective must be 'marginal' or 'loo', got {name!r}")
