"""Baselines for perturbation separation on the same data (docs/design.md section 1, C1).

Each baseline's GP is fitted as ``DisturbanceSEM``'s final GP: hyperparameters on at
most ``HYPER_MAX_SAMPLES`` samples (a seeded subset), factorised on all; leave-window-out
residuals above ``leave_out.EXACT_MAX_SAMPLES`` come from the projected process.

* ``SingleGPBaseline``: one GP on all samples, no perturbed mode (labels all 0);
  comparing its held-out error with the separated model's says what separation buys.
* ``ResidualThresholdBaseline``: one GP on all samples; a sample is flagged perturbed
  when its leave-window-out residual exceeds ``c`` robust standard deviations
  (``learning.robust.robust_scale`` of the residuals); the returned GP is refitted on the kept samples.
* ``StudentTGPBaseline``: a robust GP, Student-t noise written as a scale mixture of
  Gaussians, y_i = f(x_i) + e_i, e_i ~ N(0, s^2 / w_i), w_i ~ Gamma(nu/2, nu/2);
  EM on the per-sample precisions w_i with the kernel held at a Gaussian fit's
  hyperparameters (Tipping and Lawrence 2005, "Variational inference for Student-t
  models", Neurocomputing 69; one of the approximations Jylanki, Vanhatalo and
  Vehtari 2011, "Robust Gaussian process regression with a Student-t likelihood",
  JMLR 12, compare; Rasmussen and Williams 2006, sec. 9.3, for the model).

* ``OracleBaseline``: the classifier told the true nominal set (issue 18), the ceiling
  of the SEM's model class on the data: the nominal GP fitted on the truly unperturbed
  samples, leave-window-out emissions, sigma_d by the full Gaussian likelihood of the
  truly perturbed samples' residuals, and the exact posterior marginals P(perturbed)
  of the sticky two-state chain by forward-backward (Rabiner 1989) instead of sampling.

Every baseline has ``labels_`` (0/1) and ``score_`` (one real number per sample,
larger = more likely perturbed) so that ROC curves can be drawn (learning/roc.py).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from scipy.linalg import cho_factor, cho_solve

from .gp.regressor import GaussianProcess
from .gp.kernels import se_ard
from .sem.disturbance import fit_sigma_d
from .gp.leave_out import HYPER_MAX_SAMPLES as SEM_HYPER_MAX_SAMPLES
from .gp.leave_out import fit_on_subset, leave_window_out
from .sem.mean_model import STANDSTILL_SPEED, standstill_mask
from .robust import robust_scale
from .sem.engine import gauss_loglik

__all__ = ["SingleGPBaseline", "ResidualThresholdBaseline", "StudentTGPBaseline", "OracleBaseline",
           "sticky_marginals"]


#: Above this many samples a baseline's GP hyperparameters are optimised on a seeded
#: random subset of this many and the GP is then factorised on all samples, as the
#: final GP of ``DisturbanceSEM`` (``leave_out.FINAL_MAX_SAMPLES``,
#: ``leave_out.fit_on_subset``); at or below it nothing changes.
HYPER_MAX_SAMPLES = 400
#: The SEM's default sigma_n floor (standardised; ``DisturbanceSEM.sigma_n_floor``), for the oracle.
SIGMA_N_FLOOR = 0.02


def _gp_on_all(X, y, gp_options, feature_names, max_samples: int = HYPER_MAX_SAMPLES):
    """(X, y) as float arrays and one GP (``gp_options``, default feature names) fitted
    on all of them (hyperparameters on at most ``max_samples``, subset seeded 0)."""
    X, y = np.asarray(X, dtype=float), np.asarray(y, dtype=float)
    opts = dict(gp_options or {})
    opts.setdefault("feature_names", feature_names)

    def make(start, optimise):
        kw = dict(opts)
        if start is not None:
            kw.update(start.as_kwargs())
        if not optimise:
            kw["optimizer"] = None
        return GaussianProcess(**kw)
    return X, y, fit_on_subset(make, X, y, None, True, max_samples, np.random.default_rng(0))


class SingleGPBaseline:
    """One GP on all samples; ``labels_`` all 0 (nothing separated); ``score_`` the
    in-sample |residual| (N m), what one GP alone has to offer as a detector."""

    def __init__(self, *, feature_names: Sequence[str] | None = None,
                 gp_options: dict | None = None) -> None:
        self.feature_names = feature_names
        self.gp_options = gp_options

    def fit(self, X, y) -> "SingleGPBaseline":
        """Fit one GP to ``X`` (n, d), ``y`` = tau (n,) (N m). Returns self."""
        X, y, self.gp_ = _gp_on_all(X, y, self.gp_options, self.feature_names)
        n = y.shape[0]
        self.labels_ = np.zeros(n, dtype=np.int8)
        self.membership_ = np.zeros(n)
        self.score_ = np.abs(y - self.gp_.predict(X))
        return self


class ResidualThresholdBaseline:
    """Flag |leave-window-out residual| > c x robust sigma as perturbed.

    Parameters
    ----------
    c : float
        Threshold in robust standard deviations (default 2.5).
    window : int
        Leave-window-out half width in samples (as in ``DisturbanceSEM``).
    """

    def __init__(self, *, c: float = 2.5, window: int = 5,
                 feature_names: Sequence[str] | None = None,
                 gp_options: dict | None = None) -> None:
        self.c = c
        self.window = window
        self.feature_names = feature_names
        self.gp_options = gp_options

    def fit(self, X, y) -> "ResidualThresholdBaseline":
        """Fit to time-ordered ``X`` (n, d) and ``y`` = tau (n,) (N m). Returns self.

        Attributes: ``labels_``, ``residuals_`` (N m), ``sigma_`` (N m, robust std of
        the residuals), ``gp_`` (GP on kept samples); the GP on all samples is not
        kept (it is ``SingleGPBaseline``'s, and n x n at n in the thousands).
        """
        if not float(self.c) > 0:
            raise ValueError(f"c must be positive (robust sigmas), got {self.c!r}")
        X, y, gp_all = _gp_on_all(X, y, self.gp_options, self.feature_names)
        n = y.shape[0]
        mu, _ = leave_window_out(gp_all, X, np.ones(n, dtype=bool), int(self.window))
        del gp_all  # n x n: freed before the kept samples' GP is built
        r = y - mu
        sigma = robust_scale(r)
        labels = (np.abs(r - np.median(r)) > float(self.c) * sigma).astype(np.int8)
        keep = labels == 0
        self.gp_ = _gp_on_all(X[keep], y[keep], self.gp_options, self.feature_names)[2]
        self.labels_ = labels
        self.membership_ = labels.astype(float)
        self.residuals_ = r
        self.sigma_ = sigma
        self.score_ = np.abs(r - np.median(r)) / sigma
        return self


class StudentTGPBaseline:
    """Robust GP regression with a Student-t likelihood, EM on per-sample noise scales.

    The kernel (length scales, sigma_y) comes from a Gaussian GP fitted to all
    samples; EM then alternates the posterior of f given noise variances s^2 / w_i
    (R&W eqs. 2.25-2.26 with a diagonal noise) and the expected precisions
    w_i = (nu + 1) / (nu + E_i / s^2), E_i = (y_i - m_i)^2 + v_i, with the scale
    s^2 = mean(w_i E_i).  A sample with a small w_i is one the fit does not trust.

    Parameters
    ----------
    nu : float
        Degrees of freedom of the Student-t (default 4: heavy tails, finite variance).
    c : float
        A sample is labelled perturbed when E_i / s^2 > c^2 (default 2.5, as the
        residual threshold's robust sigmas).
    n_iter : int
        EM iterations at most; stops when max |dw| < 1e-6.

    Attributes after ``fit``: ``weights_`` w_i (-), ``mean_`` posterior mean at the
    samples (N m), ``scale_`` s (N m), ``score_`` E_i / s^2 (-), ``labels_``,
    ``gp_`` the Gaussian GP whose kernel was used, ``n_iter_``.
    """

    def __init__(self, *, nu: float = 4.0, c: float = 2.5, n_iter: int = 50,
                 feature_names: Sequence[str] | None = None, gp_options: dict | None = None) -> None:
        self.nu, self.c, self.n_iter = nu, c, n_iter
        self.feature_names = feature_names
        self.gp_options = gp_options

    def fit(self, X, y) -> "StudentTGPBaseline":
        """Fit to ``X`` (n, d) and ``y`` = tau (n,) (N m). Returns self."""
        if not (float(self.nu) > 0 and float(self.c) > 0 and int(self.n_iter) >= 1):
            raise ValueError(f"need nu > 0, c > 0, n_iter >= 1; got {self.nu!r}, {self.c!r}, {self.n_iter!r}")
        X, y, gp = _gp_on_all(X, y, self.gp_options, self.feature_names)
        Z = gp._scale_x(X)
        ys = (y - gp.y_mean_) / gp.y_scale_
        Kf = se_ard(Z, Z, gp.lengthscale_, gp.sigma_y_)
        nu, n = float(self.nu), len(ys)
        w, s2 = np.ones(n), float(gp.sigma_n_) ** 2
        for it in range(int(self.n_iter)):
            m, v = _posterior_diag(Kf, ys, s2 / w)
            E = (ys - m) ** 2 + v
            w_new = (nu + 1.0) / (nu + E / s2)
            s2 = max(float(np.mean(w_new * E)), 1e-12)
            done = np.max(np.abs(w_new - w)) < 1e-6
            w = w_new
            if done:
                break
        m, v = _posterior_diag(Kf, ys, s2 / w)
        E = (ys - m) ** 2 + v
        self.gp_, self.weights_, self.n_iter_ = gp, w, it + 1
        self.mean_ = gp.y_mean_ + gp.y_scale_ * m
        self.scale_ = float(np.sqrt(s2)) * gp.y_scale_
        self.score_ = E / s2
        self.labels_ = (self.score_ > float(self.c) ** 2).astype(np.int8)
        self.membership_ = self.labels_.astype(float)
        return self


def _posterior_diag(Kf: np.ndarray, y: np.ndarray, noise_var: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Posterior mean and marginal variance of f at the training inputs with a
    diagonal noise covariance (standardised units): m = Kf (Kf + D)^-1 y,
    v = diag(Kf - Kf (Kf + D)^-1 Kf)."""
    A = Kf + np.diag(noise_var)
    c = cho_factor(A, lower=True, check_finite=False)
    m = Kf @ cho_solve(c, y, check_finite=False)
    v = np.diag(Kf) - np.sum(Kf * cho_solve(c, Kf, check_finite=False), axis=0)
    return m, np.maximum(v, 0.0)


def sticky_marginals(ll: np.ndarray, pi: float) -> np.ndarray:
    """Posterior marginals p(w_t = k | tau) (n, K) of the sticky K-state chain (stay ``pi``,
    p(w_0) = 1/K) under emissions ``ll`` (n, K) log p(tau_t | w_t = k): scaled forward-
    backward (Rabiner 1989, eqs. 18-27)."""
    ll = np.asarray(ll, dtype=float)
    n, K = ll.shape
    A = np.full((K, K), (1.0 - pi) / (K - 1)) + (pi - (1.0 - pi) / (K - 1)) * np.eye(K)
    e = np.exp(ll - ll.max(axis=1, keepdims=True))
    a, b = np.empty((n, K)), np.ones((n, K))
    a[0] = e[0] / K
    a[0] /= a[0].sum()
    for t in range(1, n):
        a[t] = e[t] * (a[t - 1] @ A)
        a[t] /= a[t].sum()
    for t in range(n - 2, -1, -1):
        b[t] = A @ (e[t + 1] * b[t + 1])
        b[t] /= b[t].sum()
    g = a * b
    return g / g.sum(axis=1, keepdims=True)


class OracleBaseline:
    """The SEM's model told the truth: ``fit(X, y, label)`` with the ground-truth labels
    (0 unperturbed, 1 perturbed, -1 ambiguous).

    The nominal GP is fitted on the label-0 samples (hyperparameters on at most
    ``HYPER_MAX_SAMPLES``), every sample's residual and variance come from it without the
    nominal samples within +-``window`` (``leave_out.leave_window_out``), sigma_d (N m)
    maximises sum log N(r_t; 0, var_t + sigma_d^2) over the label-1 samples, and
    ``membership_`` is the exact marginal P(perturbed) of the sticky chain with stay ``pi``
    (``sticky_marginals``). ``score_`` = ``membership_``, ``labels_`` = membership > 1/2.
    Samples below ``standstill_speed`` (rad/s) carry no label evidence and are not in the
    GP, as in ``DisturbanceSEM`` (the same model class; None: every sample counts); the GP
    is fitted as the SEM's chains fit theirs: hyperparameters on a seeded subset of at most
    ``hyper_max_samples`` (``leave_out.HYPER_MAX_SAMPLES``), sigma_n >= 0.02 std(tau).
    """

    def __init__(self, *, window: int = 5, pi: float = 0.95, feature_names: Sequence[str] | None = None,
                 gp_options: dict | None = None, standstill_speed: float | None = STANDSTILL_SPEED,
                 hyper_max_samples: int = SEM_HYPER_MAX_SAMPLES) -> None:
        self.window, self.pi, self.standstill_speed = window, pi, standstill_speed
        self.hyper_max_samples = hyper_max_samples
        self.feature_names = feature_names
        self.gp_options = gp_options

    def fit(self, X, y, label) -> "OracleBaseline":
        """Fit to time-ordered ``X`` (n, d), ``y`` = tau (n,) (N m) and the true ``label`` (n,). Returns self."""
        label = np.asarray(label, dtype=float)
        X, y = np.asarray(X, dtype=float), np.asarray(y, dtype=float)
        if label.shape != y.shape or not np.any(label == 0) or not np.any(label == 1):
            raise ValueError("the oracle needs the ground-truth label (n,) with unperturbed (0) and perturbed (1) "
                             "samples; a dataset without 'label' has no oracle")
        if not 0.5 < float(self.pi) < 1.0:
            raise ValueError(f"pi must lie in (0.5, 1), got {self.pi!r}")
        names = list(self.feature_names or ())
        moving = standstill_mask(X[:, names.index("theta_dot") if "theta_dot" in names else 1], self.standstill_speed)
        nominal = (label == 0) & moving
        opts = dict(self.gp_options or {})
        opts.setdefault("sigma_n_bounds", (SIGMA_N_FLOOR, 10.0))
        _, _, gp = _gp_on_all(X[nominal], y[nominal], opts, self.feature_names, int(self.hyper_max_samples))
        mu, var = leave_window_out(gp, X, nominal, int(self.window))
        var = np.where(moving, var, np.inf)  # standstill: no say in the label, as in the SEM
        r = np.where(moving, y - mu, 0.0)
        pert = (label == 1) & moving
        y_sd = max(float(np.std(y)), 1e-12)
        sd = fit_sigma_d(r[pert], var[pert], (1e-4 * y_sd, 10.0 * y_sd), y_sd)
        ll = np.zeros((y.shape[0], 2))
        ll[moving] = np.column_stack([gauss_loglik(r[moving], var[moving]),
                                      gauss_loglik(r[moving], var[moving] + sd * sd)])
        self.gp_, self.sigma_d_, self.residuals_ = gp, float(sd), r
        self.membership_ = sticky_marginals(ll, float(self.pi))[:, 1]
        self.score_ = self.membership_
        self.labels_ = (self.membership_ > 0.5).astype(np.int8)
        return self
