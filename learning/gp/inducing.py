"""Projected-process (DTC) approximation of a GP with fixed hyperparameters.

For large training sets (n in the thousands) the exact GP's leave-window-out
emissions (``GaussianProcess.predict_excluding``) need the n x n precision matrix in
every SEM iteration: O(n^3) time and several n x n arrays.  The projected process
(Rasmussen & Williams (R&W) sec. 8.3.3, eqs. 8.26-8.27; "deterministic training
conditional", Quinonero-Candela and Rasmussen 2005, JMLR 6) replaces the prior
covariance by its Nystrom projection on m inducing inputs, Q = K_nm K_mm^-1 K_mn:

    f(x) = psi(x)' w,  w ~ N(0, I),  psi(x) = L_m^-1 k_m(x)    (K_mm = L_m L_m')

so the GP is a Bayesian linear regression on m features: posterior precision
A = I + Psi' Psi / sigma_n^2, mean w = A^-1 Psi' y / sigma_n^2 (R&W eq. 2.8 with
prior covariance I), and

    mean(x) = psi' w,   var(x) = k(x, x) - psi' psi + psi' A^-1 psi      (R&W eq. 8.27).

Leaving the training rows S out is a rank-|S| downdate of A; by the Woodbury
identity, with v = Psi_S A^-1 psi(x), C_S = sigma_n^2 I - Psi_S A^-1 Psi_S' and the
fitted residuals r_S = y_S - Psi_S w,

    mean_-S(x) = mean(x) - v' C_S^-1 r_S,    var_-S(x) = var(x) + v' C_S^-1 v,

O(|S| m) per query instead of the exact GP's O(n^2).  With every training input
inducing (m = n) this is the exact GP's ``predict_excluding`` up to rounding
(tests/learning/test_inducing.py).

Inducing inputs: a greedy pivoted Cholesky of the training kernel matrix (Fine and
Scheinberg 2001, JMLR 2; Foster et al. 2009, JMLR 10), which adds the training input
with the largest unexplained prior variance k(x, x) - psi(x)' psi(x) until that is
below ``tol`` x sigma_n^2 everywhere or ``max_inducing`` are chosen.  It is computed
column by column, O(n m) memory (LAPACK's pivoted Cholesky, ``dpstrf``, needs the
whole n x n matrix, which is what this module avoids).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_solve, solve_triangular

from .hyperparameters import Hyperparameters
from .kernels import se_ard

__all__ = ["ProjectedProcess", "pivoted_inducing"]

#: Queries per block in ``predict_excluding``: bounds the (block, w, m) gathers.
_BLOCK = 256


def pivoted_inducing(Z: np.ndarray, lengthscale, sigma_y: float, *, tol_var: float,
                     max_inducing: int) -> np.ndarray:
    """Indices of inducing rows of ``Z`` (n, d) (standardised inputs) chosen by greedy
    pivoted Cholesky of the SE-ARD kernel: the row of largest residual prior variance
    next, until every residual is below ``tol_var`` (standardised output units^2) or
    ``max_inducing`` rows are chosen.  Ties go to the earliest row (deterministic)."""
    n = Z.shape[0]
    m_max = int(min(max_inducing, n))
    sy2 = float(sigma_y) ** 2
    A = Z / np.asarray(lengthscale, dtype=float)
    sq = np.sum(A * A, axis=1)
    resid = np.full(n, sy2)
    F = np.zeros((m_max, n))  # partial Cholesky factor, row k = column k of L (L L' ~ K)
    chosen = []
    for k in range(m_max):
        i = int(np.argmax(resid))
        if resid[i] <= tol_var:
            break
        chosen.append(i)
        # k(z, z_i) = sigma_y^2 exp(-1/2 |a - a_i|^2), a = z / l (R&W eq. 5.1)
        col = sy2 * np.exp(np.minimum(A @ A[i] - 0.5 * (sq + sq[i]), 0.0))
        col -= F[:k, i] @ F[:k]
        F[k] = col / np.sqrt(resid[i])
        resid -= F[k] ** 2
        resid[i] = 0.0
    return np.asarray(chosen, dtype=np.int64)


@dataclass(eq=False)
class ProjectedProcess:
    """Projected-process GP (module docstring) with fixed ``hyperparameters`` in the
    standardised units of the training set it is fitted on (as ``GaussianProcess``
    with ``optimizer=None``); inducing inputs by ``pivoted_inducing``.

    Parameters
    ----------
    hyperparameters : Hyperparameters
    max_inducing : int
        At most this many inducing inputs (m).
    tol : float
        Stop adding inducing inputs when every training input's unexplained prior
        variance is below ``tol`` x sigma_n^2 (default 1e-6: a mean within about
        0.03 sigma_n of the exact GP's on the rig, docs/learning.md).

    Fitted attributes: ``inducing_`` (indices into the training rows), ``x_mean_``,
    ``x_scale_``, ``y_mean_``, ``y_scale_``, ``hyperparameters_``, ``lengthscale_``,
    ``sigma_y_``, ``sigma_n_`` (as ``GaussianProcess``), ``n_train_``.
    """

    hyperparameters: Hyperparameters
    max_inducing: int = 600
    tol: float = 1e-6

    def fit(self, X, y) -> "ProjectedProcess":
        """Fit to ``X`` (n, d) (feature units) and ``y`` (n,) (N m). Returns self."""
        X, y = np.asarray(X, dtype=float), np.asarray(y, dtype=float)
        hp = self.hyperparameters
        if X.ndim != 2 or y.shape != (X.shape[0],) or X.shape[1] != hp.n_features:
            raise ValueError(f"X must be (n, {hp.n_features}) and y (n,), got {X.shape} and {y.shape}")
        if not (int(self.max_inducing) >= 1 and float(self.tol) > 0):
            raise ValueError(f"need max_inducing >= 1 and tol > 0, got {self.max_inducing!r}, {self.tol!r}")
        self.x_mean_, xs = X.mean(axis=0), X.std(axis=0)
        xs[xs <= 0] = 1.0
        self.x_scale_ = xs
        self.y_mean_, self.y_scale_ = float(y.mean()), float(y.std()) or 1.0
        self.hyperparameters_, self.feature_names_ = hp, hp.feature_names
        self.lengthscale_, self.sigma_y_, self.sigma_n_ = hp.lengthscale, hp.sigma_y, hp.sigma_n
        Z = (X - self.x_mean_) / self.x_scale_
        ys = (y - self.y_mean_) / self.y_scale_
        sn2 = self.sigma_n_ ** 2
        self.inducing_ = pivoted_inducing(Z, self.lengthscale_, self.sigma_y_, tol_var=float(self.tol) * sn2,
                                          max_inducing=int(self.max_inducing))
        Zm = Z[self.inducing_]
        Kmm = se_ard(Zm, Zm, self.lengthscale_, self.sigma_y_)
        # relative jitter: pivoted selection keeps K_mm well conditioned, this only guards rounding
        Kmm[np.diag_indices_from(Kmm)] += 1e-10 * self.sigma_y_ ** 2
        self._Lm = np.linalg.cholesky(Kmm)
        self._Zm = Zm
        Psi = self._features(Z)
        A = Psi.T @ Psi / sn2
        A[np.diag_indices_from(A)] += 1.0
        self._LA = np.linalg.cholesky(A)
        self._w = cho_solve((self._LA, True), Psi.T @ ys / sn2, check_finite=False)
        # V = Psi L_A^-T: the hat matrix Psi A^-1 Psi' = V V'
        self._V = solve_triangular(self._LA, Psi.T, lower=True, check_finite=False).T
        self._fitted = Psi @ self._w
        self._r = ys - self._fitted
        self._var_train = np.maximum(self.sigma_y_ ** 2 - np.sum(Psi * Psi, axis=1)
                                     + np.sum(self._V * self._V, axis=1), 0.0)
        self._bands = {}
        self.n_train_ = X.shape[0]
        return self

    def _band(self, width: int) -> np.ndarray:
        """H[p, p + k] of H = Psi A^-1 Psi' for k = 0..width, as (width + 1, n_train)
        (zero past the end): exclusion windows of time-ordered data only need the
        entries near the diagonal."""
        if width not in self._bands:
            V, n = self._V, self._V.shape[0]
            band = np.zeros((width + 1, n))
            for k in range(min(width, n - 1) + 1):
                band[k, :n - k] = np.einsum("pm,pm->p", V[:n - k], V[k:])
            self._bands[width] = band
        return self._bands[width]

    def _whitened(self, Z: np.ndarray):
        """(psi, u) at the rows of ``Z``: features (q, m) and u = L_A^-1 psi (q, m),
        so that psi' A^-1 psi = |u|^2 and Psi_j A^-1 psi = V_j . u."""
        psi = self._features(Z)
        return psi, solve_triangular(self._LA, psi.T, lower=True, check_finite=False).T

    def _features(self, Z: np.ndarray) -> np.ndarray:
        """psi(z) = L_m^-1 k_m(z) for every row of ``Z`` (standardised), (q, m)."""
        Kmq = se_ard(self._Zm, Z, self.lengthscale_, self.sigma_y_)
        return solve_triangular(self._Lm, Kmq, lower=True, check_finite=False).T

    def _scale_x(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.x_mean_.shape[0]:
            raise ValueError(f"X must have shape (n, {self.x_mean_.shape[0]}), got {X.shape}")
        return (X - self.x_mean_) / self.x_scale_

    def predict(self, X, return_var: bool = False, include_noise: bool = False):
        """Mean (N m) at ``X`` (q, d); with ``return_var`` also the variance (N m^2,
        R&W eq. 8.27; ``include_noise`` adds sigma_n^2)."""
        psi, u = self._whitened(self._scale_x(X))
        mean = self.y_mean_ + self.y_scale_ * (psi @ self._w)
        if not return_var:
            return mean
        var = np.maximum(self.sigma_y_ ** 2 - np.sum(psi * psi, axis=1) + np.sum(u * u, axis=1), 0.0)
        if include_noise:
            var = var + self.sigma_n_ ** 2
        return mean, var * self.y_scale_ ** 2

    def predict_excluding(self, X, exclude, include_noise: bool = True, train_index=None):
        """Mean (N m) and variance (N m^2) at each row of ``X`` without the training
        rows in the matching row of ``exclude`` ((q, w) ints, padded with -1): the
        Woodbury downdate of the module docstring.  Same contract as
        ``GaussianProcess.predict_excluding``; ``train_index`` (q,) optionally names
        the training row each query is (-1: none), whose features are then reused."""
        Z = self._scale_x(X)
        q = Z.shape[0]
        ex = np.asarray(exclude, dtype=np.int64)
        ti = np.full(q, -1, np.int64) if train_index is None else np.asarray(train_index, dtype=np.int64)
        if ex.ndim != 2 or ex.shape[0] != q or ti.shape != (q,):
            raise ValueError(f"exclude must have shape (n_queries={q}, w) and train_index ({q},), "
                             f"got {ex.shape} and {ti.shape}")
        if np.any(ex >= self.n_train_) or np.any(ex < -1) or np.any(ti >= self.n_train_) or np.any(ti < -1):
            raise ValueError(f"exclude and train_index must lie in [0, {self.n_train_}) or be -1 (padding)")
        tr = ti >= 0
        mean, var = self._fitted[np.maximum(ti, 0)], self._var_train[np.maximum(ti, 0)]
        psi, u = self._whitened(Z[~tr])
        mean[~tr] = psi @ self._w
        var[~tr] = np.maximum(self.sigma_y_ ** 2 - np.sum(psi * psi, axis=1) + np.sum(u * u, axis=1), 0.0)
        if ex.shape[1] > 0:
            dm, dv = self._downdate(ex, ti, u)
            mean, var = mean - dm, var + dv
        var = np.maximum(var, 0.0)
        if include_noise:
            var = var + self.sigma_n_ ** 2
        return self.y_mean_ + self.y_scale_ * mean, var * self.y_scale_ ** 2

    def _downdate(self, ex: np.ndarray, ti: np.ndarray, u: np.ndarray):
        """v' C_S^-1 r_S and v' C_S^-1 v per query (module docstring); C_S and, for
        training queries, v from the band of the hat matrix, else v = V_S u."""
        w = ex.shape[1]
        valid = ex >= 0
        tr = ti >= 0
        lo = np.where(valid, ex, self.n_train_).min(axis=1)
        lo = np.where(lo < self.n_train_, lo, np.maximum(ti, 0))
        idx = np.where(valid, ex, lo[:, None])  # padding points at a row member: short index gaps
        span = np.maximum(idx.max(axis=1), ti) - np.minimum(lo, np.where(tr, ti, lo))
        band = self._band(int(span.max(initial=0)))
        H = band[np.abs(idx[:, :, None] - idx[:, None, :]), np.minimum(idx[:, :, None], idx[:, None, :])]
        C = self.sigma_n_ ** 2 * np.eye(w) - H
        C = np.where(valid[:, :, None] & valid[:, None, :], C, np.eye(w))  # padding: identity, zero rhs
        v = np.zeros(ex.shape)
        t = np.maximum(ti[tr], 0)[:, None]
        v[tr] = band[np.abs(idx[tr] - t), np.minimum(idx[tr], t)]
        for s in range(0, u.shape[0], _BLOCK):  # non-training queries: V_S u, in blocks
            rows = np.flatnonzero(~tr)[s:s + _BLOCK]
            v[rows] = np.matmul(self._V[idx[rows]], u[s:s + _BLOCK, :, None])[:, :, 0]
        v = np.where(valid, v, 0.0)
        rS = np.where(valid, self._r[idx], 0.0)
        sol = np.linalg.solve(C, np.stack([rS, v], axis=2))
        return np.sum(v * sol[:, :, 0], axis=1), np.sum(v * sol[:, :, 1], axis=1)
