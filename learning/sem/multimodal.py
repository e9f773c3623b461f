"""Perturbation separation: the disturbance form of the multimodal GP (paper Sec. V).

A thin estimator on the stochastic-EM engine of ``learning.sem.engine`` (chain runner,
forward filtering backward sampling, iteration record, best-chain rule); it contributes
the emission models (the ``sem.EmissionModel`` protocol). Payload modes (paper Sec. IV-A,
K modes) are ``learning.sem.physical_modes``: a switching regression on the rigid-body basis,
then one GP per mode (docs/learning.md, "K modes on the rig"; why the paper's literal
one-GP-per-mode sampler was dropped: docs/learning.md, "MultimodalSEM ... removed").

``DisturbanceSEM`` (paper Sec. V, eq. (22)): each sample t has a label w_t (0
nominal, 1 perturbed) and

    tau_t | w_t = 0  ~  N(mu_t, Sigma_t)
    tau_t | w_t = 1  ~  N(mu_t, Sigma_t + sigma_d^2)

where mu_t, Sigma_t are the predictive mean and variance (noise included) of the
*nominal* GP (emission model ``NominalDisturbanceEmissions``); two-state time prior
of paper Sec. IV-B, eq. (16), p(w_0) = 1/2.

Deviations from the paper, with reasons (docs/design.md section 4):

* Emission by leave-window-out: mu_t, Sigma_t come from a GP trained on its samples
  *outside* t - window .. t + window (``window`` samples each side, default 5 at 20
  Hz), not on all other samples; with plain leave-one-out a block predicts itself
  from its neighbours in time. All windows come from one factorisation per GP
  (``GaussianProcess.predict_excluding``, block-inverse formula).
* Labels are drawn as a whole sequence per sweep by FFBS (``learning.sem.engine``); single-
  site Gibbs (``sampler="gibbs"``) is kept to compare mixing.
* GP hyperparameters maximise the log marginal likelihood of the partition (R&W eq.
  5.8; paper Sec. IV-C uses leave-one-out, ``objective="loo"`` or ``gp_options``),
  warm-started, re-optimised during the first ``hyper_refit_iters`` iterations
  (default ``burn_in``) and only refactorised afterwards, with lower bounds on the
  velocity/acceleration/sign length scales (``DEFAULT_LENGTHSCALE_BOUNDS``).
* sigma_d (a standard deviation, N m) maximises the full Gaussian log likelihood of
  the perturbed-labelled residuals, sum_t log N(r_t; 0, Sigma_t + sigma_d^2), a 1-D
  bounded search (paper Sec. V-A, eq. (24), has only the quadratic term, whose
  maximiser is sigma_d -> infinity; the log-determinant term is needed).
* Standstill (``standstill_speed``, default ``STANDSTILL_SPEED``): a sample with
  |theta_dot| below it carries no label information (both log-likelihoods 0) and is
  not in the nominal GP's training set: while the load sticks, the spring torque lies
  anywhere in the static-friction band, not on a function of the state
  (``NominalDisturbanceEmissions``, ``moving``). ``disturbance="walk"`` replaces the white
  sigma_d of eq. (22) by a random-walk offset per perturbed block, integrated out
  exactly (``WalkDisturbanceEmissions``, ``sampler.ffbs_walk_blocks``); measured worse
  in the hard regime, kept as an option (docs/sweeps.md "The hard regime").
* Explicit mean (``mean="rigid-body"``, an option; ``learning.separation.EXPLICIT_MEAN_OPTIONS``): the nominal model is tau = h(x)'
  beta + GP (R&W Sec. 2.7, explicit basis functions, beta at its least-squares value:
  ``explicit_mean``), h the load's rigid-body and friction basis (``mean_basis``).
  The zero-mean GP could bend through a small push on one of two same-direction
  visits of a region and flag the other; gravity and friction in h are shared by all
  four visits and the GP on what they leave has a small signal variance.
  ``sigma_n_floor`` stays in units of std(tau). ``mean=None`` is the paper's model.
* Membership and labels (issue 18): the kept chain's split (its draws' P(perturbed) > 1/2)
  refits the final GP and sigma_d; ``membership_`` is the exact posterior marginal under
  them (forward-backward; ``posterior="draws"``: the draws' mean, as before); labels are
  P(perturbed) > a threshold chosen from the data (``learning.sem.threshold``: 0.5, 0.7
  or 0.9 by the held-out predictive likelihood of each split; a given
  ``label_threshold``, e.g. 0.9 with the explicit mean, is used as given).
* Several chains from different labels. ``DisturbanceSEM`` keeps the chain whose split
  has the highest held-out predictive likelihood under common hyperparameters
  (``learning.sem.chain_choice``; each chain's own objective let a chain that absorbed a
  push win, docs/learning.md "Which chain is kept"). Starts: all nominal, a residual
  threshold, random blocks (and, as an option, "physics"; ``INITIALISATIONS``).

Samples are assumed consecutive in time at a uniform rate (the time prior and the
window are in samples). Measured separation rates, recoveries, the cases that still
fail and the alternatives tried: docs/learning.md.
"""
from __future__ import annotations

