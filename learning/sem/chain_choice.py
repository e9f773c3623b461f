"""Which SEM chain ``DisturbanceSEM`` keeps: a stated criterion on common ground (issue 18).

The chains of ``DisturbanceSEM`` start from different labels and may settle on different
splits of the data. Before issue 18 the chain with the highest mean complete-data
objective log p(tau, w | Theta_c) was kept (``sem.best_chain``). That objective scores
each chain's labels with the chain's *own* GP hyperparameters Theta_c, and a chain that
has absorbed a push into its nominal GP has also fitted hyperparameters (longer velocity
length scales, docs/learning.md) under which its split looks as good as the true one: on
the tuning box it kept a wrong chain where a right one existed on 4 of 40 datasets.

The criterion here (``CHAIN_CRITERION``) compares the chains' splits on common ground:

1. **common hyperparameters** Theta_0, maximising the GP's log marginal likelihood (R&W
   eq. 5.8) on the samples that *every* chain calls nominal (and that move): a sample
   one chain absorbs and another flags is left out, so Theta_0 is fitted on data no chain
   disputes;
2. for each chain c, its split w_c (P(perturbed) > 1/2 under its post-burn-in draws), the
   nominal GP with Theta_0 on its moving nominal samples, sigma_d by maximum likelihood
   on its perturbed ones, and the **held-out predictive log-likelihood** of every moving
   sample, each predicted by the leave-window-out emissions of paper eq. (22) (without
   the nominal samples within +-window of it), the labels summed out by the forward
   recursion of the sticky chain:  L_c = log sum_w p(w) prod_t p(tau_t | w_t, Theta_0, w_c);
3. the chain with the highest L_c is kept (on a tie, the one of highest objective).

Its planted test (tests/learning/test_chain_choice.py) builds two splits of one dataset,
the true one and the one that swaps a push with the unpushed visit of the same state, and
plants the push on either visit: the criterion picks the true split both ways.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .disturbance import fit_sigma_d
from ..gp.leave_out import leave_window_out, uses_projection
from .mean_model import FEATURE_ORDER, explicit_mean, mean_basis
from ..robust import robust_scale
from .selection import heldout_loglik
from .engine import best_chain, gauss_loglik
from .correlated import CORRELATED, CORRELATED_SCORES, perturbed_column

__all__ = ["CHAIN_CRITERION", "ChainChoice", "choose_chain", "split_score", "split_key", "physics_start",
           "physics_labels", "kept_chain"]

CHAIN_CRITERION = ("held-out predictive log-likelihood of the moving samples (leave-window-out emissions of "
                   "eq. (22), labels summed out) of each chain's split, under common GP hyperparameters fitted on "
                   "the samples every chain calls nominal")


@dataclass(frozen=True)
class ChainChoice:
    """``chosen`` (chain index), ``scores`` (nats per chain, ``CHAIN_CRITERION``),
    ``common_samples`` (the samples Theta_0 was fitted on), ``criterion``."""
    chosen: int
    scores: tuple
    common_samples: int
    criterion: str = CHAIN_CRITERION


def split_key(labels, moving, sd_start) -> bytes:
    """What ``split_score`` of ``labels`` depends on besides the fixed arguments: the moving perturbed
    samples (the moving nominal ones are the rest; a standstill sample's label enters nothing) and,
    when there are none, ``sd_start`` (then sigma_d).  Equal keys, equal scores bit for bit."""
    pert = (np.asarray(labels) != 0) & moving
    return pert.tobytes() + (b"" if pert.any() else repr(float(sd_start)).encode())


def split_score(fit_gp, X, y, labels, moving, window: int, pi: float, sd_bounds, sd_start, mean=None,
                fits: dict | None = None, correlated: bool = False) -> float:
    """L (nats) of one split ``labels`` (0/1): the GP ``fit_gp(X_nom, y_nom)`` (fixed
    hyperparameters) on the moving nominal samples, sigma_d fitted on the moving
    perturbed ones, leave-window-out emissions of every moving sample, forward recursion.
    ``mean(train)`` is the explicit mean h' beta fitted on ``train`` (None: zero); ``fits``:
    the GP is stored there under the nominal mask's bytes (for a caller that needs it again)."""
    nom = (labels == 0) & moving
    pert = (labels != 0) & moving
    yd = y if mean is None else y - mean(nom)
    gp = fit_gp(X[nom], yd[nom])
    if fits is not None:
        fits[nom.tobytes()] = gp
    mu, var = leave_window_out(gp, X, nom, int(window))
    r = yd - mu
    sd = fit_sigma_d(r[pert], var[pert], sd_bounds, sd_start)
    ll = np.zeros((len(y), 2))
    ll[moving, 0] = gauss_loglik(r[moving], var[moving])
    if correlated:  # the push as a stationary AR(1), its coefficient fitted on the split
        ll[:, 1] = perturbed_column(r, np.where(moving, var, np.inf), np.where(moving, labels, 0), sd, pi, True)[0]
    else:
        ll[moving, 1] = gauss_loglik(r[moving], var[moving] + sd * sd)
    return heldout_loglik(ll, moving, pi)


def choose_chain(results, fit_common, fit_fixed, X, y, moving, window: int, pi: float, sd_bounds,
                 min_common: int, mean=None, correlated: bool = False) -> ChainChoice:
    """``ChainChoice`` among the ``sem.ChainResult`` s ``results`` (module doc).
    ``fit_common(X, y, start)`` optimises hyperparameters from ``start``;
    ``fit_fixed(X, y, hyper)`` keeps ``hyper``. With fewer than ``min_common`` undisputed
    samples, Theta_0 is the hyperparameters of the chain of highest objective."""
    results = list(results)
    splits = [(np.asarray(r.membership)[:, 1] > 0.5).astype(np.int8) for r in results]
    if len(results) == 1:
        return ChainChoice(0, (float("nan"),), 0)
    first = results[best_chain(results)]
    common = np.asarray(moving, bool).copy()
    for s in splits:
        common &= s == 0
    hyper = first.model.hyper
    if int(common.sum()) >= int(min_common):
        yc = y if mean is None else y - mean(common)
        hyper = fit_common(X[common], yc[common], hyper).hyperparameters_
    scored = {}  # chains whose splits differ at standstill samples only score the same: once (split_key)
    for r, s in zip(results, splits):
        key = split_key(s, moving, r.model.sigma_d)
        if key not in scored:
            scored[key] = split_score(lambda Xs, ys: fit_fixed(Xs, ys, hyper), X, y, s, moving, window, pi,
                                      sd_bounds, r.model.sigma_d, mean, correlated=correlated)
    scores = tuple(scored[split_key(s, moving, r.model.sigma_d)] for r, s in zip(results, splits))
    top = max(scores)  # a tie (the same split) goes to the chain of highest objective
    tied = [c for c, v in enumerate(scores) if v >= top - 1e-9]
    return ChainChoice(max(tied, key=lambda c: results[c].objective), scores, int(common.sum()))


def physics_start(H, y, moving, c: float, rounds: int = 3) -> np.ndarray:
    """Start labels (0/1 int8) from the load's physics alone: tau regressed on the basis
    ``H`` (n, p) (``mean_model.mean_basis``: gravity, inertia, viscous, Coulomb and
    Stribeck terms) by least squares trimmed ``rounds`` times at ``c`` robust sigmas
    over the moving samples; a moving sample whose residual exceeds ``c`` robust sigmas
    starts perturbed.  A linear model of a few physical terms cannot bend through a push
    the way a GP fitted on all samples can, so this chain starts from another basin."""
    moving = np.asarray(moving, bool)
    keep = moving.copy()
    out = np.zeros(len(y), bool)
    for _ in range(int(rounds)):
        beta = np.linalg.lstsq(H[keep], y[keep], rcond=None)[0]
        r = y - H @ beta
        med = float(np.median(r[moving]))
        s = max(robust_scale(r[moving]), 1e-12)
        out = moving & (np.abs(r - med) > float(c) * s)
        keep = moving & ~out
    return out.astype(np.int8)


def physics_labels(X, y, feature_names, moving, c: float, fallback) -> np.ndarray:
    """``physics_start`` on the basis of the inputs theta, theta_dot, theta_ddot of ``X``
    (by ``feature_names``); ``fallback`` (labels) when they are not among the inputs."""
    names = list(feature_names or FEATURE_ORDER)
    if any(k not in names for k in FEATURE_ORDER):
        return fallback
    return physics_start(mean_basis(*(X[:, names.index(k)] for k in FEATURE_ORDER)), y, moving, c)


def kept_chain(est, X, y, results, rng, min_nominal, sd_bounds, moving, H):
    """(index, scores, ChainChoice) of the chain a fitted ``DisturbanceSEM`` ``est`` keeps by
    its ``chain_choice``: ``choose_chain`` with its GP fits ("heldout"), or the highest mean
    objective ("objective": scores and ChainChoice None)."""

    if est.chain_choice == "objective":
        return best_chain(results), None, None
    project = uses_projection(X.shape[0], est.exact_max_samples)
    choice = choose_chain(
        results, lambda Xs, ys, h: est._fit_gp(Xs, ys, h, True, int(est.hyper_max_iter), rng, project),
        lambda Xs, ys, h: est._fit_gp(Xs, ys, h, False, 0, rng, project), X, y, moving, int(est.window),
        float(est.pi), sd_bounds, min_nominal, None if H is None else (lambda train: explicit_mean(H, y, train)),
        correlated=getattr(est, "disturbance", "white") in CORRELATED_SCORES)
    return choice.chosen, choice.scores, choice
