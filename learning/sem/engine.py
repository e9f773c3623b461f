"""The stochastic-EM engine shared by the multimodal estimators (paper Sec. IV-V).

Stochastic EM (paper Sec. IV-A, Celeux & Diebolt 1992) over a time-ordered sequence
with a latent label w_t in 0..K-1 per sample alternates, in one chain,

1. emissions given labels: an *emission model* refits its parameters Theta on the
   partition the labels induce (paper Sec. IV-C, eq. (19); Sec. V for the
   disturbance model) and returns the per-sample log-likelihoods
   log p(tau_t | w_t = k, Theta), an (n, K) array;
2. labels by forward filtering, backward sampling (``sampler.ffbs_k_state``) under those
   emissions: an exact draw of the whole sequence from p(w | tau, Theta) (paper Sec.
   IV-A, eq. (11)) instead of the single-site Gibbs sweep of Sec. IV-B, eq. (15),
   which is kept (``sampler.gibbs_two_state``, K = 2) to compare mixing;
3. the parameters are refitted on the drawn labels in the next iteration.

The time prior is the sticky chain of paper Sec. IV-B, eq. (16), generalised to K
states so that each row of the transition matrix sums to one: p(w_0) = 1/K,
p(w_t | w_{t-1}) = pi if equal else (1 - pi)/(K - 1) (for K = 2 the paper's pi and
1 - pi). Several chains start from different labels; the one with the highest mean
complete-data objective log p(tau, w | Theta) = sum_t log p(tau_t | w_t, Theta) +
log p(w) over its post-burn-in iterations is kept (``best_chain``). No ground truth
is used.

An emission model is any object with the ``EmissionModel`` protocol; the estimators
(``learning.sem.multimodal.DisturbanceSEM``, ``learning.sem.physical_modes``) are built from
one each. Measurements behind the defaults: docs/learning.md.
"""
from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from typing import Callable, Iterable, Protocol, runtime_checkable

import numpy as np

from .ar_filter import ar_filter_loglik
from .sampler import draw as draw_labels, log_prior

try:  # optional: installed with scikit-learn, not a hard dependency
    from threadpoolctl import threadpool_limits as _threadpool_limits
except ImportError:  # pragma: no cover
    _threadpool_limits = None

__all__ = [
    "EmissionModel",
    "SEMIteration",
    "ChainSummary",
    "ChainResult",
    "gauss_loglik",
    "ar_disturbance_loglik",
    "complete_data_objective",
    "check_chain_settings",
    "check_data",
    "run_chain",
    "run_chains",
    "best_chain",
    "summarise_chains",
    "blas_limit",
]

_LOG_2PI = math.log(2.0 * math.pi)


@runtime_checkable
class EmissionModel(Protocol):
    """What the chain runner needs of a model (one instance per chain).

    ``n_states`` is K; ``perturbed_state`` the index of the perturbed state (paper
    Sec. V) or None. ``fit(labels, iteration, rng)`` refits the parameters on the
    partition of ``labels`` (n,) and returns log p(tau_t | w_t = k) as (n, K);
    ``accept(labels)`` says whether a drawn sequence may be kept (else the chain keeps
    its labels); ``parameters()`` gives the fields ``hyperparameters`` and
    ``sigma_d`` of the iteration record.
    """

    n_states: int
    perturbed_state: int | None

    def fit(self, labels: np.ndarray, iteration: int,
            rng: np.random.Generator) -> np.ndarray: ...

    def accept(self, labels: np.ndarray) -> bool: ...

    def parameters(self) -> dict: ...


@dataclass(frozen=True)
class SEMIteration:
    """State of one chain after one SEM iteration.

    ``labels`` are the labels the parameters were fitted on; ``log_likelihood`` the
    complete-data objective log p(tau, w | Theta) for them; ``counts`` the samples per
    state; ``hyperparameters`` the emission model's GP hyperparameters (standardised
    units: a dict lengthscale tuple, sigma_y, sigma_n for the disturbance model, a
    tuple of (lengthscale, sigma_y, sigma_n) per mode for K modes); ``flip_rate`` the
    fraction of labels the following draw changed; ``sigma_d`` (N m, standard
    deviation) and ``n_perturbed`` only for a model with a perturbed state (else None).
    """

    chain: int
    iteration: int
    labels: np.ndarray
    log_likelihood: float
    hyperparameters: object
    flip_rate: float
    counts: tuple = ()
    sigma_d: float | None = None
    n_perturbed: int | None = None


