"""The nominal GP's leave-window-out predictions and its fits on a subset of samples.

A sample's emission comes from a GP trained on the nominal samples *outside* its window
t - window .. t + window (with plain leave-one-out a block predicts itself from its
neighbours in time).  Which solver: one rule, ``uses_projection`` at ``EXACT_MAX_SAMPLES``
(the exact GP's block-inverse formula at or below it, the projected process of
``learning.gp.inducing`` above).  Used by the SEM, the chain choice and the baselines.
"""
from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from .regressor import GaussianProcess
from .hyperparameters import Hyperparameters
from .block_leave_out import leave_window_out_exact
from .inducing import ProjectedProcess

__all__ = ["window_exclusions", "leave_window_out", "fit_on_subset", "projected", "uses_projection", "EXACT_MAX_SAMPLES",
           "HYPER_MAX_SAMPLES", "FINAL_MAX_SAMPLES"]


def window_exclusions(nominal: np.ndarray, window: int) -> np.ndarray:
    """For each sample t, the indices *into the nominal subset* of the nominal
    samples in t - window .. t + window, padded with -1; shape (n, 2 window + 1)."""
    nominal = np.asarray(nominal, dtype=bool)
    n, w = nominal.shape[0], int(window)
    # row t, column k: sample t - w + k, its place among the nominal samples, -1 if not nominal or
    # outside 0..n-1 (a -1 margin of w each side), as windows of one padded vector
    padded = np.full(n + 2 * w, -1, dtype=np.int64)
    padded[w:w + n] = np.where(nominal, np.cumsum(nominal) - 1, -1)
    return sliding_window_view(padded, 2 * w + 1).copy()


#: Training sets larger than this get their leave-window-out emissions from the
#: projected process (``learning.gp.inducing``) instead of the exact GP's n x n precision
#: matrix: O(n m^2) instead of O(n^3) per SEM iteration (docs/learning.md, scaling).
#: At or below it every result is the exact GP's.
EXACT_MAX_SAMPLES = 1000
#: Samples the chains' hyperparameter refits use at most, and the final nominal GP's
#: (``DisturbanceSEM.hyper_max_samples``, ``final_max_samples``; docs/learning.md).
HYPER_MAX_SAMPLES = 100
FINAL_MAX_SAMPLES = 400


def uses_projection(n_samples: int, exact_max: int = EXACT_MAX_SAMPLES) -> bool:
    """The one solver rule: a GP on more than ``exact_max`` samples answers through the
    projected process (learning/gp/inducing.py), on fewer exactly (docs/learning.md,
    "Scaling to thousands of samples")."""
    return int(n_samples) > int(exact_max)


def projected(gp: GaussianProcess) -> ProjectedProcess:
    """The projected process with ``gp``'s hyperparameters on its training set (same
    scalers, hence the same standardised units)."""
    return ProjectedProcess(gp.hyperparameters_).fit(gp.X_train_, gp.y_train_)


def leave_window_out(gp, X: np.ndarray, nominal: np.ndarray, window: int,
                     exact_max: int = EXACT_MAX_SAMPLES, query=None):
    """Predictive mean (N m) and variance (N m^2, noise included) of every sample
    from ``gp`` (fitted on ``X[nominal]``) without the nominal samples within
    +-``window`` of it.  An exact GP with more than ``exact_max`` training samples
    answers through its projected process (``projected``).  ``query`` (bool (n,)): the
    exact GP may leave the non-nominal samples outside it unpredicted (mean NaN, variance
    inf; ``block_leave_out.leave_window_out_exact``)."""
    if isinstance(gp, GaussianProcess) and uses_projection(gp.X_train_.shape[0], exact_max):
        gp = projected(gp)
    ex = window_exclusions(nominal, window)
    if isinstance(gp, ProjectedProcess):  # it reuses the training rows' features
        nominal = np.asarray(nominal, dtype=bool)
        return gp.predict_excluding(X, ex, include_noise=True,
                                    train_index=np.where(nominal, np.cumsum(nominal) - 1, -1))
    if isinstance(gp, GaussianProcess):  # the block form at the training samples (learning.gp.block_leave_out)
        return leave_window_out_exact(gp, X, nominal, ex, query)
    return gp.predict_excluding(X, ex, include_noise=True)


def fit_on_subset(make, X, y, start: Hyperparameters | None, optimise: bool, max_samples: int,
                  rng: np.random.Generator, project: bool = False):
    """A GP on (X, y): ``make(start, optimise)`` gives the unfitted GaussianProcess.
    With ``optimise`` and more than ``max_samples`` samples the hyperparameters are
    optimised on a seeded random subset of that many and carried over to the whole
    set's scalers; else optimised (or kept) on all.  ``project``: the kept
    hyperparameters are used by a ``ProjectedProcess`` instead of an exact GP."""
    n, cap = X.shape[0], int(max_samples)
    if optimise and n > cap:
        sub = np.sort(rng.choice(n, size=cap, replace=False))
        # the subset's optimum only (its kernel matrix is not factorised: nothing uses it)
        hp, x_scale, y_scale = make(start, True).fitted_hyperparameters(X[sub], y[sub])
        # carry the physical hyperparameters over to the full set's scalers
        xs = X.std(axis=0)
        xs[xs <= 0] = 1.0
        ys = float(y.std()) or 1.0
        start, optimise = hp.rescaled(x_scale / xs, y_scale / ys), False
    if project and not optimise and start is not None:
        return ProjectedProcess(start).fit(X, y)
    return make(start, optimise).fit(X, y)
