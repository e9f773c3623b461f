"""Separating perturbed from nominal samples: stochastic EM (paper Sec. IV-V).

Model (paper Sec. V, eq. (22)). Each sample t has a latent label w_t (0 nominal,
1 perturbed) and

    tau_t | w_t = 0  ~  N(mu_t, Sigma_t)
    tau_t | w_t = 1  ~  N(mu_t, Sigma_t + sigma_d^2)

where mu_t, Sigma_t are the predictive mean and variance (noise included) of the
*nominal* GP. The labels follow the paper's time prior
p(w_t | w_{t-1}) = pi if w_t = w_{t-1} else 1 - pi (Sec. IV-B, eq. (16)), a two-state Markov
chain; p(w_0) = 1/2.

Deviations from the paper, with reasons (docs/design.md section 4):

* Emission by leave-window-out: mu_t, Sigma_t come from the GP trained on the
  nominal samples *outside* t - window .. t + window (``window`` samples each side,
  default 5 at 20 Hz), not on all other nominal samples. With plain leave-one-out a
  perturbed episode labelled nominal predicts itself from its neighbours in time.
  All windows come from one factorisation of the nominal kernel matrix
  (``GaussianProcess.predict_excluding``, block-inverse formula).
* Labels are sampled as a whole sequence per sweep by forward filtering, backward
  sampling over the time chain with the emissions held fixed for the sweep (exact
  draw from p(w | tau, Theta) under fixed emissions); single-site Gibbs
  (``sampler="gibbs"``) is kept to compare mixing.
* Hyperparameters of the nominal GP maximise the log marginal likelihood of the
  nominal partition (R&W eq. 5.8), warm-started from the previous iteration, with
  lower bounds on the velocity/acceleration/sign length scales
  (``DEFAULT_LENGTHSCALE_BOUNDS``). ``objective="loo"`` gives the paper's choice.
* sigma_d (a standard deviation, N m) maximises the full Gaussian log likelihood of
  the perturbed-labelled residuals, sum_t log N(r_t; 0, Sigma_t + sigma_d^2), a 1-D
  bounded search (paper Sec. V-A, eq. (24), has only the quadratic term, whose maximiser is
  sigma_d -> infinity; the log-determinant term is needed).
* Several chains start from different labels (all nominal, a residual threshold,
  random blocks); the chain with the highest mean complete-data objective
  log p(tau, w | Theta) = sum_t log p(tau_t | w_t, Theta) + log p(w) over its
  post-burn-in iterations is kept. No ground truth is used.

Samples are assumed consecutive in time at a uniform rate (the time prior and the
window are in samples).

Measured separation rates with the defaults, the cases that still fail and the
alternatives tried (single-site Gibbs, the leave-one-out objective): docs/learning.md.
"""
from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.stats import median_abs_deviation

from .gp import GaussianProcess
from .hyperparameters import Hyperparameters

try:  # optional: installed with scikit-learn, not a hard dependency
    from threadpoolctl import threadpool_limits as _threadpool_limits
except ImportError:  # pragma: no cover
    _threadpool_limits = None

__all__ = [
    "DisturbanceSEM",
    "SEMIteration",
    "ChainSummary",
    "window_exclusions",
    "leave_window_out",
    "ffbs_two_state",
    "gibbs_two_state",
    "robust_scale",
    "INITIALISATIONS",
]

INITIALISATIONS = ("all_nominal", "threshold", "random_blocks")
_LOG_2PI = math.log(2.0 * math.pi)


@dataclass(frozen=True)
class SEMIteration:
    """State of one chain after one SEM iteration.

    ``labels`` are the labels the parameters were fitted on (1 = perturbed);
    ``log_likelihood`` the complete-data objective log p(tau, w | Theta) for them;
    ``hyperparameters`` the nominal GP's (standardised units): lengthscale tuple,
    sigma_y, sigma_n; ``sigma_d`` in N m (standard deviation); ``flip_rate`` the
    fraction of labels the following sweep changed.
    """

    chain: int
    iteration: int
    labels: np.ndarray
    log_likelihood: float
    hyperparameters: dict
    sigma_d: float
    n_perturbed: int
    flip_rate: float


@dataclass(frozen=True)
class ChainSummary:
    """One chain: its initialisation, mean post-burn-in objective and mixing."""

    chain: int
    init: str
    objective: float
    n_perturbed: int
    mean_flip_rate: float
    selected: bool


#: MAD -> standard deviation of a normal distribution, rounded as the results were
#: computed; scipy's scale="normal" (1/Phi^-1(3/4)) would move them (docs/learning.md).
MAD_TO_STD = 1.4826