@dataclass(frozen=True)
class ChainSummary:
    """One chain: its initialisation, mean post-burn-in objective and mixing;
    ``n_perturbed`` (samples with P(perturbed) > 1/2) is None without a perturbed state;
    ``choice_score`` the criterion the chain was kept by when not its objective
    (``learning.sem.chain_choice``), else None."""

    chain: int
    init: str
    objective: float
    n_perturbed: int | None
    mean_flip_rate: float
    selected: bool
    choice_score: float | None = None


@dataclass(frozen=True)
class ChainResult:
    """What ``run_chain`` returns: the ``trace``, ``membership`` (n, K) (label
    frequencies of the post-burn-in draws), ``objective`` (their mean complete-data
    objective), the last drawn ``labels`` and the ``model`` in its final state."""

    chain: int
    init: str
    trace: tuple
    membership: np.ndarray
    objective: float
    labels: np.ndarray
    model: EmissionModel


# --------------------------------------------------------------------- checks
def check_chain_settings(window, n_iter, burn_in) -> None:
    """ValueError unless window >= 0 and 0 <= burn_in < n_iter."""
    if int(window) < 0:
        raise ValueError(f"window must be >= 0 samples, got {window!r}")
    if not (0 <= int(burn_in) < int(n_iter)):
        raise ValueError(f"need 0 <= burn_in < n_iter, got burn_in={burn_in}, n_iter={n_iter}")


def check_data(X, y, shape_message: str):
    """(X, y) as float arrays, (n, d) and (n,), finite; else ValueError."""
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    if X.ndim != 2 or y.ndim != 1 or X.shape[0] != y.shape[0]:
        raise ValueError(f"{shape_message}, got {X.shape} and {y.shape}")
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(y))):
        raise ValueError("X and y must be finite; remove NaN/inf samples first")
    return X, y


def blas_limit(threads: int | None):
    """Context limiting BLAS to ``threads`` (threadpoolctl when installed; None: no
    limit). The matrices are small (n ~ 300), so one thread is faster (docs/learning.md)."""
    if threads is not None and _threadpool_limits is not None:
        return _threadpool_limits(limits=int(threads), user_api="blas")
    return contextlib.nullcontext()


# ---------------------------------------------------------------- likelihoods
def gauss_loglik(r: np.ndarray, var: np.ndarray) -> np.ndarray:
    """log N(r; 0, var) elementwise."""
    return -0.5 * (_LOG_2PI + np.log(var) + r * r / var)


def ar_disturbance_loglik(r, var, s0_sq: float, a: float, q, pi_p: float, q_weights=None) -> np.ndarray:
    """log p(r_t | perturbed at t, r_0..t-1) of a residual r (n,) with white noise of
    variance ``var`` (n,) and, while perturbed, a time-correlated disturbance d_t:

        r_t = d_t + e_t,  d_t = a d_{t-1} + u_t,  u_t ~ sum_i w_i N(0, q_i)  (within a push)
        d_t ~ N(0, s0_sq)                                                 (entering a push)

    with the two-state sticky chain (stay ``pi_p``) nominal <-> perturbed; ``q`` one
    step variance or several with ``q_weights`` (a push holds still, then moves fast).
    A switching Kalman filter with one Gaussian per state (GPB1, Bar-Shalom & Li 1993,
    Sec. 11.6): the predictive of d_t given perturbed mixes "entered" (0, s0_sq) and
    each "continued" (a m, a^2 P + q_i) by their filtered weights, and the posterior is
    collapsed to its first two moments.  The sum over a push is the marginal likelihood
    of a smooth excursion, not of white noise (docs/learning.md, "K modes on the rig")."""
    qs = np.atleast_1d(np.asarray(q, float)).tolist()
    qw = [1.0 / len(qs)] * len(qs) if q_weights is None else np.asarray(q_weights, float).tolist()
    rl, vl = np.asarray(r, float).tolist(), np.asarray(var, float).tolist()
    return ar_filter_loglik(rl, vl, s0_sq, a, qs, qw, pi_p)  # the GPB1 filter (learning/sem/ar_filter.py)


