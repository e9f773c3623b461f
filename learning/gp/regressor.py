"""Exact Gaussian-process regression with a squared-exponential ARD kernel.

Kernel: ``learning.gp.kernels`` (Rasmussen & Williams, "Gaussian Processes for Machine
Learning" (R&W), eq. 5.1 with eq. 2.31's noise), in *standardised* inputs z and
outputs:

    k(z, z') = sigma_y^2 exp(-1/2 sum_j (z_j - z'_j)^2 / l_j^2) + sigma_n^2 delta(z, z')

``sigma_y`` and ``sigma_n`` are STANDARD DEVIATIONS (not variances) and ``l_j`` is the
R&W length scale. The paper (Sec. VI, eq. (26)) writes exp(-|x - x'|^2 / l^2), i.e. without the
1/2, so  paper l = sqrt(2) * our l. The fitted values are one ``Hyperparameters``
(``hyperparameters_``); the 1-D expansions of the mean handed to the controllers are
in ``learning.expansions``.

Scaling. ``fit`` standardises each input column with the training mean and standard
deviation (population std; a constant column gets scale 1) and the output with its
mean and std; the GP has zero prior mean in standardised output units. Both scalers
are stored (``x_mean_``, ``x_scale_``, ``y_mean_``, ``y_scale_``). Hyperparameters
are reported in standardised units and in physical units: ``l_j * x_scale_j`` (unit
of feature j), ``sigma_y * y_scale`` and ``sigma_n * y_scale`` (N m for torque).

Cholesky jitter policy. K is factorised as is; if that fails and ``jitter=True``,
the factorisation is retried adding eps * mean(diag K) * I for eps = 1e-10, 1e-9,
..., 1e-6 (the value used is ``jitter_``); if all fail, ``CholeskyError`` is raised
naming the likely cause (duplicated inputs with sigma_n near zero).

Hyperparameters are optimised in log space within bounds by L-BFGS-B with analytic
gradients, either of the log marginal likelihood (R&W eq. 5.8, gradient eq. 5.9)
or of the leave-one-out predictive log likelihood (R&W eq. 5.10-5.13, the paper's
Sec. IV-C objective).
"""
from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass
from typing import Sequence

import numpy as np
from scipy.linalg import cholesky, solve_triangular

from ..expansions import (PositionExpansion, branch_average_expansion, branch_speed,
                         position_expansion)
from .exclusion import predict_excluding
from .hyperparameters import Hyperparameters
from .hyperparameters import summary as hyperparameter_summary
from .lbfgsb import minimize_lbfgsb
from .linalg import cho_solve_lower, cholesky_lower, inverse_from_cholesky
from .objective import objective as objective_value
from .packed import marginal_packed
from .kernels import pairwise_sq_diffs, se_ard, se_ard_self

__all__ = [
    "GaussianProcess",
    "CholeskyError",
    "DEFAULT_LENGTHSCALE_BOUNDS",
    "JITTER_STEPS",
]

#: Bounds on the length scales in STANDARDISED input units, per feature name.
#: Without lower bounds, maximum likelihood shrinks the length scales until perturbed
#: episodes are absorbed into the nominal model (docs/design.md section 4; through
#: theta too, where a region is visited once per direction: docs/learning.md). 0.3 std
#: of theta is about 0.3 rad for a +-1.3 rad sweep: gravity and load-dependent
#: friction are smooth on that scale. Unknown feature names get the theta bound.
DEFAULT_LENGTHSCALE_BOUNDS: dict[str, tuple[float, float]] = {
    "theta": (0.3, 100.0),
    "theta_dot": (0.5, 100.0),
    "theta_ddot": (0.5, 100.0),
    "sgn_theta_dot": (0.5, 100.0),
}
_FALLBACK_BOUNDS = (0.3, 100.0)
#: Training sets larger than this are factorised in place by the upper routine (one n x n
#: array, not two: 72 MB less at n = 3000), which differs from the lower one by rounding
#: (1e-13); at or below it the lower factor of K' (in place too), the numbers earlier results used.
IN_PLACE_ABOVE = 1000
#: Relative jitter levels tried, times mean(diag K).
JITTER_STEPS = (1e-10, 1e-9, 1e-8, 1e-7, 1e-6)
_LOG_2PI = math.log(2.0 * math.pi)


