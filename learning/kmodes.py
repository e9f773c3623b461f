"""K dynamic modes, one Gaussian process each: stochastic EM (paper Sec. IV).

Model (paper Sec. IV-A). The load switches between K dynamic modes,
tau = f_k(theta_ddot, theta_dot, theta), k = 1..K. Each sample t has a latent label
w_t and (paper Sec. IV-A, eqs. (8)-(9))

    p(tau_t | x_t, w_t = k, Theta) = GP(x_t, D_k, Theta_k) = N(mu_t^k, Sigma_t^k)

where D_k = {(tau_t, x_t) : w_t = k} is the partition of mode k and Theta_k that
mode's kernel hyperparameters. The labels follow the time prior of Sec. IV-B,
generalised to K modes so that each row of the transition matrix sums to one:

    p(w_t | w_{t-1}) = pi             if w_t = w_{t-1}
                       (1 - pi)/(K-1) otherwise,          p(w_0) = 1/K,

(for K = 2 this is the paper's pi / 1 - pi). ``pi`` must exceed 1/K so that staying
is more likely than any particular switch.

Algorithm: Stochastic EM (paper Sec. IV-A, Celeux & Diebolt 1992), alternating

* a label draw w^(n) ~ q(w | D, Theta^(n)) (paper Sec. IV-A, eq. (11)). Instead of
  the single-site Gibbs sweep of paper Sec. IV-B, eq. (15), the whole sequence is drawn by
  forward filtering, backward sampling (``ffbs_k_state``) with the emissions held
  fixed for the sweep, which is an exact draw from the chain posterior under those
  emissions;
* a per-mode refit (paper Sec. IV-C, eq. (19)): each mode's GP is refitted on the
  partition D_k induced by w^(n). During the first ``hyper_refit_iters`` iterations
  (default ``burn_in``) its hyperparameters maximise the log marginal likelihood of
  D_k (R&W eq. 5.8, warm-started from the previous iteration; the paper's Sec. IV-C
  uses the leave-one-out likelihood, available via ``gp_options={"objective":
  "loo"}``); afterwards they are kept and the GP is only refactorised on the new
  partition.

Emissions by leave-window-out (as ``learning.multimodal``): the emission of sample t
under mode k is the predictive density (noise included) of the mode-k GP using only
the mode-k samples outside t - window .. t + window. For a sample currently in mode k
this excludes itself and its temporal neighbours (otherwise a block predicts itself);
for a sample not in mode k it is the ordinary posterior of mode k's GP (its training
set does not contain t). ``exclude_all=True`` applies the window exclusion to every
sample instead (as ``DisturbanceSEM`` does for its single GP). All windows come from
one factorisation per mode (``GaussianProcess.predict_excluding``, block inverse).

Difference from the disturbance model (``learning.multimodal.DisturbanceSEM``, paper
Sec. V): there both modes share ONE GP (the nominal one, fitted on the nominal
samples) and the perturbed mode only adds an i.i.d. variance Sigma_d =
sigma_d^2 to it (paper Sec. V, eq. (22)); here every mode has its OWN independent GP
with its own hyperparameters and its own partition, so the modes may differ in any
smooth function of the state (e.g. a payload change: different mass and inertia).

Implementation choices, stated:

* Initialisation (``init="both"``, default): two chains, kept is the one with the
  higher mean complete-data log likelihood log p(tau, w | Theta) over its post-burn-in
  iterations (no ground truth used).
  (1) "residual": one GP on all samples; its leave-window-out residuals are split by
  a deterministic 1-D k-means (Lloyd iterations from K quantile centres). This works
  when the modes' residuals keep their sign over the visited states (payload change
  with sin(theta) of one sign), but not when the residual changes sign with the
  state (gravity difference on a sweep through theta = 0): then it mixes the modes
  into partitions that a GP can still fit, a fixed point SEM does not leave
  (recoveries measured for both starts: docs/learning.md).
  (2) "linear": labels of a sticky mixture of K linear regressions on [1, z]
  (standardised inputs) fitted by the same SEM loop (OLS per mode, FFBS labels),
  best of 8 seeded random-segment starts; a linear model cannot fit those wrong
  partitions.
  A residual cluster smaller than ``min_mode_samples`` falls back to equal-count
  residual quantiles. ``n_restarts`` adds chains from random time segments.
* A mode whose partition drops below ``min_mode_samples`` keeps its previous GP
  (fitted on its previous partition; its window exclusions refer to that set).
* Label switching: after fitting, modes are ordered by ascending mean of y over the
  final partition (mean of the GP's training targets for an empty mode); labels_,
  membership_, gps_ and the labels/counts in trace_ all use that order.
* Final labels are the argmax of ``membership_`` (post-burn-in label frequencies);
  the returned GPs are refitted on that final partition (warm-started optimisation).
* Samples are assumed consecutive in time at a uniform rate (prior and window are in
  samples). No subsampling for the hyperparameter fits (n of a few hundred).
"""
from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.special import logsumexp

