"""One-call classification of a dataset (paper Sec. VII-A), for scenarios and CLI."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dataset import Dataset
from .features import FEATURE_SETS, make_features
from .gp.regressor import GaussianProcess
from .metrics import Confusion, confusion
from .sem.multimodal import LABEL_THRESHOLD, DisturbanceSEM
from .sem.engine import SEMIteration
from .rates import prior_per_sample
from .sem.selection import CANDIDATES, MEAN_CANDIDATES, select_fit
from scipy.optimize import linear_sum_assignment
from .sem.engine import blas_limit
from .sem.mode_selection import PERTURBED_RULE, SELECTION_RULE, fit_modes, perturbed_evidence, select_modes
from .sem.physical_modes import physical_basis

__all__ = ["ClassificationResult", "classify", "EXPLICIT_MEAN_OPTIONS", "CLASSIFY_HYPER_MAX_SAMPLES", "sem_hyperparameters", "ModeClassification", "classify_modes",
           "mode_accuracy", "MODE_PI_20HZ"]


@dataclass(frozen=True)
class ClassificationResult:
    """Outcome of ``classify``.

    ``labels`` 0/1 (1 = perturbed), ``membership`` P(perturbed), ``gp`` the nominal
    GaussianProcess, ``hyperparameters`` (see ``sem_hyperparameters``), ``trace``
    the SEM iterations of all chains, ``confusion`` against the dataset's labels
    (None when it has none), ``sem`` the fitted DisturbanceSEM.
    """

    labels: np.ndarray
    membership: np.ndarray
    gp: GaussianProcess
    hyperparameters: dict
    trace: tuple[SEMIteration, ...]
    feature_set: str
    confusion: Confusion | None
    sem: DisturbanceSEM
    selection: object = None  # learning.sem.selection.Selection with select="auto", else None


def sem_hyperparameters(sem: DisturbanceSEM) -> dict:
    """Hyperparameters of a fitted DisturbanceSEM, JSON-ready (paper Table I form).

    Keys: ``lengthscale`` (list, one dict per feature: ``standardised`` in units of
    that input's training std, ``physical`` in the feature's unit, and the paper
    convention sqrt(2) x physical), ``sigma_y``, ``sigma_n``, ``sigma_d`` (each a dict
    with ``standardised`` = in units of std(tau) on the nominal set, ``physical`` in
    N m; all standard deviations), plus ``convention`` and the scalers.
    """
    hp = sem.gp_.hyperparameters()
    hp["sigma_d"] = {
        "standardised": sem.sigma_d_ / sem.gp_.y_scale_,
        "physical": sem.sigma_d_,
        "unit": "N m",
        "bounds_physical": list(sem.sigma_d_bounds_),
    }
    hp["convention"] += (
        "; sigma_d is the standard deviation of the perturbed mode's extra noise "
        "(paper Sec. V: perturbed tau ~ N(mu, Sigma + sigma_d^2))"
    )
    return hp


#: The hard-regime options of DisturbanceSEM (docs/sweeps.md "The hard regime"): the
#: explicit rigid-body mean, labels at P(perturbed) > 0.9, standstill below 0.05 rad/s.
#: Not the default: the reference protocol keeps fewer unperturbed samples with them
#: (C1 kept 0.998 -> 0.984, caught 0.984 -> 0.979) and the exported GP changes
#: (tests/scenarios/test_passivity_verdicts.py: the sgn GP's feedforward turns passive).
EXPLICIT_MEAN_OPTIONS = {"mean": "rigid-body", "label_threshold": LABEL_THRESHOLD, "standstill_speed": 0.05}
#: Samples of the chains' hyperparameter refits with the explicit mean (DisturbanceSEM's
#: own default, 100, took hard-regime seeds 700-719 from kept 0.961 / caught 0.970 to
#: 0.920 / 0.979, caught at 95 % kept 0.967 -> 0.722; 200: 0.951 / 0.977 / 0.921).
CLASSIFY_HYPER_MAX_SAMPLES = 400


#: ``classify(select=...)``: None (the options as given), "standstill" (the standstill rule
#: chosen from the data) or "auto" (the standstill rule and the explicit mean), by the
#: held-out predictive likelihood of ``learning.sem.selection``.
SELECT = (None, "standstill", "auto")


def classify(dataset: Dataset, feature_set: str = "nominal", seed: int = 0, select: str | None = None,
             **config) -> ClassificationResult:
    """Separate perturbed samples of ``dataset`` with ``DisturbanceSEM``.

    ``feature_set`` is "nominal" or "augmented" (adds sgn(theta_dot), paper Sec.
    VII-B); ``seed`` seeds the sampler (the scenario CLI's ``--seed``; passed on as
    the estimator's ``random_state``, the scikit-learn name every estimator
    constructor in ``learning`` uses); ``config`` goes to ``DisturbanceSEM``; with an
    explicit ``mean`` (e.g. ``**EXPLICIT_MEAN_OPTIONS``) ``hyper_max_samples`` defaults
    to ``CLASSIFY_HYPER_MAX_SAMPLES`` and ``label_threshold`` to ``LABEL_THRESHOLD``.
    ``select`` (``SELECT``): fit every candidate of ``learning.sem.selection`` and keep the one
    the held-out predictive likelihood prefers (``selection`` of the result records it).
    """
    if select not in SELECT:
        raise ValueError(f"select must be one of {SELECT}, got {select!r}")
    if "random_state" in config:
        raise TypeError("classify takes seed=..., which it passes to DisturbanceSEM as "
                        "random_state; do not pass random_state too")
    if not isinstance(dataset, Dataset):
        raise TypeError(f"classify needs a learning.Dataset, got {type(dataset).__name__}")
    if feature_set not in FEATURE_SETS:
        raise ValueError(f"unknown feature_set {feature_set!r}; use one of {sorted(FEATURE_SETS)}")
    X = make_features(dataset, feature_set)
    config.setdefault("feature_names", FEATURE_SETS[feature_set])

    def fit(options):
        opts = dict(config, **options)
        if opts.get("mean") is not None:
            opts.setdefault("hyper_max_samples", CLASSIFY_HYPER_MAX_SAMPLES)
            if select is not None:  # the explicit mean's threshold (chosen on the hard regime's tuning seeds)
                opts.setdefault("label_threshold", LABEL_THRESHOLD)
        return DisturbanceSEM(random_state=seed, **opts).fit(X, dataset.tau)
    chosen = None
    if select is None:
        sem = fit({})
    else:
        cands = CANDIDATES if select == "standstill" else MEAN_CANDIDATES
        clash = sorted({k for c in cands for k in c} & set(config))
        if clash:
            raise ValueError(f"select={select!r} chooses {clash} itself; do not pass them too")
        sem, chosen = select_fit(fit, dataset.theta_dot, float(config.get("pi", 0.95)), cands)
    conf = None if dataset.label is None else confusion(sem.labels_, dataset.label)
    return ClassificationResult(
        labels=sem.labels_, membership=sem.membership_, gp=sem.gp_,
        hyperparameters=sem_hyperparameters(sem), trace=sem.trace_,
        feature_set=feature_set, confusion=conf, sem=sem, selection=chosen,
    )


#: Stay probability of the mode prior per 20 Hz sample: one change per 10 s expected
#: (a payload stays on for seconds; the identify protocol changes it every 10 s).
MODE_PI_20HZ = 0.995


@dataclass(frozen=True)
class ModeClassification:
    """Outcome of ``classify_modes`` (paper Sec. IV with K payload modes).

    ``n_modes`` K; ``labels`` (n,) mode in 0..K-1 (modes ordered by ascending m g r),
    ``membership`` (n, K) P(mode) from the kept chain's draws; ``perturbed`` (n,) 0/1
    and ``p_perturbed`` (n,) with ``perturbed_state``, else None; ``gps`` one
    GaussianProcess per mode, fitted on its unperturbed samples; ``gravity_gains``
    (K,) N m (the rigid-body start's m g r per mode); ``selection`` the records of
    ``select_modes`` for ``--modes auto`` (else None); ``accuracy`` against the
    dataset's ``mode`` after the best permutation and ``confusion`` (K x K, rows the
    true mode) when the dataset has one.
    """

    n_modes: int
    labels: np.ndarray
    membership: np.ndarray
    perturbed: np.ndarray | None
    p_perturbed: np.ndarray | None
    gps: tuple
    gravity_gains: tuple
    coefficients: tuple  # per mode, the 6 rigid-body betas (learning.rigid_body), N m per basis unit
    feature_set: str
    selection: list | None
    accuracy: float | None
    permutation: tuple | None
    confusion: np.ndarray | None
    choices: dict | None = None  # how K and the perturbed state were chosen (classify_modes)


def mode_accuracy(labels: np.ndarray, truth: np.ndarray, K: int) -> tuple[float, tuple, np.ndarray]:
    """Accuracy of ``labels`` against ``truth`` (samples with truth >= 0) after the best
    relabelling (scipy's linear_sum_assignment on the confusion), the permutation
    (found label -> true mode) and the K x K confusion (rows: true mode, columns:
    found label after the permutation)."""
    ok = truth >= 0
    Kt = max(K, int(truth[ok].max()) + 1 if np.any(ok) else K)
    C = np.zeros((Kt, Kt), dtype=np.int64)
    np.add.at(C, (truth[ok], labels[ok]), 1)
    rows, cols = linear_sum_assignment(-C)
    perm = np.arange(Kt)
    perm[cols] = rows
    mapped = np.zeros_like(C)
    for j in range(Kt):
        mapped[:, perm[j]] = C[:, j]
    acc = float(np.trace(mapped) / max(C.sum(), 1))
    return acc, tuple(int(p) for p in perm[:K]), mapped


def classify_modes(dataset: Dataset, n_modes: int | str = 3, *, perturbed: bool | str = False,
                   feature_set: str = "augmented", seed: int = 0, pi: float | None = None,
                   fit_gps: bool = True, blas_threads: int | None = 1) -> ModeClassification:
    """Find ``n_modes`` payload modes (or ``"auto"``: ``mode_selection.select_modes``
    over 1-4, among the very fits ``n_modes=K`` makes) in a time-ordered dataset, with a
    perturbed state when ``perturbed`` (``"auto"``: when ``perturbed_evidence`` on the
    nominal fit calls for it), and fit one GP per mode on its samples (the M-step of
    paper Sec. IV-C, eq. (19), on the final labels).

    Labels come from the sticky switching regression on the rigid-body basis
    (``learning.sem.physical_modes``) run by the SEM engine; ``pi`` defaults to
    ``MODE_PI_20HZ`` at the dataset's rate.  ``fit_gps=False`` leaves ``gps`` empty
    (evaluations of the labels only).  ``choices`` records both decisions.
    """
    if perturbed not in (True, False, "auto"):
        raise ValueError(f"perturbed must be True, False or 'auto', got {perturbed!r}")
    X = make_features(dataset, feature_set)
    y = dataset.tau
    h = float(np.median(np.diff(dataset.t)))
    pi = prior_per_sample(MODE_PI_20HZ, h) if pi is None else float(pi)
    with blas_limit(blas_threads):
        fit, choices = _mode_fit(X, y, n_modes, perturbed, pi, seed)
        K = fit.n_modes
        labels, membership = fit.modes, fit.membership
        gains = tuple(fit.gravity_gains)
        coefs = tuple(tuple(float(c) for c in row) for row in fit.model.coef_) if K > 1 else ()
        pert = ppert = None
        if fit.perturbed:  # product states s = p K + k: P(perturbed) and P(mode) are its marginals
            ppert = membership[:, K:].sum(axis=1)
            membership = membership[:, :K] + membership[:, K:]
            pert = (ppert > 0.5).astype(np.int8)
        nominal = (pert == 0) if pert is not None else np.ones(len(y), bool)
        gps = _mode_gps(X, y, labels, coefs, nominal, feature_set, K) if fit_gps else ()
    acc = perm = conf = None
    if dataset.mode is not None:
        acc, perm, conf = mode_accuracy(labels, dataset.mode, K)
    for a in (labels, membership, pert, ppert, conf):
        if a is not None:
            a.setflags(write=False)
    return ModeClassification(K, labels, membership, pert, ppert, gps, gains, coefs, feature_set,
                              choices.get("n_modes", {}).get("candidates"), acc, perm, conf, choices)


def _mode_fit(X, y, n_modes, perturbed, pi: float, seed: int):
    """(ModeFit, choices) for ``classify_modes``: the perturbed state decided first
    (given, or ``perturbed_evidence`` on the nominal fit: of ``n_modes``, or the one
    ``select_modes`` picks), then K (given, or ``select_modes``)."""
    def fit(with_pert):
        if n_modes == "auto":
            return select_modes(X, y, perturbed=with_pert, pi=pi, seed=seed)
        return fit_modes(X, y, int(n_modes), perturbed=with_pert, pi=pi, seed=seed), None

    choices = {}
    if perturbed == "auto":
        nominal, records = fit(False)
        evidence = perturbed_evidence(X, y, nominal, pi=pi)
        choices["perturbed"] = dict(chosen_by="evidence", **evidence)
        if evidence["added"]:
            chosen, records = fit(True)
        else:
            chosen = nominal
    else:
        chosen, records = fit(bool(perturbed))
        choices["perturbed"] = dict(chosen_by="given", added=bool(perturbed), rule=PERTURBED_RULE)
    choices["n_modes"] = (dict(chosen_by="auto", rule=SELECTION_RULE, candidates=records) if records is not None
                          else dict(chosen_by="given", bic=chosen.bic, log_likelihood=chosen.log_likelihood))
    return chosen, choices


def _transported(X, y, labels, coefs, k: int) -> np.ndarray:
    """Every sample carried into mode k by the rigid-body difference of the modes,
    y_t - phi_t' (beta_{w_t} - beta_k) (N m): mode k's GP then sees the whole run, not
    only its own third of it (a GP on one mode's 200-400 samples fitted length scales
    of 0.3-89 in the feature units and rendered zero impedance with 0.24 N m RMS where
    the transported one gives 0.07, docs/learning.md)."""
    B = np.asarray(coefs, dtype=float)
    return y - np.einsum("ij,ij->i", physical_basis(X), B[labels] - B[k])


#: L-BFGS-B iterations of the modes after the first, warm-started from its
#: hyperparameters: the transported data differ between modes only by the rigid-body
#: difference (bench_kmodes, K = 3 at n = 1000: 10.6 s with three full fits, 7.1 s so).
WARM_MAX_ITER = 15
def _mode_gps(X, y, labels, coefs, nominal, feature_set, K) -> tuple:
    """One GP per mode: on the samples transported into it (with rigid-body
    coefficients), else on its own samples; modes after the first start from the
    first's hyperparameters."""
    gps, start = [], None
    for k in range(K):
        target = _transported(X, y, labels, coefs, k) if coefs else y
        mask = nominal if coefs else (labels == k) & nominal
        gps.append(_mode_gp(X, target, mask, feature_set, start))
        start = gps[0].hyperparameters_
    return tuple(gps)


def _mode_gp(X, y, mask, feature_set, start=None) -> GaussianProcess:
    """One mode's GP on its samples (at least 10; else on all samples), from ``start``
    (Hyperparameters, warm: ``WARM_MAX_ITER`` iterations) or the defaults."""
    if np.count_nonzero(mask) < 10:
        mask = np.ones(len(y), bool)
    opts = dict(feature_names=FEATURE_SETS[feature_set])
    if start is not None:
        opts.update(start.as_kwargs(), max_iter=WARM_MAX_ITER)
    return GaussianProcess(**opts).fit(X[mask], y[mask])