class CholeskyError(np.linalg.LinAlgError):
    """The kernel matrix could not be factorised even with the jitter policy."""


def _check_bounds(b, name: str) -> tuple[float, float]:
    lo, hi = float(b[0]), float(b[1])
    if not (0.0 < lo <= hi and math.isfinite(hi)):
        raise ValueError(
            f"{name} must be (low, high) with 0 < low <= high < inf, got {b!r}"
        )
    return lo, hi


@dataclass(eq=False)
class GaussianProcess:
    """Exact GP regressor, SE-ARD kernel in R&W convention (see module docstring).

    Parameters
    ----------
    lengthscale : float or sequence
        Initial (or, with ``optimizer=None``, fixed) length scales, standardised units.
    sigma_y, sigma_n : float
        Initial/fixed signal and noise standard deviations, standardised units.
    lengthscale_bounds : None, (low, high) or sequence of (low, high)
        Bounds on the length scales (standardised units). None: per feature name
        from ``DEFAULT_LENGTHSCALE_BOUNDS``.
    sigma_y_bounds, sigma_n_bounds : (low, high)
        Bounds on sigma_y and sigma_n (standardised units).
    objective : "marginal" or "loo"
        Log marginal likelihood (R&W eq. 5.8) or leave-one-out predictive log
        likelihood (R&W eq. 5.10-5.11).
    optimizer : "L-BFGS-B" or None
        None keeps the given hyperparameters (clipped to nothing: they are used as is).
    n_restarts : int
        Extra optimiser starts drawn log-uniformly within the bounds.
    max_iter : int
        L-BFGS-B iteration limit per start.
    jitter : bool
        Apply the jitter policy of the module docstring when Cholesky fails.
    feature_names : sequence of str, optional
        Names of the input columns (used for default bounds and reporting).
    random_state : int or numpy.random.Generator, optional
        Seed for the restarts.
    """

    lengthscale: float | Sequence[float] = 1.0
    sigma_y: float = 1.0
    sigma_n: float = 0.1
    _: KW_ONLY
    lengthscale_bounds: object = None
    sigma_y_bounds: tuple[float, float] = (1e-2, 1e2)
    sigma_n_bounds: tuple[float, float] = (1e-3, 1e1)
    objective: str = "marginal"
    optimizer: str | None = "L-BFGS-B"
    n_restarts: int = 0
    max_iter: int = 200
    jitter: bool = True
    feature_names: Sequence[str] | None = None
    random_state: object = None

    # ------------------------------------------------------------------ set-up
    def _resolve_feature_names(self, d: int) -> tuple[str, ...]:
        if self.feature_names is None:
            return tuple(f"x{j}" for j in range(d))
        names = tuple(str(s) for s in self.feature_names)
        if len(names) != d:
            raise ValueError(
                f"feature_names has {len(names)} entries but X has {d} columns; "
                "pass one name per column"
            )
        return names

    def _resolve_bounds(self, names: Sequence[str]) -> np.ndarray:
        d = len(names)
        lb = self.lengthscale_bounds
        if lb is None:
            ls_b = [DEFAULT_LENGTHSCALE_BOUNDS.get(n, _FALLBACK_BOUNDS) for n in names]
        else:
            arr = np.asarray(lb, dtype=float)
            if arr.shape == (2,):
                ls_b = [tuple(arr)] * d
            elif arr.shape == (d, 2):
                ls_b = [tuple(r) for r in arr]
            else:
                raise ValueError(
                    f"lengthscale_bounds must be (low, high) or one pair per feature "
                    f"({d}), got shape {arr.shape}"
                )
        ls_b = [_check_bounds(b, "lengthscale_bounds") for b in ls_b]
        sy = _check_bounds(self.sigma_y_bounds, "sigma_y_bounds")
        sn = _check_bounds(self.sigma_n_bounds, "sigma_n_bounds")
        return np.log(np.array(ls_b + [sy, sn], dtype=float))

    def _initial_hyperparameters(self, names: Sequence[str]) -> Hyperparameters:
        ls = np.broadcast_to(np.asarray(self.lengthscale, dtype=float), (len(names),))
        try:
            return Hyperparameters(lengthscale=ls, sigma_y=self.sigma_y, sigma_n=self.sigma_n,
                                   feature_names=names)
        except ValueError:
            raise ValueError(
                f"lengthscale, sigma_y and sigma_n must be positive and finite, got "
                f"lengthscale={self.lengthscale!r}, sigma_y={self.sigma_y!r}, "
                f"sigma_n={self.sigma_n!r}"
            ) from None

    @staticmethod
    def _validate_xy(X, y) -> tuple[np.ndarray, np.ndarray]:
        X = np.asarray(X, dtype=float)
        y = np.asarray(y, dtype=float)
        if X.ndim != 2:
            raise ValueError(f"X must be 2-D (n_samples, n_features), got shape {X.shape}")
        if y.ndim != 1 or y.shape[0] != X.shape[0]:
            raise ValueError(
                f"y must be 1-D with one value per row of X ({X.shape[0]}), got shape "
                f"{y.shape}"
            )
        if X.shape[0] < 2:
            raise ValueError("a GP needs at least 2 training samples")
        if not (np.isfinite(X).all() and np.isfinite(y).all()):
            raise ValueError("X and y must be finite; remove NaN/inf samples first")
        return X, y

    # ------------------------------------------------------------ linear algebra
    def _factor(self, K: np.ndarray) -> tuple[np.ndarray, float]:
        """Lower Cholesky factor of K with the jitter policy; returns (L, jitter)."""
        try:
            return cholesky_lower(K), 0.0
        except np.linalg.LinAlgError:
            pass
        if self.jitter:
            scale = float(np.mean(np.diag(K)))
            for eps in JITTER_STEPS:
                try:
                    Kj = K + (eps * scale) * np.eye(K.shape[0])
                    return cholesky_lower(Kj), eps * scale
                except np.linalg.LinAlgError:
                    continue
        raise CholeskyError(
            "kernel matrix is not positive definite"
            + (f" even with jitter up to {JITTER_STEPS[-1]:g} x mean diagonal" if self.jitter else " (jitter disabled)")
            + "; likely duplicated or near-identical inputs with sigma_n near zero: "
            "raise sigma_n (or its lower bound sigma_n_bounds), remove duplicate "
            "samples, or enable jitter=True"
        )

    def _objective(self, log_params: np.ndarray, Xs: np.ndarray, ys: np.ndarray,
                   objective: str, eval_gradient: bool, diff2: np.ndarray | None = None):
        """Objective value [and gradient w.r.t. the log hyperparameters], standardised units
        (``learning.gp.objective``)."""
        return objective_value(log_params, Xs, ys, objective, eval_gradient, diff2, self._factor)

    # --------------------------------------------------------------------- fit
    def fit(self, X, y) -> "GaussianProcess":
        """Fit to inputs ``X`` (n, d) (feature units) and targets ``y`` (n,) (N m).

        Standardises X and y, optimises the log hyperparameters (unless
        ``optimizer=None``) and factorises the kernel matrix. Returns self.
        """
        X, y, scalers, hp, (self.log_bounds_, self.n_evals_, self.converged_) = self._optimise(X, y)
        self._set_state(X, y, *scalers, hp)
        return self

    def fitted_hyperparameters(self, X, y) -> tuple[Hyperparameters, np.ndarray, float]:
        """(``hyperparameters_``, ``x_scale_``, ``y_scale_``) that ``fit(X, y)`` would store, without
        factorising the kernel matrix at them (what ``leave_out.fit_on_subset`` carries over)."""
        _, _, (_, x_scale, _, y_scale), hp, _ = self._optimise(X, y)
        return hp, x_scale, y_scale

    def _optimise(self, X, y):
        """(X, y, scalers (x_mean, x_scale, y_mean, y_scale), Hyperparameters, (log bounds,
        evaluations, converged)) of ``fit``: the standardisation and the optimiser."""
        X, y = self._validate_xy(X, y)
        if self.objective not in ("marginal", "loo"):
            raise ValueError(f"objective must be 'marginal' or 'loo', got {self.objective!r}")
        if self.optimizer not in (None, "L-BFGS-B"):
            raise ValueError(f"optimizer must be 'L-BFGS-B' or None, got {self.optimizer!r}")
        names = self._resolve_feature_names(X.shape[1])
        x_mean = X.mean(axis=0)
        x_scale = X.std(axis=0)
        x_scale[x_scale <= 0] = 1.0
        y_mean = float(y.mean())
        y_scale = float(y.std())
        if y_scale <= 0:
            y_scale = 1.0
        log_bounds = self._resolve_bounds(names)
        p0 = self._initial_hyperparameters(names).to_log_params()
        n_evals, converged, best = 0, True, p0
        if self.optimizer is not None:
            Xs = (X - x_mean) / x_scale
            ys = (y - y_mean) / y_scale
            starts = [np.clip(p0, log_bounds[:, 0], log_bounds[:, 1])]
            rng = np.random.default_rng(self.random_state) if int(self.n_restarts) > 0 else None
            for _ in range(int(self.n_restarts)):
                starts.append(rng.uniform(log_bounds[:, 0], log_bounds[:, 1]))
            best, best_val = None, -np.inf
            diff2 = pairwise_sq_diffs(Xs)
            if self.objective == "marginal":  # the same numbers, each pair's kernel once (learning.gp.packed)
                evaluate = lambda p: marginal_packed(p, ys, diff2, self._factor)  # noqa: E731
            else:
                evaluate = lambda p: self._objective(p, Xs, ys, self.objective, True, diff2)  # noqa: E731

            def neg(p):
                try:
                    v, g = evaluate(p)
                except CholeskyError:
                    return 1e25, np.zeros_like(p)
                return -v, -g

            for s in starts:
                res = minimize_lbfgsb(neg, s, log_bounds, int(self.max_iter))  # = scipy's L-BFGS-B
                n_evals += int(res.nfev)
                if -res.fun > best_val:
                    best, best_val, converged = res.x, -res.fun, bool(res.success)
        hp = Hyperparameters.from_log_params(np.asarray(best, float), names)
        return X, y, (x_mean, x_scale, y_mean, y_scale), hp, (log_bounds, n_evals, converged)

    @classmethod
    def from_state(cls, X_train, y_train, *, x_mean, x_scale, y_mean: float, y_scale: float,
                   hyperparameters: Hyperparameters, objective: str = "marginal",
                   jitter: bool = True) -> "GaussianProcess":
        """A fitted GP from stored state, without optimisation (e.g. a model file).

        ``X_train`` (n, d) in feature units and ``y_train`` (n,) in N m; the scalers
        ``x_mean``, ``x_scale`` (d,) in feature units and ``y_mean``, ``y_scale`` in
        N m; ``hyperparameters`` in the standardised units those scalers define (its
        feature names become ``feature_names_``). The kernel matrix is refactorised,
        so the GP predicts as the one the state was taken from, up to rounding.
        """
        hp = hyperparameters
        if not isinstance(hp, Hyperparameters):
            raise TypeError(f"hyperparameters must be a learning.Hyperparameters, got "
                            f"{type(hp).__name__}; build one with Hyperparameters.from_log_params")
        gp = cls(**hp.as_kwargs(), objective=objective, optimizer=None, jitter=jitter,
                 feature_names=hp.feature_names)
        X, y = cls._validate_xy(X_train, y_train)
        d = X.shape[1]
        xm, xs = np.asarray(x_mean, dtype=float), np.asarray(x_scale, dtype=float)
        if hp.n_features != d or xm.shape != (d,) or xs.shape != (d,):
            raise ValueError(
                f"X_train has {d} columns but hyperparameters have {hp.n_features} length "
                f"scales, x_mean shape {xm.shape}, x_scale shape {xs.shape}; pass one per column")
        if not (np.all(xs > 0) and float(y_scale) > 0):
            raise ValueError("x_scale and y_scale must be positive (a constant column has scale 1)")
        gp._set_state(X, y, xm, xs, y_mean, y_scale, hp)
        return gp

    def _set_state(self, X, y, x_mean, x_scale, y_mean, y_scale, hp: Hyperparameters) -> None:
        """Store training data, scalers, hyperparameters and the factorisation."""
        d = X.shape[1]
        self.X_train_ = np.array(X, dtype=float)
        self.y_train_ = np.array(y, dtype=float)
        self.x_mean_ = np.array(x_mean, dtype=float)
        self.x_scale_ = np.array(x_scale, dtype=float)
        self.y_mean_, self.y_scale_ = float(y_mean), float(y_scale)
        self.feature_names_, self.n_features_in_ = hp.feature_names, d
        self.hyperparameters_ = hp
        self.log_params_ = hp.to_log_params()
        self.lengthscale_, self.sigma_y_, self.sigma_n_ = hp.lengthscale, hp.sigma_y, hp.sigma_n
        self._Xs = (self.X_train_ - self.x_mean_) / self.x_scale_
        self._ys = (self.y_train_ - self.y_mean_) / self.y_scale_
        self._set_factorisation(d)

    def _set_factorisation(self, d: int) -> None:
        """Cholesky factor, alpha = K^-1 y and the predict_one buffers."""
        def gram():
            K = se_ard_self(self._Xs, self.lengthscale_, self.sigma_y_)
            K.flat[:: K.shape[0] + 1] += self.sigma_n_ ** 2
            return K
        if self._Xs.shape[0] <= IN_PLACE_ABOVE:
            try:  # K' = K is Fortran-ordered: its lower factor in place, the same numbers as from a copy
                self.L_, self.jitter_ = cholesky_lower(gram().T, overwrite=True), 0.0
            except np.linalg.LinAlgError:  # the attempt spoiled its K: the jitter policy on a new one
                self.L_, self.jitter_ = self._factor(gram())
        else:
            try:  # upper factor of K' = K in place (K' is Fortran-ordered): L = U'
                self.L_, self.jitter_ = cholesky(gram().T, lower=False, check_finite=False,
                                                 overwrite_a=True).T, 0.0
            except np.linalg.LinAlgError:  # the attempt spoiled its K: the jitter policy on a new one
                self.L_, self.jitter_ = self._factor(gram())
        self.alpha_ = cho_solve_lower(self.L_, self._ys)
        self._Kinv = None
        self._A_aug = None  # predict_one's buffers: made at its first call (the SEM's GPs never use them)

    def _predict_one_buffers(self) -> None:
        """predict_one precomputation: exponent a_i.b - |a_i|^2/2 - |b|^2/2 as one mat-vec with
        A_aug = [a_i, -|a_i|^2/2, 1], b_aug = [b, 1, -|b|^2/2]."""
        d = self._d = self._Xs.shape[1]
        A = self._Xs / self.lengthscale_
        self._w1, self._p_inv = self.alpha_ * self.sigma_y_ ** 2, 1.0 / (self.x_scale_ * self.lengthscale_)
        self._b = np.zeros(d + 2)
        self._b[d] = 1.0
        self._b_head = self._b[:d]
        self._e = np.empty(A.shape[0])
        self._A_aug = np.ascontiguousarray(
            np.column_stack([A, -0.5 * np.sum(A * A, axis=1), np.ones(A.shape[0])]))

    def _check_fitted(self) -> None:
        if not hasattr(self, "alpha_"):
            raise ValueError("this GaussianProcess is not fitted yet; call fit(X, y) first")

    def _scale_x(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        if X.ndim == 1:
            X = X[None, :]
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            raise ValueError(
                f"X must have shape (n, {self.n_features_in_}) (features "
                f"{list(self.feature_names_)}), got {X.shape}"
            )
        return (X - self.x_mean_) / self.x_scale_

    # ----------------------------------------------------------------- predict
    def predict(self, X, return_var: bool = False, include_noise: bool = False):
        """Posterior mean (N m) at ``X`` (n, d); with ``return_var=True`` the tuple
        (mean, variance (N m^2)) (R&W eq. 2.25-2.26).

        ``include_noise=True`` adds sigma_n^2 to the variance: the predictive
        variance of a new measurement rather than of the latent function.
        """
        self._check_fitted()
        Zs = self._scale_x(X)
        Ks = se_ard(self._Xs, Zs, self.lengthscale_, self.sigma_y_)  # (n, q)
        mean = self.y_mean_ + self.y_scale_ * (Ks.T @ self.alpha_)
        if not return_var:
            return mean
        V = solve_triangular(self.L_, Ks, lower=True, check_finite=False)
        var = self.sigma_y_ ** 2 - np.sum(V * V, axis=0)
        var = np.maximum(var, 0.0)
        if include_noise:
            var = var + self.sigma_n_ ** 2
        return mean, var * self.y_scale_ ** 2

    def predict_one(self, x) -> float:
        """Posterior mean (N m) at one input ``x`` (d,), fast path (no variance).

        Uses the precomputed weights alpha and pre-scaled training inputs with
        preallocated buffers (not thread-safe).
        """
        if self._A_aug is None:
            self._predict_one_buffers()
        b = self._b
        np.subtract(x, self.x_mean_, out=self._b_head)
        np.multiply(self._b_head, self._p_inv, out=self._b_head)
        b[self._d + 1] = -0.5 * float(np.dot(self._b_head, self._b_head))
        e = self._e
        np.dot(self._A_aug, b, out=e)
        np.exp(e, out=e)
        return self.y_mean_ + self.y_scale_ * float(np.dot(e, self._w1))

    def precision_matrix(self) -> np.ndarray:
        """K^-1 of the training set, standardised output units (cached)."""
        self._check_fitted()
        if self._Kinv is None:
            self._Kinv = inverse_from_cholesky(self.L_)
        return self._Kinv

    def predict_excluding(self, X, exclude, include_noise: bool = True):
        """Mean (N m) and variance (N m^2) at each row of ``X`` from the training set
        without the training indices in the matching row of ``exclude``.

        ``exclude`` is an int array (q, w), padded with -1. From one factorisation:
        with P = K^-1, u = P k(X_train, x) and S the excluded set, the GP on the
        remaining points R has K_RR^-1 = P_RR - P_RS P_SS^-1 P_SR (block inverse),
        hence mean = k^T alpha - u_S^T P_SS^-1 alpha_S and
        var = sigma_y^2 - k^T u + u_S^T P_SS^-1 u_S (+ sigma_n^2).
        With S = {i} and x = x_i this is R&W eq. 5.12.
        """
        self._check_fitted()
        return predict_excluding(self, X, exclude, include_noise)

    def loo_mean_var(self):
        """Closed-form leave-one-out predictive mean (N m) and variance (N m^2) of
        each training target (R&W eq. 5.12), from one factorisation."""
        self._check_fitted()
        kd = np.diag(self.precision_matrix())
        mu = self._ys - self.alpha_ / kd
        return self.y_mean_ + self.y_scale_ * mu, self.y_scale_ ** 2 / kd

    def log_marginal_likelihood(self, theta=None, eval_gradient: bool = False):
        """Log marginal likelihood (R&W eq. 5.8) in standardised output units.

        ``theta`` are log hyperparameters [log l_1..log l_d, log sigma_y, log sigma_n]
        (standardised units); None uses the fitted ones. With ``eval_gradient`` also
        returns the gradient w.r.t. theta (R&W eq. 5.9).
        """
        self._check_fitted()
        p = self.log_params_ if theta is None else np.asarray(theta, dtype=float)
        return self._objective(p, self._Xs, self._ys, "marginal", eval_gradient)

    def loo_log_likelihood(self, theta=None, eval_gradient: bool = False):
        """Leave-one-out predictive log likelihood (R&W eq. 5.10-5.11, gradient eq.
        5.13) in standardised output units; ``theta`` as in log_marginal_likelihood."""
        self._check_fitted()
        p = self.log_params_ if theta is None else np.asarray(theta, dtype=float)
        return self._objective(p, self._Xs, self._ys, "loo", eval_gradient)

    # ------------------------------------------------------------- reporting
    def hyperparameters(self) -> dict:
        """Fitted hyperparameters in standardised and physical units (``learning.gp.hyperparameters.summary``)."""
        self._check_fitted()
        return hyperparameter_summary(self)

    # ------------------------------------------------------------ expansions
    def branch_average_expansion(self, speed: float) -> PositionExpansion:
        """Mean of the +-``speed`` (rad/s) motion branches as a function of theta
        (``learning.expansions.branch_average_expansion``)."""
        self._check_fitted()
        return branch_average_expansion(self, speed)

    def branch_speed(self) -> float:
        """Median |theta_dot| of the training inputs (rad/s): where the data's branches lie."""
        self._check_fitted()
        return branch_speed(self)

    def position_expansion(self, position_index: int = 0, at=None) -> PositionExpansion:
        """The mean at x = (theta, others) as a 1-D SE expansion in theta, ``at`` the
        other features in physical units (``learning.expansions.position_expansion``)."""
        self._check_fitted()
        return position_expansion(self, position_index, at)