from dataclasses import KW_ONLY, dataclass
from functools import partial
from typing import Sequence

import numpy as np

from . import engine as sem
from . import sampler
from .disturbance import NominalDisturbanceEmissions, WalkDisturbanceEmissions, fit_sigma_d
from ..gp.regressor import GaussianProcess
from ..gp.hyperparameters import Hyperparameters
from ..gp.leave_out import (EXACT_MAX_SAMPLES, FINAL_MAX_SAMPLES, HYPER_MAX_SAMPLES, fit_on_subset, leave_window_out,
                             uses_projection)
from .mean_model import FEATURE_ORDER, MEANS, STANDSTILL_SPEED, explicit_mean, mean_basis, standstill_mask
from ..robust import robust_scale
from .defaults import BURN_IN, MAP_THRESHOLD, N_ITER, SIGMA_N_FLOOR, THRESHOLD_C
from .engine import gauss_loglik
from .correlated import CORRELATED, CORRELATED_SCORES, perturbed_column
from .chain_choice import physics_labels
from .threshold import choose_threshold
from .chain_choice import kept_chain
from ..baselines import sticky_marginals

__all__ = ["DisturbanceSEM", "DISTURBANCES", "LABEL_THRESHOLD", "CHAIN_CHOICES", "POSTERIORS", "INITIALISATIONS",
           "DEFAULT_INITS"]

INITIALISATIONS = ("all_nominal", "threshold", "random_blocks", "physics")
#: The default chains; "physics" (``chain_choice.physics_start``) is an option (docs/learning.md).
DEFAULT_INITS = ("all_nominal", "threshold", "random_blocks")
#: Perturbed-state models of DisturbanceSEM: white extra noise (paper eq. (22)), a random-walk
#: offset per block (``WalkDisturbanceEmissions``) or a stationary AR(1) push (``correlated.CORRELATED``).
DISTURBANCES = ("white", "walk") + CORRELATED
#: P(perturbed) above which a sample is labelled perturbed with the explicit mean: the
#: Bayes decision for a false alarm costing nine misses (chosen on hard-regime tuning
#: seeds 700-719 and 900-919, docs/sweeps.md "The hard regime"; 0.5 = the MAP label).
LABEL_THRESHOLD = 0.9
#: ``membership_``: the exact marginals under the final GP and sigma_d, or the kept chain's draws.
POSTERIORS = ("final", "draws")
#: How DisturbanceSEM keeps one chain: ``learning.sem.chain_choice`` or the mean objective.
CHAIN_CHOICES = ("heldout", "objective")

def _make_gp(options: dict | None, feature_names, sigma_n_floor: float,
             start: Hyperparameters | None, **fixed) -> GaussianProcess:
    """Unfitted GP from ``options`` (``gp_options``) with defaults for feature names
    and the sigma_n floor, starting at ``start``; ``fixed`` may not be in options."""
    opts = dict(options or {})
    opts.setdefault("feature_names", feature_names)
    opts.setdefault("sigma_n_bounds", (float(sigma_n_floor), 10.0))
    if start is not None:
        opts.update(start.as_kwargs())
    return GaussianProcess(**fixed, **opts)


