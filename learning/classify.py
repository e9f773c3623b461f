"""One-call classification of a dataset (paper Sec. VII-A), for scenarios and CLI."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dataset import Dataset
from .features import FEATURE_SETS, make_features
from .gp import GaussianProcess
from .metrics import Confusion, confusion
from .multimodal import DisturbanceSEM, SEMIteration

__all__ = ["ClassificationResult", "classify", "sem_hyperparameters"]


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


def classify(dataset: Dataset, feature_set: str = "nominal", seed: int = 0,
             **config) -> ClassificationResult:
    """Separate perturbed samples of ``dataset`` with ``DisturbanceSEM``.

    ``feature_set`` is "nominal" or "augmented" (adds sgn(theta_dot), paper Sec.
    VII-B); ``seed`` seeds the sampler (the scenario CLI's ``--seed``; passed on as
    the estimator's ``random_state``, the scikit-learn name every estimator
    constructor in ``learning`` uses); ``config`` goes to ``DisturbanceSEM``.
    """
    if "random_state" in config:
        raise TypeError("classify takes seed=..., which it passes to DisturbanceSEM as "
                        "random_state; do not pass random_state too")
    if not isinstance(dataset, Dataset):
        raise TypeError(f"classify needs a learning.Dataset, got {type(dataset).__name__}")
    if feature_set not in FEATURE_SETS:
        raise ValueError(f"unknown feature_set {feature_set!r}; use one of {sorted(FEATURE_SETS)}")
    X = make_features(dataset, feature_set)
    config.setdefault("feature_names", FEATURE_SETS[feature_set])
    sem = DisturbanceSEM(random_state=seed, **config).fit(X, dataset.tau)
    conf = None if dataset.label is None else confusion(sem.labels_, dataset.label)
    return ClassificationResult(
        labels=sem.labels_, membership=sem.membership_, gp=sem.gp_,
        hyperparameters=sem_hyperparameters(sem), trace=sem.trace_,
        feature_set=feature_set, confusion=conf, sem=sem,
    )
