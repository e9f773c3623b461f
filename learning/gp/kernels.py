"""The squared-exponential ARD kernel and its gradient (R&W convention).

Rasmussen & Williams, "Gaussian Processes for Machine Learning" (R&W), eq. 5.1
with eq. 2.31's noise term, in standardised inputs z:

    k(z, z') = sigma_y^2 exp(-1/2 sum_j (z_j - z'_j)^2 / l_j^2) + sigma_n^2 delta(z, z')

``sigma_y`` and ``sigma_n`` are standard deviations, ``l_j`` the R&W length scales
(the paper's Sec. VI, eq. (26), writes exp(-|x - x'|^2 / l^2), so paper l = sqrt(2) *
R&W l).
The functions here return the noise-free part ``Kf``; the noise term is added on
the diagonal by the caller.

Gradients are taken with respect to the LOG hyperparameters
theta = [log l_1 .. log l_d, log sigma_y, log sigma_n]:

    dK/dlog l_j     = Kf * (z_j - z'_j)^2 / l_j^2
    dK/dlog sigma_y = 2 Kf
    dK/dlog sigma_n = 2 sigma_n^2 I
"""
from __future__ import annotations

from typing import Iterator

import numpy as np
from scipy.spatial.distance import cdist, pdist, squareform

__all__ = [
    "se_ard",
    "se_ard_self",
    "pairwise_sq_diffs",
    "se_ard_gram",
    "se_ard_gradients",
    "se_ard_half_trace_gradient",
]


def se_ard(A: np.ndarray, B: np.ndarray, lengthscale: np.ndarray, sigma_y: float) -> np.ndarray:
    """Noise-free cross-covariance sigma_y^2 exp(-1/2 |a - b|^2_{diag(l)^-2}) (R&W eq. 5.1).

    ``A`` (m, d) and ``B`` (q, d) in standardised input units, ``lengthscale`` (d,)
    in the same units, ``sigma_y`` in standardised output units; returns (m, q).
    """
    ls = lengthscale
    K = cdist(A / ls, B / ls, "sqeuclidean")
    K *= -0.5  # in place: one (m, q) array at a time, not three
    np.exp(K, out=K)
    K *= sigma_y * sigma_y
    return K


def se_ard_self(A: np.ndarray, lengthscale: np.ndarray, sigma_y: float) -> np.ndarray:
    """``se_ard(A, A, ...)``, each pair's distance and kernel value computed once (``pdist``, the
    same sum per pair as ``cdist``, hence the same numbers bit for bit) and mirrored
    (``squareform``); the diagonal is exp(0) sigma_y^2 = sigma_y^2."""
    k = pdist(A / lengthscale, "sqeuclidean")
    k *= -0.5
    np.exp(k, out=k)
    k *= sigma_y * sigma_y
    K = squareform(k)
    K.flat[:: K.shape[0] + 1] = sigma_y * sigma_y
    return K


def pairwise_sq_diffs(Xs: np.ndarray) -> np.ndarray:
    """(d, n, n) squared differences (z_ij - z_kj)^2 per input dimension j.

    They do not depend on the hyperparameters, so one fit computes them once and
    reuses them in every objective evaluation (``se_ard_gram``, ``se_ard_gradients``).
    """
    return np.stack([(Xs[:, j:j + 1] - Xs[:, j]) ** 2 for j in range(Xs.shape[1])])


def se_ard_gram(diff2: np.ndarray, lengthscale: np.ndarray, sigma_y: float) -> np.ndarray:
    """Noise-free Gram matrix Kf (n, n) of R&W eq. 5.1 from ``pairwise_sq_diffs``."""
    d, n = diff2.shape[0], diff2.shape[1]
    # np.tensordot(-0.5 / l^2, diff2, axes=1) as the one dot it makes, without its
    # Python set-up (a hot loop: 700 calls per SEM fit); -0.5 scales exactly
    Kf = np.dot((-0.5 / (lengthscale * lengthscale)).reshape(1, d), diff2.reshape(d, n * n)).reshape(n, n)
    np.exp(Kf, out=Kf)
    Kf *= sigma_y * sigma_y
    return Kf


def se_ard_gradients(Kf: np.ndarray, diff2: np.ndarray, lengthscale: np.ndarray,
                     sigma_n: float) -> Iterator[np.ndarray]:
    """Yield dK/dtheta_j (n, n) for theta = [log l_1..log l_d, log sigma_y, log sigma_n].

    One matrix at a time (d + 2 of them), so that a caller contracting each with
    its own algebra (R&W eq. 5.13) never holds them all. See the module docstring.
    """
    inv_l2 = 1.0 / (lengthscale * lengthscale)
    for j in range(diff2.shape[0]):
        yield Kf * diff2[j] * inv_l2[j]
    yield 2.0 * Kf
    yield 2.0 * sigma_n * sigma_n * np.eye(Kf.shape[0])


def se_ard_half_trace_gradient(W: np.ndarray, Kf: np.ndarray, diff2: np.ndarray,
                               lengthscale: np.ndarray, sigma_n: float) -> np.ndarray:
    """1/2 tr(W dK/dtheta_j) for every log hyperparameter theta_j, shape (d + 2,).

    ``W`` (n, n) symmetric; with W = alpha alpha^T - K^-1 this is the gradient of
    the log marginal likelihood (R&W eq. 5.9). Contracted without forming the
    dK/dtheta_j: tr(W (Kf o D_j)) / l_j^2 = sum(D_j o (W o Kf)) / l_j^2.
    """
    d = diff2.shape[0]
    inv_l2 = 1.0 / (lengthscale * lengthscale)
    trace_w = float(np.trace(W))
    WK = W * Kf
    grad = np.empty(d + 2)
    n2 = WK.size  # np.tensordot(diff2, WK, axes=([1, 2], [0, 1])) as its one dot
    grad[:d] = 0.5 * inv_l2 * np.dot(diff2.reshape(d, n2), WK.reshape(n2, 1)).reshape(d)
    grad[d] = np.sum(WK)  # dK/dlog sigma_y = 2 Kf
    grad[d + 1] = sigma_n * sigma_n * trace_w  # dK/dlog sigma_n = 2 sigma_n^2 I
    return grad