def _split(memb, threshold: float, min_nominal: int) -> np.ndarray:
    """Labels memb > threshold (0/1 int8); all nominal when fewer than ``min_nominal`` stay nominal."""
    labels = (np.asarray(memb) > float(threshold)).astype(np.int8)
    if np.count_nonzero(labels == 0) < min_nominal:
        labels = np.zeros(labels.shape[0], np.int8)
    return labels


def _random_blocks(n: int, window: int, rng: np.random.Generator) -> np.ndarray:
    w = np.zeros(n, dtype=np.int8)
    t = int(rng.integers(0, 4 * window + 1))
    while t < n:
        L = int(rng.integers(window, 6 * window + 1))
        w[t:t + L] = 1
        t += L + int(rng.integers(2 * window, 8 * window + 1))
    return w


@dataclass(eq=False)
class DisturbanceSEM:
    """Stochastic EM separation of perturbed samples (paper Sec. V), see module doc.

    Parameters (keyword only)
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
        and only refactorise on the new nominal set (sigma_d is still refitted).
    hyper_max_samples : int
        In the chains (and the all-data start) hyperparameters are optimised on a
        random subset of at most this many samples of the partition (seeded); the
        emissions always use the whole nominal set. 100 (``HYPER_MAX_SAMPLES``):
        fitted on every sample (a 20 Hz run's neighbours share their errors) the
        nominal GP grows flexible enough to absorb small pushes (measured against
        400 on the tuning seeds: docs/learning.md "The SEM's refits").
    final_max_samples : int
        The same cap for the final nominal GP ``gp_`` (the exported feedforward model,
        where fitting detail is wanted; with ``posterior="final"`` its marginals are
        ``membership_``, so it enters ``labels_`` too).
    exact_max_samples : int
        Above this many samples the SEM iterations' emissions come from the projected
        process (``learning.gp.inducing``, O(n m^2)) and not from the exact GP (O(n^3));
        the final ``gp_`` is always exact (``EXACT_MAX_SAMPLES``, docs/learning.md).
    blas_threads : int or None
        BLAS threads during ``fit`` (``sem.blas_limit``; None leaves the setting).
    sigma_n_floor : float
        Lower bound on the nominal GP's sigma_n in standardised units (x std(tau);
        0.02 is about 0.01 N m on the rig), unless ``gp_options`` sets
        ``sigma_n_bounds``; keeps unmodelled detail (Stribeck friction at
        reversals) from being flagged as perturbation (docs/learning.md).
    feature_names : sequence of str, optional
    random_state : int or numpy.random.Generator
    standstill_speed : float or None
        rad/s; samples with |theta_dot| below it are standstill: no label evidence,
        not in the nominal GP (``NominalDisturbanceEmissions``; fitted mask
        ``moving_``). None: every sample counts (the paper's model). Ignored when
        fewer than 2 ``min_nominal`` samples move (quasi-static data).
    disturbance : "white", "walk", "ar", "ar-final" or "ar-post"
        The perturbed state: extra white noise sigma_d (paper eq. (22)), a
        random-walk offset per block (``WalkDisturbanceEmissions``; labels drawn by
        its own exact sampler, ``sampler`` is then unused), or a stationary AR(1) push
        of variance sigma_d^2, its coefficient by maximum likelihood (``learning.sem.correlated``;
        ``ar_coef_``, 0 when white): in the chains, the choices and the final posterior ("ar"),
        the latter two only ("ar-final") or the final posterior only ("ar-post").
    mean : "rigid-body" or None
        Explicit mean of the nominal GP (R&W Sec. 2.7): tau = h(x)' beta + GP, h the
        rigid-body and friction basis ``mean_basis``, beta least squares on the
        moving nominal samples each iteration; the GP models what the physics leaves.
        Gravity and friction are then shared by every visit of a region in both
        directions, so the GP cannot bend through one pushed visit (docs/sweeps.md
        "The hard regime"). Needs theta, theta_dot and theta_ddot among the inputs.
        None (default): a zero-mean GP (the paper's model). ``gp_`` is always fitted on tau itself (no explicit
        mean), for its users.
    label_threshold : float in (0, 1) or None
        ``labels_`` = ``membership_`` > this; None (default): chosen from the data among
        ``threshold.THRESHOLD_CANDIDATES`` (0.5, 0.7, 0.9) by the held-out predictive
        likelihood of each split (``learning.sem.threshold``; ``threshold_choice_``
        records it, None when given). ``LABEL_THRESHOLD`` with the explicit mean options.
    posterior : "final" or "draws"
        ``membership_``: the exact marginals P(w_t = 1 | tau, Theta) of the sticky chain
        (forward-backward, Rabiner 1989) under the final GP and sigma_d, refitted on the
        kept chain's split ("final", default: the E-step at the stochastic EM's
        estimate, as the oracle computes it), or the mean of the kept chain's post-burn-in
        draws ("draws", the rule before issue 18).
    chain_choice : "heldout" or "objective"
        Which chain is kept (``CHAIN_CHOICES``): the held-out predictive likelihood of
        each chain's split under common hyperparameters (``learning.sem.chain_choice``;
        ``chain_choice_`` records it), or the highest mean complete-data objective
        (``sem.best_chain``, the rule before issue 18).
    """

    _: KW_ONLY
    pi: float = 0.95
    window: int = 5
    n_iter: int = N_ITER
    burn_in: int = BURN_IN
    inits: Sequence[str] = DEFAULT_INITS
    sampler: str = "ffbs"
    threshold_c: float = THRESHOLD_C
    sigma_d_bounds: tuple[float, float] | None = None
    objective: str = "marginal"
    gp_options: dict | None = None
    hyper_max_iter: int = 15
    hyper_refit_iters: int | None = None
    hyper_max_samples: int = HYPER_MAX_SAMPLES
    final_max_samples: int = FINAL_MAX_SAMPLES
    exact_max_samples: int = EXACT_MAX_SAMPLES
    blas_threads: int | None = 1
    sigma_n_floor: float = SIGMA_N_FLOOR
    feature_names: Sequence[str] | None = None
    random_state: object = 0
    standstill_speed: float | None = STANDSTILL_SPEED
    disturbance: str = "white"
    mean: str | None = None
    label_threshold: float | None = None
    chain_choice: str = "heldout"
    posterior: str = "final"

    def _basis(self, X):
        """The explicit mean's basis (n, p) (``mean_basis``), None without ``mean``."""
        if self.mean is None:
            return None
        names = list(self.feature_names or FEATURE_ORDER)
        missing = [k for k in FEATURE_ORDER if k not in names]
        if missing:
            raise ValueError(f"mean={self.mean!r} needs the inputs {FEATURE_ORDER} among feature_names, "
                             f"missing {missing}; pass feature_names or mean=None")
        th, thd, thdd = (X[:, names.index(k)] for k in FEATURE_ORDER)
        return mean_basis(th, thd, thdd)

    def _validate(self, X, y):
        if not (0.5 < float(self.pi) < 1.0):
            raise ValueError(f"pi must lie in (0.5, 1), got {self.pi!r}; 0.95 (the default) suits 20 Hz data")
        sem.check_chain_settings(self.window, self.n_iter, self.burn_in)
        for key in ("hyper_max_samples", "final_max_samples"):
            v = getattr(self, key)
            if not (isinstance(v, (int, np.integer)) and v >= 20):
                raise ValueError(f"{key} must be an integer >= 20 (samples a hyperparameter fit "
                                 f"uses), got {v!r}; the default is {HYPER_MAX_SAMPLES if key[0] == 'h' else FINAL_MAX_SAMPLES}")
        if self.mean not in MEANS:
            raise ValueError(f"mean must be one of {MEANS}, got {self.mean!r}")
        if self.label_threshold is not None and not 0.0 < float(self.label_threshold) < 1.0:
            raise ValueError(f"label_threshold must lie in (0, 1) or be None (chosen from the data), "
                             f"got {self.label_threshold!r}; 0.5 is the MAP label")
        if self.posterior not in POSTERIORS:
            raise ValueError(f"posterior must be one of {POSTERIORS}, got {self.posterior!r}")
        if self.chain_choice not in CHAIN_CHOICES:
            raise ValueError(f"chain_choice must be one of {CHAIN_CHOICES}, got {self.chain_choice!r}")
        if self.disturbance not in DISTURBANCES:
            raise ValueError(f"disturbance must be one of {DISTURBANCES}, got {self.disturbance!r}")
        if self.standstill_speed is not None and not float(self.standstill_speed) > 0:
            raise ValueError(f"standstill_speed must be > 0 rad/s or None (no standstill rule), "
                             f"got {self.standstill_speed!r}")
        if self.sampler not in sampler.SAMPLERS:
            raise ValueError(f"sampler must be 'ffbs' or 'gibbs', got {self.sampler!r}")
        bad = [s for s in self.inits if s not in INITIALISATIONS]
        if bad or len(self.inits) == 0:
            raise ValueError(f"inits must be a non-empty subset of {INITIALISATIONS}, got {self.inits!r}")
        X, y = sem.check_data(X, y, "X must be (n, d) and y (n,)")
        min_n = 4 * (2 * int(self.window) + 1)
        if X.shape[0] < min_n:
            raise ValueError(
                f"{X.shape[0]} samples are too few for window={self.window}; need at least "
                f"{min_n} (or reduce window)"
            )
        return X, y

    def _fit_gp(self, X, y, start: Hyperparameters | None, optimise: bool, max_iter: int,
                rng: np.random.Generator, project: bool = False, max_samples: int | None = None):
        """Nominal GP on (X, y) from hyperparameters ``start`` (None: GP defaults):
        optimised (on at most ``hyper_max_samples`` random samples) when
        ``optimise``, else kept; ``project``: a ProjectedProcess once the
        hyperparameters are fixed (``fit_on_subset``)."""
        floor = float(self.sigma_n_floor)
        if self.mean is not None:
            # the floor is in units of std(tau) and the GP standardises y = tau - h' beta
            floor = min(floor * self._tau_sd / max(float(np.std(y)), 1e-12), 0.5)

        def make(start, optimise):
            return _make_gp(self.gp_options, self.feature_names, floor, start,
                            objective=self.objective, max_iter=max_iter,
                            optimizer="L-BFGS-B" if optimise else None)
        cap = self.hyper_max_samples if max_samples is None else max_samples
        return fit_on_subset(make, X, y, start, optimise, cap, rng, project)

    def fit(self, X, y) -> "DisturbanceSEM":
        """Separate perturbed samples of ``X`` (n, d) (feature units, time-ordered)
        and ``tau`` = ``y`` (n,) (N m). Returns self.

        Fitted attributes: ``labels_`` (0/1, 1 = perturbed), ``membership_``
        (P(perturbed), mean of post-burn-in label draws of the kept chain), ``gp_``
        (GaussianProcess fitted on the nominal samples), ``sigma_d_`` (N m, std),
        ``trace_`` (tuple of SEMIteration, all chains), ``chains_`` (tuple of
        ChainSummary), ``best_chain_``, ``moving_`` (bool (n,), False at standstill),
        ``initial_gp_`` (all-data GP; a ProjectedProcess
        above ``exact_max_samples``).
        """
        X, y = self._validate(X, y)
        self._tau_sd = float(np.std(y))  # N m: the scale of sigma_n_floor
        with sem.blas_limit(self.blas_threads):
            return self._fit(X, y)

    def _sd_bounds(self, y, s_rob):
        if self.sigma_d_bounds is None:
            y_sd = max(float(np.std(y)), 1e-12)
            return (2.0 * s_rob, max(10.0 * y_sd, 4.0 * s_rob))
        sd_bounds = (float(self.sigma_d_bounds[0]), float(self.sigma_d_bounds[1]))
        if not (0 < sd_bounds[0] < sd_bounds[1] < np.inf):
            raise ValueError(
                f"sigma_d_bounds must be (low, high) in N m with 0 < low < high, got "
                f"{self.sigma_d_bounds!r}"
            )
        return sd_bounds

    def _starts(self, n, thr, rng, physics=None):
        for name in self.inits:  # lazily: random blocks draw after the previous chain
            if name == "all_nominal":
                yield name, np.zeros(n, np.int8)
            elif name == "threshold":
                yield name, thr
            elif name == "physics":
                yield name, physics()
            else:
                yield name, _random_blocks(n, max(int(self.window), 1), rng)

    def _velocity_column(self) -> int:
        names = list(self.feature_names or ())
        return names.index("theta_dot") if "theta_dot" in names else 1

    def _fit(self, X: np.ndarray, y: np.ndarray) -> "DisturbanceSEM":
        n = X.shape[0]
        rng = np.random.default_rng(self.random_state)
        window = int(self.window)
        # shared start: one GP on all samples, its leave-window-out residuals
        project = uses_projection(n, self.exact_max_samples)
        H = self._basis(X)
        y0 = y - explicit_mean(H, y, np.ones(n, bool))
        gp_all = self._fit_gp(X, y0, None, True, 200, rng, project)
        mu, var = leave_window_out(gp_all, X, np.ones(n, bool), window)
        r = y0 - mu
        s_rob = max(robust_scale(r), 1e-6 * max(float(np.std(y)), 1e-12))
        sd_bounds = self._sd_bounds(y, s_rob)
        thr = (np.abs(r - np.median(r)) > float(self.threshold_c) * s_rob).astype(np.int8)
        sd0 = float(np.std(r[thr == 1])) if np.count_nonzero(thr) > 1 else 5.0 * s_rob
        sd0 = float(np.clip(sd0, *sd_bounds))
        min_nominal = max(2 * (2 * window + 1), n // 4)
        refit = int(self.burn_in if self.hyper_refit_iters is None else self.hyper_refit_iters)

        def fit_gp(Xs, ys, start, optimise, rng):
            return self._fit_gp(Xs, ys, start, optimise, int(self.hyper_max_iter), rng, project)

        common = dict(sd_bounds=sd_bounds, window=window, refit_iters=refit, min_nominal=min_nominal,
                      basis=H)
        moving = standstill_mask(X[:, self._velocity_column()], self.standstill_speed)
        if np.count_nonzero(moving) < 2 * min_nominal:  # quasi-static data: no standstill rule
            moving = np.ones(n, bool)
        q_bounds = (0.05 * s_rob, sd_bounds[1])

        def make_model(chain):
            if self.disturbance == "walk":
                return WalkDisturbanceEmissions(X, y, fit_gp, gp_all.hyperparameters_, sd0, moving=moving,
                                                q=max(s_rob, q_bounds[0]), q_bounds=q_bounds, **common)
            return NominalDisturbanceEmissions(X, y, fit_gp, gp_all.hyperparameters_, sd0, moving=moving,
                                               correlated=self.disturbance == "ar", pi=float(self.pi), **common)
        physics = partial(physics_labels, X, y, self.feature_names, moving, float(self.threshold_c), thr)
        results = sem.run_chains(self._starts(n, thr, rng, physics), make_model, n_iter=self.n_iter,
                                 burn_in=self.burn_in, pi=float(self.pi), rng=rng,
                                 sampler=self.sampler)
        self._finish(X, y, results, rng, min_nominal, sd_bounds, moving, H)
        self.sigma_d_bounds_ = sd_bounds
        self.moving_ = moving
        self.initial_gp_ = gp_all
        self.residual_scale_ = s_rob
        return self

    def _choose_threshold(self, X, y, memb, hyper, sd, moving, sd_bounds, min_nominal, H, rng, fits):
        """``threshold.ThresholdChoice`` for P(perturbed) ``memb`` with the final GP's
        hyperparameters ``hyper`` (``label_threshold`` None), else None; ``fits`` gets each
        scored split's GP (``threshold.choose_threshold``)."""
        if self.label_threshold is not None:
            return None
        project = uses_projection(X.shape[0], self.exact_max_samples)
        return choose_threshold(
            memb, lambda Xs, ys: self._fit_gp(Xs, ys, hyper, False, 0, rng, project), X, y, moving,
            int(self.window), float(self.pi), sd_bounds, sd, min_nominal,
            None if H is None else (lambda train: explicit_mean(H, y, train)), fits=fits,
            correlated=self.disturbance in CORRELATED_SCORES)

    def _final_model(self, X, y, labels, res, rng, sd_bounds, moving, H):
        """(GP, sigma_d) refitted on the split ``labels`` (moving samples), and ``emissions_``:
        eq. (22) with them, leave-window-out, 0 at standstill."""
        nom = (labels == 0) & moving
        yd = y - explicit_mean(H, y, nom)
        gp = self._fit_gp(X[nom], yd[nom], res.model.hyper, True, 200, rng,
                          max_samples=int(self.final_max_samples))
        mu, var = leave_window_out(gp, X, nom, int(self.window), int(self.exact_max_samples))
        pert = (labels != 0) & moving
        r = yd - mu
        sd = fit_sigma_d(r[pert], var[pert], sd_bounds, res.model.sigma_d)
        self.emissions_ = np.zeros((X.shape[0], 2))
        self.emissions_[moving, 0] = gauss_loglik(r[moving], var[moving])
        if self.disturbance in CORRELATED:  # the push as a stationary AR(1) (learning.sem.correlated)
            self.emissions_[:, 1], self.ar_coef_ = perturbed_column(
                r, np.where(moving, var, np.inf), np.where(moving, labels, 0), sd, float(self.pi), True)
        else:
            self.emissions_[moving, 1] = gauss_loglik(r[moving], var[moving] + sd * sd)
            self.ar_coef_ = 0.0
        return gp, float(sd)

    def _finish(self, X, y, results, rng, min_nominal, sd_bounds, moving, H) -> None:
        """Fitted state from the kept chain (module doc): its split (draws' P(perturbed) >
        1/2, or > a given ``label_threshold``) -> final GP and sigma_d -> ``membership_``
        (``posterior``) -> the label threshold -> ``labels_`` (all nominal if too few nominal)."""
        best, scores, self.chain_choice_ = kept_chain(self, X, y, results, rng, min_nominal, sd_bounds, moving, H)
        res = results[best]
        draws = np.ascontiguousarray(res.membership[:, 1])
        first = MAP_THRESHOLD if self.label_threshold is None else float(self.label_threshold)
        split = _split(draws, first, min_nominal)
        gp, sd = self._final_model(X, y, split, res, rng, sd_bounds, moving, H)
        memb = draws
        if self.posterior == "final":  # the exact marginals under the final Theta (Rabiner 1989 forward-backward)
            memb = np.ascontiguousarray(sticky_marginals(self.emissions_, float(self.pi))[:, 1])
        fits = {}  # the threshold choice's GPs by nominal mask (exact ones when n <= exact_max_samples)
        self.threshold_choice_ = self._choose_threshold(X, y, memb, gp.hyperparameters_, sd, moving, sd_bounds,
                                                        min_nominal, H, rng, fits)
        thr = first if self.threshold_choice_ is None else self.threshold_choice_.chosen
        labels = _split(memb, thr, min_nominal)
        nom = (labels == 0) & moving
        if H is not None:  # gp_ predicts tau itself (its users know no explicit mean)
            gp = self._fit_gp(X[nom], y[nom], None, True, 200, rng,
                              max_samples=int(self.final_max_samples))
        elif not np.array_equal(nom, (split == 0) & moving):  # gp_ on labels_' nominal set, same hyperparameters
            known = fits.get(nom.tobytes()) if not uses_projection(X.shape[0], self.exact_max_samples) else None
            gp = known if known is not None else self._fit_gp(X[nom], y[nom], gp.hyperparameters_, False, 0, rng)
        self.chains_ = sem.summarise_chains(results, best, self.burn_in, scores)
        self.best_chain_ = best
        self.labels_ = labels
        self.membership_ = memb
        self.gp_ = gp
        self.sigma_d_ = float(sd)
        self.trace_ = tuple(it for r in results for it in r.trace)