from .gp import GaussianProcess
from .hyperparameters import Hyperparameters
from .multimodal import window_exclusions

try:  # optional, installed with scikit-learn
    from threadpoolctl import threadpool_limits as _threadpool_limits
except ImportError:  # pragma: no cover
    _threadpool_limits = None

__all__ = ["MultimodalSEM", "ffbs_k_state"]

_LOG_2PI = math.log(2.0 * math.pi)
#: Initialisations: residual k-means, sticky linear-regression mixture, or one chain each.
INITS = ("residual", "linear", "both")


def _log_transition(n_modes: int, pi: float) -> np.ndarray:
    """(K, K) log transition matrix of the sticky prior (paper Sec. IV-B, K modes)."""
    K = int(n_modes)
    A = np.full((K, K), math.log1p(-pi) - math.log(K - 1))
    A[np.diag_indices(K)] = math.log(pi)
    return A


def _check_pi(pi: float, K: int) -> float:
    pi = float(pi)
    if not (1.0 / K < pi < 1.0):
        raise ValueError(
            f"pi must lie in (1/K, 1) = ({1.0 / K:.4g}, 1) for K={K} modes, got {pi!r}; "
            "it is the probability of staying in the same mode from one sample to the "
            "next (0.95 suits 20 Hz data)"
        )
    return pi


def ffbs_k_state(loglik, pi: float, rng, return_logZ: bool = False, size: int | None = None):
    """Draw labels w (n,) in 0..K-1 from p(w | emissions) of the K-state sticky chain.

    ``loglik`` (n, K): log p(tau_t | w_t = k). Prior: p(w_0) = 1/K, p(w_t | w_{t-1}) =
    pi if equal else (1 - pi)/(K - 1) (paper Sec. IV-B generalised to K modes).
    Forward filtering in log space, log a_t(k) = loglik[t, k] + logsumexp_j(log
    a_{t-1}(j) + log A[j, k]), then backward sampling w_t ~ a_t(j) A[j, w_{t+1}],
    which is an exact draw from p(w | tau) under fixed emissions (paper Sec. IV-A,
    eq. (11), for fixed Theta). ``size``: number of independent draws from one forward
    pass, returned as (size, n); None gives one draw (n,). With ``return_logZ`` also
    returns log sum_w p(tau | w) p(w), the forward log normaliser.
    """
    ll = np.asarray(loglik, dtype=float)
    if ll.ndim != 2 or ll.shape[0] < 1 or ll.shape[1] < 2:
        raise ValueError(f"loglik must have shape (n >= 1, K >= 2), got {ll.shape}")
    if not np.all(np.isfinite(ll)):
        raise ValueError("loglik must be finite")
    n, K = ll.shape
    pi = _check_pi(pi, K)
    if size is not None and int(size) < 1:
        raise ValueError(f"size must be None or >= 1, got {size!r}")
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    logA = _log_transition(K, pi)
    la = np.empty((n, K))
    la[0] = ll[0] - math.log(K)
    for t in range(1, n):
        # log-sum-exp over j of (j, k) with numpy's ufunc: this runs n times per draw,
        # where scipy.special.logsumexp is over 100x slower (docs/learning.md)
        la[t] = ll[t] + np.logaddexp.reduce(la[t - 1][:, None] + logA, axis=0)
    logZ = float(logsumexp(la[-1]))
    S = 1 if size is None else int(size)
    u = rng.random((S, n))
    w = np.empty((S, n), dtype=np.int64)

    def _draw(logp, ut):  # logp (S, K): one categorical draw per row
        p = np.exp(logp - logp.max(axis=1, keepdims=True))
        c = np.cumsum(p, axis=1)
        return np.minimum(np.sum(c < (ut * c[:, -1])[:, None], axis=1), K - 1)

    w[:, n - 1] = _draw(np.broadcast_to(la[n - 1], (S, K)), u[:, n - 1])
    logAT = logA.T  # logAT[k_next, j] = log A[j, k_next]
    for t in range(n - 2, -1, -1):
        w[:, t] = _draw(la[t][None, :] + logAT[w[:, t + 1]], u[:, t])
    out = w[0] if size is None else w
    if return_logZ:
        return out, logZ
    return out


