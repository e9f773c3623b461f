"""The squared-exponential kernel of a scalar potential, seen through its gradient.

A potential V(q) on R^n with the GP prior k(q, q') = s^2 exp(-1/2 sum_c r_c^2 / l_c^2),
r = q - q' (R&W eq. 5.1), has a gradient field g = grad V that is again a GP, with the
derivatives of k as covariances (R&W section 9.4, "Derivative observations"):

    cov(V(q), g_b(q'))     = dk/dq'_b        = k u_b
    cov(g_a(q), g_b(q'))   = d2k/dq_a dq'_b  = k (delta_ab / l_a^2 - u_a u_b),   u = r / l^2.

Matrices are laid out joint-major: row ``a * N + i`` is joint a of sample i, so that
block (a, b) is the N x N matrix k (delta_ab / l_a^2 - U_a U_b) (elementwise), U_a the
matrix of u_a over the pairs.  Gradients are taken with respect to log l_c and log s,
as in ``learning.gp.kernels``:

    d/dlog l_c  [k (delta_ab / l_a^2 - u_a u_b)]
        = k (r_c^2 / l_c^2) (delta_ab / l_a^2 - u_a u_b)
          - 2 k delta_ab delta_ac / l_a^2 + 2 k u_a u_b (delta_ac + delta_bc)
    d/dlog s    = 2 (the block itself).
"""
from __future__ import annotations

import numpy as np

__all__ = ["gradient_gram", "potential_cross", "gradient_gram_half_traces"]


def _parts(A: np.ndarray, B: np.ndarray, lengthscale: np.ndarray, signal_std: float):
    """Per joint c the N_A x N_B matrices r_c^2 / l_c^2 and u_c = r_c / l_c^2, and k."""
    U, R2 = [], []
    for c in range(A.shape[1]):
        r = np.subtract.outer(A[:, c], B[:, c])
        U.append(r / lengthscale[c] ** 2)
        R2.append(r * U[-1])
    k = np.exp(-0.5 * sum(R2))
    k *= signal_std ** 2
    return U, R2, k


def gradient_gram(A: np.ndarray, B: np.ndarray, lengthscale: np.ndarray, signal_std: float) -> np.ndarray:
    """cov(g(A), g(B)) as an (n N_A, n N_B) matrix, joint-major: d2k/dq_a dq'_b for every pair."""
    U, _, k = _parts(A, B, lengthscale, signal_std)
    n, NA, NB = A.shape[1], A.shape[0], B.shape[0]
    K = np.empty((n * NA, n * NB))
    for a in range(n):
        for b in range(a if A is B else 0, n):
            blk = np.multiply(U[a], U[b])
            blk *= -k
            if a == b:
                blk += k / lengthscale[a] ** 2
            K[a * NA:(a + 1) * NA, b * NB:(b + 1) * NB] = blk
            if A is B and b != a:
                K[b * NA:(b + 1) * NA, a * NB:(a + 1) * NB] = blk.T
    return K


def potential_cross(A: np.ndarray, B: np.ndarray, lengthscale: np.ndarray, signal_std: float) -> np.ndarray:
    """cov(V(A), g(B)) as an (N_A, n N_B) matrix, joint-major columns: dk/dq'_b = k u_b."""
    U, _, k = _parts(A, B, lengthscale, signal_std)
    return np.hstack([k * u for u in U])


def gradient_gram_half_traces(W: np.ndarray, X: np.ndarray, lengthscale: np.ndarray,
                              signal_std: float) -> np.ndarray:
    """1/2 tr(W dK/dtheta) for theta = (log l_1 .. log l_n, log s) of ``gradient_gram(X, X)``:
    the kernel part of the marginal likelihood's gradient (R&W eq. 5.9), with W the
    symmetric (n N, n N) matrix alpha alpha' - K^-1, never forming dK."""
    U, R2, k = _parts(X, X, lengthscale, signal_std)
    N, n = X.shape
    kW = [[k * W[a * N:(a + 1) * N, b * N:(b + 1) * N] for b in range(n)] for a in range(n)]
    # per pair: sum_ab W_ab K_ab, and k (W u)_c = sum_b k W_cb u_b
    diag = [kW[a][a] / lengthscale[a] ** 2 for a in range(n)]
    kWu = [sum(kW[c][b] * U[b] for b in range(n)) for c in range(n)]
    base = sum(diag) - sum(U[c] * kWu[c] for c in range(n))
    out = np.empty(n + 1)
    for c in range(n):
        # 2 k u_a u_b (delta_ac + delta_bc) W_ab summed over a, b and the pairs = 4 k u_c (W u)_c
        # (W symmetric, u odd in the pair)
        out[c] = 0.5 * (np.vdot(base, R2[c]) - 2.0 * diag[c].sum() + 4.0 * np.vdot(U[c], kWu[c]))
    out[n] = base.sum()  # 1/2 tr(W 2K)
    return out
