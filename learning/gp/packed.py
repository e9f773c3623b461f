"""The log marginal likelihood and its gradient from each pair of samples once (speed only).

The hyperparameter refits evaluate R&W eq. 5.8 and its gradient eq. 5.9 about 700 times per
SEM fit at n = 100 (issue 18, benchmarks/bench_classify_rig.py).  K, K^-1 and the gradient's
weights W o Kf are symmetric, so each off-diagonal pair is needed once: the kernel is
exponentiated on the n (n - 1) / 2 pairs of ``pdist``'s condensed order only (exp was about a
quarter of an evaluation), K is written straight into the lower triangle of a Fortran array
that LAPACK factorises and inverts in place (dpotrf, dpotri: no copies, no symmetrisation),
and the gradient's contractions run over the pairs.  The same arithmetic as
``objective.objective(..., "marginal", ...)``: K's lower triangle, the Cholesky factor, the
value and W are the same numbers; the gradient's sums are taken over half the terms and
doubled, so it differs by rounding only (tests/learning/test_packed.py).
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import Callable

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotri, dpotrs
from scipy.spatial.distance import pdist, squareform

from .hyperparameters import split_log_params

__all__ = ["pair_sq_diffs", "marginal_packed"]

_LOG_2PI = math.log(2.0 * math.pi)


@lru_cache(maxsize=8)
def _pairs(n: int):
    """Row i, column j (i < j, ``pdist``'s order) of each pair and its place j + n i in an
    (n, n) Fortran array, i.e. (j, i) of the lower triangle; read-only."""
    i, j = np.triu_indices(n, 1)
    low = j + n * i
    for a in (i, j, low):
        a.flags.writeable = False
    return i, j, low


def pair_sq_diffs(Xs: np.ndarray) -> np.ndarray:
    """(d, n (n - 1) / 2) squared differences (z_ik - z_jk)^2 per input dimension k, pairs
    i < j in ``pdist``'s condensed order: ``kernels.pairwise_sq_diffs`` without the diagonal
    and the mirrored half."""
    return np.stack([pdist(Xs[:, k:k + 1], "sqeuclidean") for k in range(Xs.shape[1])])


def _lower_gram(kc: np.ndarray, n: int, diag: float) -> np.ndarray:
    """(n, n) Fortran array with the pairs' kernel ``kc`` in its lower triangle and ``diag`` on
    the diagonal; the strict upper triangle is left unset (LAPACK's lower routines never read it)."""
    K = np.empty(n * n)
    K[_pairs(n)[2]] = kc
    K[:: n + 1] = diag
    return K.reshape((n, n), order="F")


def _full(kc: np.ndarray, n: int, diag: float) -> np.ndarray:
    """The whole symmetric K (what ``objective.objective`` factorises)."""
    K = squareform(kc)
    K.flat[:: n + 1] = diag
    return K


def marginal_packed(log_params: np.ndarray, ys: np.ndarray, pair_diff2: np.ndarray, factor: Callable):
    """(value, gradient) of the log marginal likelihood (R&W eq. 5.8, gradient eq. 5.9) at the log
    hyperparameters [log l_1..log l_d, log sigma_y, log sigma_n], standardised targets ``ys`` (n,)
    and ``pair_sq_diffs`` of the standardised inputs.  ``factor(K) -> (L, jitter)`` (the regressor's
    jitter policy) is called on the full K only when the plain factorisation fails."""
    d, n = pair_diff2.shape[0], ys.shape[0]
    log_l, log_sy, log_sn = split_log_params(log_params)
    ls = np.exp(log_l)
    sf = math.exp(log_sy)
    sf2 = sf * sf
    sn = math.exp(log_sn)
    inv_l2 = 1.0 / (ls * ls)
    kc = np.dot((-0.5 * inv_l2).reshape(1, d), pair_diff2).reshape(-1)  # as kernels.se_ard_gram, per pair
    np.exp(kc, out=kc)
    kc *= sf2
    diag = sf2 + sn * sn  # exp(0) sf^2 + sn^2, as the full Gram's diagonal
    L, info = dpotrf(_lower_gram(kc, n, diag), lower=1, clean=0, overwrite_a=1)
    if info != 0:  # not positive definite (or spoiled): the regressor's jitter policy on a fresh K
        L, _ = factor(_full(kc, n, diag))
    alpha, _ = dpotrs(L, ys, lower=1)
    ldiag = np.diagonal(L)
    value = -0.5 * ys @ alpha - np.sum(np.log(ldiag)) - 0.5 * n * _LOG_2PI
    Kinv, info = dpotri(L, lower=1, overwrite_c=1)  # lower triangle of K^-1 (L is not needed after)
    if info != 0:
        raise np.linalg.LinAlgError(f"LAPACK dpotri failed (info={info}); raise sigma_n or remove duplicate samples")
    i, j, low = _pairs(n)
    # R&W eq. 5.9: dL/dtheta = 1/2 tr(W dK/dtheta), W = alpha alpha^T - K^-1, over the pairs twice + diagonal
    wk = alpha[i] * alpha[j]
    wk -= Kinv.ravel(order="F")[low]
    wk *= kc
    trace_w = float(np.sum(alpha * alpha - np.diagonal(Kinv)))
    grad = np.empty(d + 2)
    grad[:d] = inv_l2 * np.dot(pair_diff2, wk)  # dK/dlog l_k = Kf o D_k / l_k^2 (0 on the diagonal)
    grad[d] = 2.0 * float(np.sum(wk)) + sf2 * trace_w  # dK/dlog sigma_y = 2 Kf
    grad[d + 1] = sn * sn * trace_w  # dK/dlog sigma_n = 2 sigma_n^2 I
    return value, grad
