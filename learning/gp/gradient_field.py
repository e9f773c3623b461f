"""A learned potential whose gradient is the position-only feedforward (issue 21, item 3b).

The n-joint form of the erf potential: a scalar V(q) with a squared-exponential GP prior,
observed only through its gradient g = grad V (the joint torques that hold each pose,
N m), with one noise level per joint.  The posterior mean of g is the exact gradient of
the posterior mean of V (both are linear in the same weights alpha), so the
feedforward tau_ff(q) = grad V(q) does no work around any closed path in configuration
space, and V is the controller's storage.  A field that is not a gradient (a curl) is
not representable: the fit returns its gradient part.

Data are centred by their mean gradient (a linear potential offset' q, itself a
gradient) and scaled by one common factor (so that the field stays a gradient).
Kernel: ``learning.gp.gradient_kernels``; marginal likelihood R&W eq. 2.30, its
gradient eq. 5.9, optimised by L-BFGS-B on the log hyperparameters.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from .gradient_kernels import gradient_gram, gradient_gram_half_traces, potential_cross
from .linalg import cho_solve_lower, cholesky_lower, inverse_from_cholesky
from ..poses import query_poses

__all__ = ["GradientFieldGP"]


class GradientFieldGP:
    """GP on a scalar potential V(q), fitted to gradient samples g_i = grad V(q_i) + noise.

    lengthscale_bounds: rad, per joint; signal_bounds and noise_bounds: relative to the
    data's scale (the standard deviation of the centred gradients); max_iter: L-BFGS-B
    iterations; optimize=False keeps the initial hyperparameters (l = the spread of q per
    joint, s = l, noise 0.1).  hyper_max_samples: the marginal likelihood is maximised on
    at most this many samples, evenly spaced in the given order (None: all); the final
    model conditions on every sample.  A path sampled at 20 Hz is dense against the
    length scales (0.05 rad between samples, l of order 1 rad), and each likelihood
    evaluation costs (n N)^3: docs/arm.md gives the effect on the fit.
    """

    def __init__(self, *, lengthscale_bounds=(0.05, 20.0), signal_bounds=(1e-2, 1e3), noise_bounds=(1e-4, 1.0),
                 max_iter: int = 200, optimize: bool = True, hyper_max_samples: int | None = 200):
        self.lengthscale_bounds = lengthscale_bounds
        self.signal_bounds = signal_bounds
        self.noise_bounds = noise_bounds
        self.max_iter = max_iter
        self.optimize = optimize
        if hyper_max_samples is not None and (isinstance(hyper_max_samples, bool) or not isinstance(hyper_max_samples, int)
                                              or hyper_max_samples < 2):
            raise ValueError(f"hyper_max_samples must be None (every sample) or an integer >= 2, got {hyper_max_samples!r}")
        self.hyper_max_samples = hyper_max_samples

    # ------------------------------------------------------------------ fit
    def fit(self, q: np.ndarray, g: np.ndarray) -> "GradientFieldGP":
        """Fit to poses q (N, n) rad and gradients g (N, n) N m; returns self."""
        q, g = self._check(q, g)
        self.n_joints_ = q.shape[1]
        self.q_train_ = q
        self.offset_ = g.mean(axis=0)  # N m: the linear potential offset' q
        centred = g - self.offset_
        self.scale_ = float(centred.std()) or 1.0
        self.y_train_ = (centred / self.scale_).T.reshape(-1)  # joint-major, as the Gram
        spread = np.maximum(q.std(axis=0), 1e-3)
        theta0 = np.log(np.concatenate([np.clip(spread, *self.lengthscale_bounds),
                                        [np.clip(spread.mean(), *self.signal_bounds)],
                                        np.full(self.n_joints_, np.clip(0.1, *self.noise_bounds))]))
        theta = theta0
        if self.optimize:
            theta = self._optimise(theta0, centred / self.scale_)
        self.theta_ = theta
        self.lengthscale_, self.signal_std_, self.noise_std_ = self._unpack(theta)
        self.L_ = cholesky_lower(self._gram(theta))
        self.alpha_ = cho_solve_lower(self.L_, self.y_train_)
        self.log_marginal_likelihood_value_ = self._lml(self.L_, self.alpha_, self.y_train_)
        return self

    def _optimise(self, theta0, y):
        """ML-II (R&W section 5.4.1) on the evenly spaced subset of ``hyper_max_samples``."""
        n, N, m = self.n_joints_, len(y), self.hyper_max_samples
        idx = np.arange(N) if m is None or m >= N else np.unique(np.linspace(0, N - 1, m).round().astype(int))
        q, y = self.q_train_[idx], y[idx].T.reshape(-1)
        bounds = [np.log(self.lengthscale_bounds)] * n + [np.log(self.signal_bounds)] + [np.log(self.noise_bounds)] * n
        res = minimize(lambda t: tuple(-x for x in self._lml_and_gradient(t, q, y)), theta0, jac=True,
                       method="L-BFGS-B", bounds=bounds, options=dict(maxiter=self.max_iter))
        self.optimizer_result_ = res
        self.hyper_samples_ = len(idx)
        return res.x

    def _check(self, q, g):
        q, g = np.asarray(q, dtype=float), np.asarray(g, dtype=float)
        if q.ndim != 2 or g.shape != q.shape:
            raise ValueError(f"need q and g as (samples, joints) arrays of one shape, got {q.shape} and {g.shape}")
        if q.shape[0] < 2 or not (np.isfinite(q).all() and np.isfinite(g).all()):
            raise ValueError("need at least 2 samples and finite q and g (drop the NaN rows first)")
        return q, g

    def _unpack(self, theta):
        n = self.n_joints_
        e = np.exp(theta)
        return e[:n], float(e[n]), e[n + 1:]

    def _gram(self, theta, q=None) -> np.ndarray:
        q = self.q_train_ if q is None else q
        ls, s, noise = self._unpack(theta)
        K = gradient_gram(q, q, ls, s)
        K.flat[:: K.shape[0] + 1] += np.repeat(noise ** 2, q.shape[0])  # row a N + i: joint a's noise
        return K

    @staticmethod
    def _lml(L, alpha, y) -> float:
        # R&W eq. 2.30
        return float(-0.5 * y @ alpha - np.log(np.diag(L)).sum() - 0.5 * len(alpha) * np.log(2 * np.pi))

    def log_marginal_likelihood(self, theta=None, eval_gradient: bool = False):
        """log p(y | theta) of the scaled data (R&W eq. 2.30), and with eval_gradient its
        gradient in theta = (log l_1 .. log l_n, log s, log sigma_1 .. log sigma_n) (eq. 5.9)."""
        theta = self.theta_ if theta is None else np.asarray(theta, dtype=float)
        if not eval_gradient:
            try:
                L = cholesky_lower(self._gram(theta))
            except np.linalg.LinAlgError:
                return -np.inf
            return self._lml(L, cho_solve_lower(L, self.y_train_), self.y_train_)
        return self._lml_and_gradient(theta, self.q_train_, self.y_train_)

    def _lml_and_gradient(self, theta, q, y):
        try:
            L = cholesky_lower(self._gram(theta, q))
        except np.linalg.LinAlgError:
            return -np.inf, np.zeros_like(theta)
        alpha = cho_solve_lower(L, y)
        W = np.outer(alpha, alpha) - inverse_from_cholesky(L)
        ls, s, noise = self._unpack(theta)
        n = self.n_joints_
        grad = np.empty_like(theta)
        grad[: n + 1] = gradient_gram_half_traces(W, q, ls, s)
        # dK/dlog sigma_a = 2 sigma_a^2 on joint a's diagonal entries
        grad[n + 1:] = np.diag(W).reshape(n, -1).sum(axis=1) * noise ** 2
        return self._lml(L, alpha, y), grad

    # -------------------------------------------------------------- predict
    def _query(self, q) -> np.ndarray:
        if not hasattr(self, "alpha_"):
            raise RuntimeError("GradientFieldGP is not fitted: call fit(q, g) first")
        return query_poses(q, self.n_joints_)

    def gradient(self, q) -> np.ndarray:
        """tau_ff(q) = grad V(q), N m, (M, n) for poses q (M, n) rad: the posterior mean of g."""
        q = self._query(q)
        Ks = gradient_gram(q, self.q_train_, self.lengthscale_, self.signal_std_)
        return self.offset_ + self.scale_ * (Ks @ self.alpha_).reshape(self.n_joints_, -1).T

    def potential(self, q) -> np.ndarray:
        """V(q), J, (M,) for poses q (M, n) rad, up to a constant: the posterior mean of V,
        whose gradient is ``gradient(q)`` exactly."""
        q = self._query(q)
        Kv = potential_cross(q, self.q_train_, self.lengthscale_, self.signal_std_)
        return q @ self.offset_ + self.scale_ * (Kv @ self.alpha_)
