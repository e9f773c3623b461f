"""The log marginal likelihood and its gradient with the kernel of each pair of samples once (speed only).

The hyperparameter refits evaluate R&W eq. 5.8 and its gradient eq. 5.9 about 700 times per
SEM fit at n = 100 (issue 18, benchmarks/bench_classify_rig.py).  K is symmetric, so the kernel
is exponentiated on the n (n - 1) / 2 pairs i < j only (exp was about a quarter of an
evaluation), K is written straight into the lower triangle of a Fortran array that LAPACK
factorises and inverts in place (dpotrf, dpotri: no copies), and the gradient's weights
W o Kf (W = alpha alpha^T - K^-1) are formed on the pairs and mirrored, without the
symmetrised K^-1 or the outer product.  Every number is the one ``objective.objective(...,
"marginal", ...)`` computes, in the same order: value and gradient bit for bit
(tests/learning/test_packed.py), so the optimiser's iterates are unchanged.
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import Callable

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotri, dpotrs
from scipy.spatial.distance import squareform

from .hyperparameters import split_log_params

__all__ = ["marginal_packed"]

_LOG_2PI = math.log(2.0 * math.pi)


@lru_cache(maxsize=8)
def _pairs(n: int):
    """Row i, column j (i < j, ``pdist``'s order) of each pair, its place i n + j in a C-ordered
    (n, n) array, and j + n i in a Fortran one, i.e. (j, i) of the lower triangle; read-only."""
    i, j = np.triu_indices(n, 1)
    up, low = i * n + j, j + n * i
    for a in (i, j, up, low):
        a.flags.writeable = False
    return i, j, up, low


def _lower_gram(kc: np.ndarray, n: int, diag: float) -> np.ndarray:
    """(n, n) Fortran array with the pairs' kernel ``kc`` in its lower triangle and ``diag`` on
    the diagonal; the strict upper triangle is left unset (LAPACK's lower routines never read it)."""
    K = np.empty(n * n)
    K[_pairs(n)[3]] = kc
    K[:: n + 1] = diag
    return K.reshape((n, n), order="F")


def _full(kc: np.ndarray, n: int, diag: float) -> np.ndarray:
    """The whole symmetric K (what ``objective.objective`` factorises)."""
    K = squareform(kc)
    K.flat[:: n + 1] = diag
    return K


def marginal_packed(log_params: np.ndarray, ys: np.ndarray, diff2: np.ndarray, factor: Callable):
    """(value, gradient) of the log marginal likelihood (R&W eq. 5.8, gradient eq. 5.9) at the log
    hyperparameters [log l_1..log l_d, log sigma_y, log sigma_n], standardised targets ``ys`` (n,) and
    ``diff2`` = ``kernels.pairwise_sq_diffs`` of the standardised inputs, as ``objective.objective``.
    ``factor(K) -> (L, jitter)`` (the regressor's jitter policy) is called on the full K only when
    the plain factorisation fails."""
    d, n = diff2.shape[0], ys.shape[0]
    n2 = n * n
    log_l, log_sy, log_sn = split_log_params(log_params)
    ls = np.exp(log_l)
    sf = math.exp(log_sy)
    sf2 = sf * sf
    sn = math.exp(log_sn)
    i, j, up, low = _pairs(n)
    # the exponent as kernels.se_ard_gram computes it (one dot: its rounding), exp on the pairs only
    kc = np.dot((-0.5 / (ls * ls)).reshape(1, d), diff2.reshape(d, n2)).reshape(n2)[up]
    np.exp(kc, out=kc)
    kc *= sf2
    diag = sf2 + sn * sn  # exp(0) sf^2 + sn^2, as the full Gram's diagonal
    L, info = dpotrf(_lower_gram(kc, n, diag), lower=1, clean=0, overwrite_a=1)
    if info != 0:  # not positive definite (or spoiled): the regressor's jitter policy on a fresh K
        L, _ = factor(_full(kc, n, diag))
    alpha, _ = dpotrs(L, ys, lower=1)
    value = -0.5 * ys @ alpha - np.log(L.diagonal()).sum() - 0.5 * n * _LOG_2PI  # ndarray methods: a hot loop
    Kinv, info = dpotri(L, lower=1, overwrite_c=1)  # lower triangle of K^-1 (L is not needed after)
    if info != 0:
        raise np.linalg.LinAlgError(f"LAPACK dpotri failed (info={info}); the kernel matrix is singular: "
                                    "raise sigma_n or remove duplicate samples")
    # R&W eq. 5.9: dL/dtheta_j = 1/2 tr(W dK/dtheta_j), W = alpha alpha^T - K^-1; W o Kf on the pairs, mirrored
    wk = alpha.take(i)
    wk *= alpha.take(j)
    wk -= Kinv.ravel(order="F").take(low)
    wk *= kc
    w_diag = alpha * alpha - Kinv.diagonal()
    WK = squareform(wk, checks=False)
    WK.flat[:: n + 1] = w_diag * sf2
    # the rest as kernels.se_ard_half_trace_gradient(W, Kf, diff2, ls, sn), term by term
    inv_l2 = 1.0 / (ls * ls)
    grad = np.empty(d + 2)
    grad[:d] = 0.5 * inv_l2 * np.dot(diff2.reshape(d, n2), WK.reshape(n2, 1)).reshape(d)
    grad[d] = WK.sum()  # dK/dlog sigma_y = 2 Kf
    grad[d + 1] = sn * sn * float(w_diag.sum())  # dK/dlog sigma_n = 2 sigma_n^2 I
    return value, grad