def complete_data_objective(loglik: np.ndarray, labels: np.ndarray, pi: float) -> float:
    """log p(tau, w | Theta) = sum_t loglik[t, w_t] + log p(w) (paper Sec. IV-A)."""
    n, K = loglik.shape
    return float(np.sum(loglik[np.arange(n), labels]) + log_prior(labels, K, pi))


# --------------------------------------------------------------------- chains
def _record(model: EmissionModel, chain: int, it: int, labels, obj: float,
            flip: float) -> SEMIteration:
    counts = tuple(int(v) for v in np.bincount(labels, minlength=model.n_states))
    ps = model.perturbed_state
    return SEMIteration(chain=chain, iteration=it, labels=labels.copy(), log_likelihood=obj,
                        flip_rate=flip, counts=counts,
                        n_perturbed=None if ps is None else counts[ps], **model.parameters())


def run_chain(model: EmissionModel, labels, *, chain: int, init: str, n_iter: int,
              burn_in: int, pi: float, rng: np.random.Generator,
              sampler: str = "ffbs") -> ChainResult:
    """One SEM chain from ``labels``: per iteration (emissions given labels) ->
    (objective of the labels) -> (labels by ``sampler``); a draw ``model.accept``
    refuses keeps the labels. Membership and objective average the draws and
    objectives of the iterations from ``burn_in`` on."""
    labels = np.array(labels, copy=True)
    n, K = labels.shape[0], int(model.n_states)
    trace, objs, freq = [], [], np.zeros((n, K))
    for it in range(int(n_iter)):
        ll = model.fit(labels, it, rng)
        obj = complete_data_objective(ll, labels, pi)
        draw = getattr(model, "draw", None)  # a model whose labels are not per-sample emissions
        new = (draw(labels, pi, rng) if draw is not None
               else draw_labels(ll, labels, pi, rng, sampler)).astype(labels.dtype, copy=False)
        if not model.accept(new):
            new = labels.copy()
        trace.append(_record(model, chain, it, labels, obj, float(np.mean(new != labels))))
        if it >= int(burn_in):
            freq[np.arange(n), new] += 1.0
            objs.append(obj)
        labels = new
    return ChainResult(chain=chain, init=init, trace=tuple(trace),
                       membership=freq / (int(n_iter) - int(burn_in)),
                       objective=float(np.mean(objs)), labels=labels, model=model)


def run_chains(starts: Iterable[tuple[str, np.ndarray]],
               make_model: Callable[[int], EmissionModel], **settings) -> list[ChainResult]:
    """``run_chain`` once per (init name, labels) of ``starts`` (taken lazily, so a
    start may draw from the shared generator after the previous chain ran), each with
    a new model ``make_model(chain)``; ``settings`` go to ``run_chain``."""
    return [run_chain(make_model(c), labels, chain=c, init=name, **settings)
            for c, (name, labels) in enumerate(starts)]


def best_chain(results: Iterable[ChainResult]) -> int:
    """Index of the chain with the highest mean post-burn-in complete-data objective."""
    return int(np.argmax([res.objective for res in results]))


def summarise_chains(results, best: int, burn_in: int, scores=None) -> tuple[ChainSummary, ...]:
    """One ``ChainSummary`` per chain result (``scores``: each chain's ``choice_score``)."""
    out = []
    for i, res in enumerate(results):
        ps = res.model.perturbed_state
        n_pert = None if ps is None else int(np.count_nonzero(res.membership[:, ps] > 0.5))
        out.append(ChainSummary(
            chain=res.chain, init=res.init, objective=res.objective, n_perturbed=n_pert,
            mean_flip_rate=float(np.mean([it.flip_rate for it in res.trace[int(burn_in):]])),
            selected=(res.chain == best), choice_score=None if scores is None else float(scores[i])))
    return tuple(out)