def _log_prior(labels: np.ndarray, logA: np.ndarray) -> float:
    K = logA.shape[0]
    return float(-math.log(K) + np.sum(logA[labels[:-1], labels[1:]]))


def _gauss_loglik(r, var):
    return -0.5 * (_LOG_2PI + np.log(var) + r * r / var)


def _kmeans_1d(r: np.ndarray, K: int, n_iter: int = 50) -> np.ndarray:
    """Lloyd's k-means on a 1-D array from quantile centres (deterministic)."""
    c = np.quantile(r, (np.arange(K) + 0.5) / K)
    lab = np.zeros(r.shape[0], dtype=np.int64)
    for _ in range(n_iter):
        lab_new = np.argmin(np.abs(r[:, None] - c[None, :]), axis=1)
        for k in range(K):
            if np.any(lab_new == k):
                c[k] = r[lab_new == k].mean()
        if np.array_equal(lab_new, lab):
            break
        lab = lab_new
    return lab


def _random_segments(n: int, K: int, window: int, rng: np.random.Generator) -> np.ndarray:
    """Random contiguous segments of 4-16 windows, each given a mode different from
    the previous segment's (restart initialisation)."""
    lab = np.empty(n, dtype=np.int64)
    t, k = 0, int(rng.integers(0, K))
    while t < n:
        L = int(rng.integers(4 * window, 16 * window + 1))
        lab[t:t + L] = k
        t += L
        k = (k + 1 + int(rng.integers(0, K - 1))) % K
    return lab


def _linear_mixture_labels(X, y, K, pi, rng, min_mode, window, n_starts=8, n_iter=15):
    """Labels of a sticky mixture of K linear regressions tau ~ N(beta_k^T [1, z], v_k)
    (z the standardised inputs), fitted by the same SEM (OLS per mode, FFBS labels)
    from ``n_starts`` random-segment starts; the best final complete-data objective
    wins. A linear model cannot fit the "wrong" partitions a GP can (e.g. residual
    sign flipping with sin(theta)), so this start escapes that fixed point."""
    n = X.shape[0]
    sd = X.std(axis=0)
    sd[sd <= 0] = 1.0
    Phi = np.column_stack([np.ones(n), (X - X.mean(axis=0)) / sd])
    p = Phi.shape[1]
    logA = _log_transition(K, pi)
    best_obj, best = -np.inf, None
    for _ in range(int(n_starts)):
        lab = _random_segments(n, K, window, rng)
        obj = -np.inf
        for _ in range(int(n_iter)):
            ll = np.empty((n, K))
            for k in range(K):
                m = lab == k
                if np.count_nonzero(m) < p + 2:
                    m = np.ones(n, bool)
                beta = np.linalg.lstsq(Phi[m], y[m], rcond=None)[0]
                r = y - Phi @ beta
                v = max(float(np.mean(r[m] ** 2)), 1e-12 * max(float(np.var(y)), 1e-300))
                ll[:, k] = _gauss_loglik(r, v)
            obj = float(np.sum(ll[np.arange(n), lab]) + _log_prior(lab, logA))
            lab = ffbs_k_state(ll, pi, rng)
        if obj > best_obj and np.min(np.bincount(lab, minlength=K)) >= min_mode:
            best_obj, best = obj, lab.copy()
    return best


@dataclass(frozen=True)
class KModeIteration:
    """One SEM iteration of one chain.

    ``labels`` (copy) are the labels the per-mode GPs were fitted on, in the final
    mode order; ``log_likelihood`` the complete-data objective log p(tau, w | Theta)
    = sum_t log p(tau_t | w_t, Theta) + log p(w) for them; ``counts`` the number of
    samples per mode; ``hyperparameters`` per mode (lengthscale tuple, sigma_y,
    sigma_n; standardised units); ``flip_rate`` the fraction of labels the following
    draw changed.
    """

    chain: int
    iteration: int
    labels: np.ndarray
    log_likelihood: float
    counts: tuple
    hyperparameters: tuple
    flip_rate: float