def robust_scale(r: np.ndarray) -> float:
    """``MAD_TO_STD`` x median absolute deviation (``scipy.stats.median_abs_deviation``):
    a standard-deviation estimate robust to outliers, in the unit of ``r``."""
    return float(MAD_TO_STD * median_abs_deviation(np.asarray(r, dtype=float)))


def window_exclusions(nominal: np.ndarray, window: int) -> np.ndarray:
    """For each sample t, the indices *into the nominal subset* of the nominal
    samples in t - window .. t + window, padded with -1; shape (n, 2 window + 1)."""
    nominal = np.asarray(nominal, dtype=bool)
    n = nominal.shape[0]
    pos = np.cumsum(nominal) - 1
    J = np.arange(n)[:, None] + np.arange(-window, window + 1)[None, :]
    valid = (J >= 0) & (J < n)
    Jc = np.clip(J, 0, n - 1)
    valid &= nominal[Jc]
    return np.where(valid, pos[Jc], -1)


def leave_window_out(gp: GaussianProcess, X: np.ndarray, nominal: np.ndarray,
                     window: int):
    """Predictive mean (N m) and variance (N m^2, noise included) of every sample
    from ``gp`` (fitted on ``X[nominal]``) without the nominal samples within
    +-``window`` of it."""
    return gp.predict_excluding(X, window_exclusions(nominal, window), include_noise=True)


def _gauss_loglik(r: np.ndarray, var: np.ndarray) -> np.ndarray:
    return -0.5 * (_LOG_2PI + np.log(var) + r * r / var)


def _log_prior(labels: np.ndarray, pi: float) -> float:
    same = int(np.count_nonzero(labels[1:] == labels[:-1]))
    return math.log(0.5) + same * math.log(pi) + (labels.shape[0] - 1 - same) * math.log1p(-pi)


def ffbs_two_state(ll0: np.ndarray, ll1: np.ndarray, pi: float,
                   rng: np.random.Generator) -> np.ndarray:
    """Draw a label sequence from p(w | emissions) of a two-state Markov chain with
    stay probability ``pi`` (forward filtering, backward sampling; scaled forward
    recursion, Rabiner 1989)."""
    m = np.maximum(ll0, ll1)
    e0 = np.exp(ll0 - m).tolist()
    e1 = np.exp(ll1 - m).tolist()
    n = len(e0)
    q = 1.0 - pi
    f0 = [0.0] * n
    f1 = [0.0] * n
    a, b = 0.5 * e0[0], 0.5 * e1[0]
    s = a + b
    f0[0], f1[0] = a / s, b / s
    for t in range(1, n):
        p0, p1 = f0[t - 1], f1[t - 1]
        a = e0[t] * (pi * p0 + q * p1)
        b = e1[t] * (q * p0 + pi * p1)
        s = a + b
        f0[t], f1[t] = a / s, b / s
    u = rng.random(n).tolist()
    w = [0] * n
    w[n - 1] = 1 if u[n - 1] < f1[n - 1] else 0
    for t in range(n - 2, -1, -1):
        if w[t + 1] == 1:
            a, b = f0[t] * q, f1[t] * pi
        else:
            a, b = f0[t] * pi, f1[t] * q
        w[t] = 1 if u[t] * (a + b) < b else 0
    return np.array(w, dtype=np.int8)


def gibbs_two_state(labels: np.ndarray, ll0: np.ndarray, ll1: np.ndarray, pi: float,
                    rng: np.random.Generator) -> np.ndarray:
    """One single-site Gibbs sweep (paper Sec. IV-B, eq. (15)) over the two-state chain with
    emissions held fixed for the sweep."""
    w = labels.astype(np.int8).tolist()
    n = len(w)
    lp, lq = math.log(pi), math.log1p(-pi)
    d = (ll1 - ll0).tolist()
    u = rng.random(n).tolist()
    for t in range(n):
        logit = d[t]
        if t > 0:
            logit += (lp - lq) if w[t - 1] == 1 else (lq - lp)
        if t < n - 1:
            logit += (lp - lq) if w[t + 1] == 1 else (lq - lp)
        p1 = 1.0 / (1.0 + math.exp(-logit)) if logit > -700 else 0.0
        w[t] = 1 if u[t] < p1 else 0
    return np.array(w, dtype=np.int8)


def _random_blocks(n: int, window: int, rng: np.random.Generator) -> np.ndarray:
    w = np.zeros(n, dtype=np.int8)
    t = int(rng.integers(0, 4 * window + 1))
    while t < n:
        L = int(rng.integers(window, 6 * window + 1))
        w[t:t + L] = 1
        t += L + int(rng.integers(2 * window, 8 * window + 1))
    return w


class DisturbanceSEM:
    """Stochastic EM separation of perturbed samples (paper Sec. V), see module doc.

    Parameters
    ----------
    pi : float
        Stay probability of the label time prior (paper Sec. IV-B, eq. (16)), in
        (0.5, 1); 0.95 is a mean block of 1 s at 20 Hz (why 0.95: docs/learning.md).
    window : int
        Leave-window-out half width in samples (5 at 20 Hz = +-0.25 s).
    n_iter, burn_in : int
        SEM iterations per chain and how many are discarded before averaging.
    inits : sequence of str
        Chain initialisations, from ``INITIALISATIONS``; one chain each.
    sampler : "ffbs" or "gibbs"
    threshold_c : float
        Residual threshold (robust sigmas) of the "threshold" initialisation.
    sigma_d_bounds : (low, high) in N m or None
        None: (2 x robust residual scale of an all-data GP, 10 x std(tau)).
    objective : "marginal" or "loo"
        Hyperparameter objective of the nominal GP.
    gp_options : dict
        Extra keyword arguments of ``GaussianProcess`` (bounds, ...).
    hyper_max_iter : int
        L-BFGS-B iterations per SEM hyperparameter refit (warm-started).
    hyper_refit_iters : int or None
        Re-optimise the nominal GP's hyperparameters in the first this many
        iterations of each chain (None: ``burn_in``); later iterations keep them
        and only refactorise on the new nominal set, so after burn-in the kernel
        hyperparameters are fixed (sigma_d is still refitted every iteration).
    hyper_max_samples : int
        Hyperparameters are optimised on a random subset of at most this many
        samples of the partition (seeded); the emissions always use the whole
        nominal set. Keeps large datasets (n ~ 1000) tractable.
    sigma_n_floor : float
        Lower bound on the nominal GP's sigma_n in standardised units (x std(tau);
        0.02 is about 0.01 N m on the rig), unless ``gp_options`` sets
        ``sigma_n_bounds``. It keeps unmodelled detail (Stribeck friction at
        reversals) from being flagged as perturbation; measurements:
        docs/learning.md.
    blas_threads : int or None
        BLAS threads during ``fit`` (via threadpoolctl when installed; None leaves
        the process setting). The matrices are small (n ~ 300), so 1 is faster
        than more (docs/learning.md).
    feature_names : sequence of str, optional
    random_state : int or numpy.random.Generator
    """

    def __init__(
        self,
        *,
        pi: float = 0.95,
        window: int = 5,
        n_iter: int = 24,
        burn_in: int = 12,
        inits: Sequence[str] = INITIALISATIONS,
        sampler: str = "ffbs",
        threshold_c: float = 2.5,
        sigma_d_bounds: tuple[float, float] | None = None,
        objective: str = "marginal",
        gp_options: dict | None = None,
        hyper_max_iter: int = 15,
        hyper_refit_iters: int | None = None,
        hyper_max_samples: int = 400,
        blas_threads: int | None = 1,
        sigma_n_floor: float = 0.02,
        feature_names: Sequence[str] | None = None,
        random_state=0,
    ) -> None:
        self.pi = pi
        self.window = window
        self.n_iter = n_iter
        self.burn_in = burn_in
        self.inits = inits
        self.sampler = sampler
        self.threshold_c = threshold_c
        self.sigma_d_bounds = sigma_d_bounds
        self.objective = objective
        self.gp_options = gp_options
        self.hyper_max_iter = hyper_max_iter
        self.hyper_refit_iters = hyper_refit_iters
        self.hyper_max_samples = hyper_max_samples
        self.blas_threads = blas_threads
        self.sigma_n_floor = sigma_n_floor
        self.feature_names = feature_names
        self.random_state = random_state

    def _validate(self, X, y):
        if not (0.5 < float(self.pi) < 1.0):
            raise ValueError(f"pi must lie in (0.5, 1), got {self.pi!r}; 0.95 (the default) suits 20 Hz data")
        if int(self.window) < 0:
            raise ValueError(f"window must be >= 0 samples, got {self.window!r}")
        if not (0 <= int(self.burn_in) < int(self.n_iter)):
            raise ValueError(
                f"need 0 <= burn_in < n_iter, got burn_in={self.burn_in}, n_iter={self.n_iter}"
            )
        if self.sampler not in ("ffbs", "gibbs"):
            raise ValueError(f"sampler must be 'ffbs' or 'gibbs', got {self.sampler!r}")
        bad = [s for s in self.inits if s not in INITIALISATIONS]
        if bad or len(self.inits) == 0:
            raise ValueError(f"inits must be a non-empty subset of {INITIALISATIONS}, got {self.inits!r}")
        X = np.asarray(X, dtype=float)
        y = np.asarray(y, dtype=float)
        if X.ndim != 2 or y.ndim != 1 or X.shape[0] != y.shape[0]:
            raise ValueError(f"X must be (n, d) and y (n,), got {X.shape} and {y.shape}")
        min_n = 4 * (2 * int(self.window) + 1)
        if X.shape[0] < min_n:
            raise ValueError(
                f"{X.shape[0]} samples are too few for window={self.window}; need at least "
                f"{min_n} (or reduce window)"
            )
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(y))):
            raise ValueError("X and y must be finite; remove NaN/inf samples first")
        return X, y

    def _make_gp(self, start: Hyperparameters | None, optimise: bool,
                 max_iter: int) -> GaussianProcess:
        opts = dict(self.gp_options or {})
        opts.setdefault("feature_names", self.feature_names)
        opts.setdefault("sigma_n_bounds", (float(self.sigma_n_floor), 10.0))
        if start is not None:
            opts.update(start.as_kwargs())
        return GaussianProcess(objective=self.objective,
                               optimizer="L-BFGS-B" if optimise else None,
                               max_iter=max_iter, **opts)

    def _fit_gp(self, X, y, start: Hyperparameters | None, optimise: bool, max_iter: int,
                rng: np.random.Generator) -> GaussianProcess:
        """Nominal GP on (X, y) from hyperparameters ``start`` (None: GP defaults):
        optimised (on at most ``hyper_max_samples`` random samples) when
        ``optimise``, else kept."""
        n = X.shape[0]
        cap = int(self.hyper_max_samples)
        if not optimise or n <= cap:
            return self._make_gp(start, optimise, max_iter).fit(X, y)
        sub = np.sort(rng.choice(n, size=cap, replace=False))
        g = self._make_gp(start, True, max_iter).fit(X[sub], y[sub])
        # carry the physical hyperparameters over to the full set's scalers
        xs = X.std(axis=0)
        xs[xs <= 0] = 1.0
        ys = float(y.std()) or 1.0
        hp = g.hyperparameters_.rescaled(g.x_scale_ / xs, g.y_scale_ / ys)
        return self._make_gp(hp, False, max_iter).fit(X, y)

    def _fit_sigma_d(self, r, var, bounds, current):
        if r.shape[0] == 0:
            return current
        lo, hi = math.log(bounds[0]), math.log(bounds[1])

        def nll(log_sd):
            return -float(np.sum(_gauss_loglik(r, var + math.exp(2.0 * log_sd))))

        res = minimize_scalar(nll, bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-3})
        return float(math.exp(res.x))

    def _run_chain(self, chain, init_labels, init_name, X, y, hyper0, sd0,
                   sd_bounds, rng, min_nominal):
        n, d = X.shape
        labels = init_labels.astype(np.int8).copy()
        hyper = hyper0
        sd = sd0
        trace = []
        samples = []
        objectives = []
        refit_iters = int(self.burn_in if self.hyper_refit_iters is None else self.hyper_refit_iters)
        for it in range(int(self.n_iter)):
            nom = labels == 0
            gp = self._fit_gp(X[nom], y[nom], hyper, it < refit_iters,
                              int(self.hyper_max_iter), rng)
            hyper = gp.hyperparameters_
            mu, var = leave_window_out(gp, X, nom, int(self.window))
            r = y - mu
            pert = ~nom
            sd = self._fit_sigma_d(r[pert], var[pert], sd_bounds, sd)
            ll0 = _gauss_loglik(r, var)
            ll1 = _gauss_loglik(r, var + sd * sd)
            obj = float(np.sum(np.where(pert, ll1, ll0)) + _log_prior(labels, self.pi))
            if self.sampler == "ffbs":
                new = ffbs_two_state(ll0, ll1, float(self.pi), rng)
            else:
                new = gibbs_two_state(labels, ll0, ll1, float(self.pi), rng)
            if np.count_nonzero(new == 0) < min_nominal:
                new = labels.copy()  # reject a draw leaving too few nominal samples
            flip = float(np.mean(new != labels))
            trace.append(SEMIteration(
                chain=chain, iteration=it, labels=labels.copy(), log_likelihood=obj,
                hyperparameters={"lengthscale": tuple(float(v) for v in gp.lengthscale_),
                                 "sigma_y": gp.sigma_y_, "sigma_n": gp.sigma_n_},
                sigma_d=sd, n_perturbed=int(np.count_nonzero(labels)), flip_rate=flip))
            if it >= int(self.burn_in):
                samples.append(new)
                objectives.append(obj)
            labels = new
        return trace, np.mean(samples, axis=0), float(np.mean(objectives)), hyper, sd

    def fit(self, X, y) -> "DisturbanceSEM":
        """Separate perturbed samples of ``X`` (n, d) (feature units, time-ordered)
        and ``tau`` = ``y`` (n,) (N m). Returns self.

        Fitted attributes: ``labels_`` (0/1, 1 = perturbed), ``membership_``
        (P(perturbed), mean of post-burn-in label draws of the kept chain), ``gp_``
        (GaussianProcess fitted on the nominal samples), ``sigma_d_`` (N m, std),
        ``trace_`` (tuple of SEMIteration, all chains), ``chains_`` (tuple of
        ChainSummary), ``best_chain_``, ``initial_gp_`` (all-data GP).
        """
        X, y = self._validate(X, y)
        if self.blas_threads is not None and _threadpool_limits is not None:
            limit = _threadpool_limits(limits=int(self.blas_threads), user_api="blas")
        else:
            limit = contextlib.nullcontext()
        with limit:
            return self._fit(X, y)

    def _fit(self, X: np.ndarray, y: np.ndarray) -> "DisturbanceSEM":
        n, d = X.shape
        rng = np.random.default_rng(self.random_state)
        window = int(self.window)
        # shared start: one GP on all samples, its leave-window-out residuals
        gp_all = self._fit_gp(X, y, None, True, 200, rng)
        mu, var = leave_window_out(gp_all, X, np.ones(n, bool), window)
        r = y - mu
        s_rob = max(robust_scale(r), 1e-6 * max(float(np.std(y)), 1e-12))
        if self.sigma_d_bounds is None:
            y_sd = max(float(np.std(y)), 1e-12)
            sd_bounds = (2.0 * s_rob, max(10.0 * y_sd, 4.0 * s_rob))
        else:
            sd_bounds = (float(self.sigma_d_bounds[0]), float(self.sigma_d_bounds[1]))
            if not (0 < sd_bounds[0] < sd_bounds[1] < np.inf):
                raise ValueError(
                    f"sigma_d_bounds must be (low, high) in N m with 0 < low < high, got "
                    f"{self.sigma_d_bounds!r}"
                )
        thr = (np.abs(r - np.median(r)) > float(self.threshold_c) * s_rob).astype(np.int8)
        sd0 = float(np.std(r[thr == 1])) if np.count_nonzero(thr) > 1 else 5.0 * s_rob
        sd0 = float(np.clip(sd0, *sd_bounds))
        min_nominal = max(2 * (2 * window + 1), n // 4)
        trace, results = [], []
        for c, name in enumerate(self.inits):
            if name == "all_nominal":
                init = np.zeros(n, np.int8)
            elif name == "threshold":
                init = thr
            else:
                init = _random_blocks(n, max(window, 1), rng)
            ctrace, memb, obj, hp, sd = self._run_chain(
                c, init, name, X, y, gp_all.hyperparameters_, sd0, sd_bounds, rng, min_nominal)
            trace.extend(ctrace)
            results.append((name, memb, obj, hp, sd, ctrace))
        best = int(np.argmax([res[2] for res in results]))
        name, memb, obj, hp, sd, ctrace = results[best]
        labels = (memb > 0.5).astype(np.int8)
        if np.count_nonzero(labels == 0) < min_nominal:
            labels = np.zeros(n, np.int8)
        nom = labels == 0
        gp = self._fit_gp(X[nom], y[nom], hp, True, 200, rng)
        mu, var = leave_window_out(gp, X, nom, window)
        sd = self._fit_sigma_d((y - mu)[~nom], var[~nom], sd_bounds, sd)
        self.chains_ = tuple(
            ChainSummary(chain=c, init=res[0], objective=res[2],
                         n_perturbed=int(np.count_nonzero(res[1] > 0.5)),
                         mean_flip_rate=float(np.mean([it.flip_rate for it in res[5][int(self.burn_in):]])),
                         selected=(c == best))
            for c, res in enumerate(results))
        self.best_chain_ = best
        self.labels_ = labels
        self.membership_ = memb
        self.gp_ = gp
        self.sigma_d_ = float(sd)
        self.sigma_d_bounds_ = sd_bounds
        self.trace_ = tuple(trace)
        self.initial_gp_ = gp_all
        self.residual_scale_ = s_rob
        return self