class MultimodalSEM:
    """K-mode inverse-dynamics model with one GP per mode (paper Sec. IV), see module doc.

    Parameters
    ----------
    n_modes : int >= 2
        Number of dynamic modes K.
    pi : float in (1/K, 1)
        Stay probability of the time prior (paper Sec. IV-B).
    window : int >= 0
        Leave-window-out half width in samples.
    n_iter, burn_in : int
        SEM iterations and how many are discarded before ``membership_`` is averaged.
    random_state : int or numpy.random.Generator
    gp_options : dict, optional
        Extra keyword arguments of ``GaussianProcess`` (bounds, objective, ...). A
        lower bound sigma_n >= 0.02 (standardised) is used unless
        ``sigma_n_bounds`` is given (as in DisturbanceSEM).
    hyper_refit_iters : int or None
        Iterations in which hyperparameters are re-optimised (None: ``burn_in``).
    feature_names : sequence of str, optional
        Input column names (default length-scale bounds by name).
    min_mode_samples : int >= 2
        A mode with fewer samples keeps its previous GP.
    hyper_max_iter : int
        L-BFGS-B iterations per warm-started refit.
    init : "residual", "linear" or "both"
        Start chain(s): 1-D k-means on the residual of an all-data GP, the labels of
        a sticky mixture of linear regressions, or one chain from each (default).
    n_restarts : int >= 0
        Extra chains started from random time blocks (0: residual k-means only).
    exclude_all : bool
        Apply the window exclusion to every sample, not only mode members.
    blas_threads : int or None
        BLAS threads during ``fit`` (threadpoolctl; None leaves the setting).
    """

    def __init__(
        self,
        n_modes: int = 2,
        *,
        pi: float = 0.95,
        window: int = 5,
        n_iter: int = 24,
        burn_in: int = 12,
        random_state=0,
        gp_options: dict | None = None,
        hyper_refit_iters: int | None = None,
        feature_names: Sequence[str] | None = None,
        min_mode_samples: int = 10,
        hyper_max_iter: int = 15,
        init: str = "both",
        n_restarts: int = 0,
        exclude_all: bool = False,
        blas_threads: int | None = 1,
    ) -> None:
        self.n_modes = n_modes
        self.pi = pi
        self.window = window
        self.n_iter = n_iter
        self.burn_in = burn_in
        self.random_state = random_state
        self.gp_options = gp_options
        self.hyper_refit_iters = hyper_refit_iters
        self.feature_names = feature_names
        self.min_mode_samples = min_mode_samples
        self.hyper_max_iter = hyper_max_iter
        self.init = init
        self.n_restarts = n_restarts
        self.exclude_all = exclude_all
        self.blas_threads = blas_threads

    # ---------------------------------------------------------------- checks
    def _validate(self, X, y):
        K = self.n_modes
        if isinstance(K, bool) or not isinstance(K, (int, np.integer)) or K < 2:
            raise ValueError(f"n_modes must be an integer >= 2, got {K!r}")
        K = int(K)
        _check_pi(self.pi, K)
        if int(self.window) < 0:
            raise ValueError(f"window must be >= 0 samples, got {self.window!r}")
        if not (0 <= int(self.burn_in) < int(self.n_iter)):
            raise ValueError(
                f"need 0 <= burn_in < n_iter, got burn_in={self.burn_in}, n_iter={self.n_iter}"
            )
        if int(self.min_mode_samples) < 2:
            raise ValueError(f"min_mode_samples must be >= 2, got {self.min_mode_samples!r}")
        if self.init not in INITS:
            raise ValueError(f"init must be one of {INITS}, got {self.init!r}")
        if int(self.n_restarts) < 0:
            raise ValueError(f"n_restarts must be >= 0, got {self.n_restarts!r}")
        X = np.asarray(X, dtype=float)
        y = np.asarray(y, dtype=float)
        if X.ndim != 2 or y.ndim != 1 or X.shape[0] != y.shape[0]:
            raise ValueError(f"X must be (n, d) and y (n,) with the same n, got {X.shape} and {y.shape}")
        per_mode = max(int(self.min_mode_samples), 2 * (2 * int(self.window) + 1))
        if X.shape[0] < K * per_mode:
            raise ValueError(
                f"{X.shape[0]} samples are too few for n_modes={K}, window={self.window}, "
                f"min_mode_samples={self.min_mode_samples}; need at least {K * per_mode} "
                "(n_modes x max(min_mode_samples, 2 (2 window + 1)))"
            )
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(y))):
            raise ValueError("X and y must be finite; remove NaN/inf samples first")
        return X, y, K

    # ------------------------------------------------------------------ GPs
    def _fit_gp(self, X, y, start: Hyperparameters | None, optimise: bool,
                max_iter: int) -> GaussianProcess:
        """GP on (X, y) from hyperparameters ``start`` (None: the GP defaults),
        optimised when ``optimise`` else kept."""
        opts = dict(self.gp_options or {})
        opts.setdefault("feature_names", self.feature_names)
        opts.setdefault("sigma_n_bounds", (0.02, 10.0))
        if start is not None:
            opts.update(start.as_kwargs())
        opts["optimizer"] = "L-BFGS-B" if optimise else None
        opts["max_iter"] = int(max_iter)
        return GaussianProcess(**opts).fit(X, y)

    def _emissions(self, gps, masks, X, y):
        """(n, K) log emission densities, leave-window-out for mode members."""
        n = X.shape[0]
        ll = np.empty((n, len(gps)))
        w = int(self.window)
        for k, (gp, m) in enumerate(zip(gps, masks)):
            ex = window_exclusions(m, w)
            if not self.exclude_all:
                ex[~m] = -1
            mu, var = gp.predict_excluding(X, ex, include_noise=True)
            ll[:, k] = _gauss_loglik(y - mu, var)
        return ll

    # ----------------------------------------------------------------- chain
    def _run_chain(self, chain, labels, X, y, K, hyper0: Hyperparameters, rng):
        n = X.shape[0]
        logA = _log_transition(K, float(self.pi))
        minm = int(self.min_mode_samples)
        refit = int(self.burn_in if self.hyper_refit_iters is None else self.hyper_refit_iters)
        gps = [None] * K
        masks = [None] * K
        hps = [hyper0] * K  # immutable: shared until a mode is refitted
        records, counts_sum, objs = [], np.zeros((n, K)), []
        labels = labels.astype(np.int64).copy()
        for it in range(int(self.n_iter)):
            for k in range(K):
                m = labels == k
                if np.count_nonzero(m) >= minm or gps[k] is None:
                    if np.count_nonzero(m) < 2:  # cannot happen after a valid init
                        raise RuntimeError("mode without samples and without a previous GP")
                    gps[k] = self._fit_gp(X[m], y[m], hps[k], it < refit, int(self.hyper_max_iter))
                    masks[k] = m
                    hps[k] = gps[k].hyperparameters_
                # else: too few samples, keep the previous GP and its training mask
            ll = self._emissions(gps, masks, X, y)
            obj = float(np.sum(ll[np.arange(n), labels]) + _log_prior(labels, logA))
            new = ffbs_k_state(ll, float(self.pi), rng)
            records.append(dict(chain=chain, iteration=it, labels=labels.copy(),
                                log_likelihood=obj,
                                counts=np.bincount(labels, minlength=K),
                                hyper=[(tuple(float(v) for v in g.lengthscale_), g.sigma_y_, g.sigma_n_)
                                       for g in gps],
                                flip_rate=float(np.mean(new != labels))))
            if it >= int(self.burn_in):
                counts_sum[np.arange(n), new] += 1.0
                objs.append(obj)
            labels = new
        memb = counts_sum / (int(self.n_iter) - int(self.burn_in))
        return records, memb, float(np.mean(objs)), hps, gps, masks

    # ------------------------------------------------------------------- fit
    def fit(self, X, y) -> "MultimodalSEM":
        """Fit K modes to time-ordered ``X`` (n, d) (feature units) and ``y`` = tau (n,)
        (N m). Returns self.

        Fitted attributes: ``labels_`` (n,) in 0..K-1 (modes ordered by ascending mean
        of y), ``membership_`` (n, K) label frequencies of the post-burn-in draws of
        the kept chain, ``gps_`` (tuple of GaussianProcess, one per mode, fitted on the
        final partition), ``trace_`` (tuple of KModeIteration, all chains),
        ``n_modes_``, ``best_chain_``, ``chain_objectives_`` (mean post-burn-in
        objective per chain), ``mode_means_`` (mean y per mode), ``initial_gp_``.
        """
        X, y, K = self._validate(X, y)
        if self.blas_threads is not None and _threadpool_limits is not None:
            limit = _threadpool_limits(limits=int(self.blas_threads), user_api="blas")
        else:
            limit = contextlib.nullcontext()
        with limit:
            return self._fit(X, y, K)

    def _initial_labels(self, X, y, K):
        n = X.shape[0]
        gp_all = self._fit_gp(X, y, None, True, 200)
        ex = window_exclusions(np.ones(n, bool), int(self.window))
        mu, _ = gp_all.predict_excluding(X, ex, include_noise=True)
        r = y - mu
        lab = _kmeans_1d(r, K)
        if np.min(np.bincount(lab, minlength=K)) < int(self.min_mode_samples):
            lab = np.minimum((np.argsort(np.argsort(r)) * K) // n, K - 1)
        return gp_all, lab

    def _fit(self, X, y, K):
        n = X.shape[0]
        rng = np.random.default_rng(self.random_state)
        gp_all, init = self._initial_labels(X, y, K)
        inits = [] if self.init == "linear" else [init]
        if self.init in ("linear", "both"):
            lin = _linear_mixture_labels(X, y, K, float(self.pi), rng, int(self.min_mode_samples),
                                         max(int(self.window), 1))
            inits.append(init if lin is None else lin)
        for _ in range(int(self.n_restarts)):
            lab = _random_segments(n, K, max(int(self.window), 1), rng)
            if np.min(np.bincount(lab, minlength=K)) < int(self.min_mode_samples):
                lab = np.minimum((np.arange(n) * K) // n, K - 1)
            inits.append(lab.astype(np.int64))
        results = [self._run_chain(c, lab, X, y, K, gp_all.hyperparameters_, rng)
                   for c, lab in enumerate(inits)]
        best = int(np.argmax([res[2] for res in results]))
        records_best, memb, _, hps, gps, masks = results[best]
        labels = np.argmax(memb, axis=1)
        # final GPs on the final partition (a too-small mode keeps its chain GP)
        final = []
        for k in range(K):
            m = labels == k
            if np.count_nonzero(m) >= int(self.min_mode_samples):
                final.append(self._fit_gp(X[m], y[m], hps[k], True, 200))
            else:
                final.append(gps[k])
        # label switching: order modes by ascending mean of y
        means = [float(np.mean(y[labels == k])) if np.any(labels == k)
                 else float(np.mean(final[k].y_train_)) for k in range(K)]
        order = np.argsort(means, kind="stable")  # order[new] = old
        inv = np.empty(K, dtype=np.int64)
        inv[order] = np.arange(K)  # inv[old] = new
        trace = []
        for res in results:
            for r in res[0]:
                trace.append(KModeIteration(
                    chain=r["chain"], iteration=r["iteration"], labels=inv[r["labels"]],
                    log_likelihood=r["log_likelihood"],
                    counts=tuple(int(v) for v in r["counts"][order]),
                    hyperparameters=tuple(r["hyper"][o] for o in order),
                    flip_rate=r["flip_rate"]))
        self.n_modes_ = K
        self.labels_ = inv[labels]
        self.membership_ = memb[:, order]
        self.gps_ = tuple(final[o] for o in order)
        self.trace_ = tuple(trace)
        self.best_chain_ = best
        self.chain_objectives_ = tuple(res[2] for res in results)
        self.mode_means_ = tuple(means[o] for o in order)
        self.initial_gp_ = gp_all
        return self

    def predict(self, X, mode: int, return_var: bool = False):
        """Posterior mean (N m) of mode ``mode``'s GP at ``X``; with ``return_var=True``
        the tuple (mean, variance (N m^2))."""
        if not hasattr(self, "gps_"):
            raise ValueError("this MultimodalSEM is not fitted yet; call fit(X, y) first")
        if not (0 <= int(mode) < self.n_modes_):
            raise ValueError(f"mode must be in 0..{self.n_modes_ - 1}, got {mode!r}")
        return self.gps_[int(mode)].predict(X, return_var=return_var)
