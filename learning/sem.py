"""The stochastic-EM engine shared by the multimodal estimators (paper Sec. IV-V).

Stochastic EM (paper Sec. IV-A, Celeux & Diebolt 1992) over a time-ordered sequence
with a latent label w_t in 0..K-1 per sample alternates, in one chain,

1. emissions given labels: an *emission model* refits its parameters Theta on the
   partition the labels induce (paper Sec. IV-C, eq. (19); Sec. V for the
   disturbance model) and returns the per-sample log-likelihoods
   log p(tau_t | w_t = k, Theta), an (n, K) array;
2. labels by forward filtering, backward sampling (``ffbs_k_state``) under those
   emissions: an exact draw of the whole sequence from p(w | tau, Theta) (paper Sec.
   IV-A, eq. (11)) instead of the single-site Gibbs sweep of Sec. IV-B, eq. (15),
   which is kept (``gibbs_two_state``, K = 2) to compare mixing;
3. the parameters are refitted on the drawn labels in the next iteration.

The time prior is the sticky chain of paper Sec. IV-B, eq. (16), generalised to K
states so that each row of the transition matrix sums to one: p(w_0) = 1/K,
p(w_t | w_{t-1}) = pi if equal else (1 - pi)/(K - 1) (for K = 2 the paper's pi and
1 - pi). Several chains start from different labels; the one with the highest mean
complete-data objective log p(tau, w | Theta) = sum_t log p(tau_t | w_t, Theta) +
log p(w) over its post-burn-in iterations is kept (``best_chain``). No ground truth
is used.

An emission model is any object with the ``EmissionModel`` protocol; the estimators
(``learning.multimodal.DisturbanceSEM``, ``learning.physical_modes``) are built from
one each. Measurements behind the defaults: docs/learning.md.
"""
from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from typing import Callable, Iterable, Protocol, runtime_checkable

import numpy as np

from .sem_two_state import backward_two, forward_two

try:  # optional: installed with scikit-learn, not a hard dependency
    from threadpoolctl import threadpool_limits as _threadpool_limits
except ImportError:  # pragma: no cover
    _threadpool_limits = None

__all__ = [
    "EmissionModel",
    "SEMIteration",
    "ChainSummary",
    "ChainResult",
    "SAMPLERS",
    "ffbs_k_state",
    "ffbs_two_state",
    "gibbs_two_state",
    "gauss_loglik",
    "ar_disturbance_loglik",
    "log_prior",
    "complete_data_objective",
    "check_pi",
    "check_transition",
    "is_matrix",
    "product_transition",
    "check_chain_settings",
    "check_data",
    "run_chain",
    "run_chains",
    "best_chain",
    "summarise_chains",
    "blas_limit",
    "walk_block_loglik",
    "ffbs_walk_blocks",
]

SAMPLERS = ("ffbs", "gibbs")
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
    (``learning.chain_choice``), else None."""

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
def check_pi(pi, K: int):
    """``pi`` as a float in (1/K, 1), else ValueError (stay beats any one switch); or a
    transition matrix (``is_matrix``) checked by ``check_transition``."""
    if is_matrix(pi):
        return check_transition(pi, K)
    pi = float(pi)
    if not (1.0 / K < pi < 1.0):
        raise ValueError(
            f"pi must lie in (1/K, 1) = ({1.0 / K:.4g}, 1) for K={K} modes, got {pi!r}; "
            "it is the probability of staying in the same mode from one sample to the "
            "next (0.95 suits 20 Hz data)"
        )
    return pi


def is_matrix(pi) -> bool:
    """True when ``pi`` is a transition matrix rather than the sticky chain's stay probability."""
    return isinstance(pi, np.ndarray) and pi.ndim == 2


def check_transition(A, K: int) -> np.ndarray:
    """A (K, K) transition matrix, A[i, j] = p(w_t = j | w_{t-1} = i): positive entries,
    rows summing to one (1e-9); returned read-only, else ValueError."""
    A = np.array(A, dtype=float)
    if A.shape != (K, K) or not np.all(A > 0) or np.max(np.abs(A.sum(axis=1) - 1.0)) > 1e-9:
        raise ValueError(f"a transition matrix must be ({K}, {K}) with positive entries and rows summing "
                         f"to one, got shape {A.shape}")
    A.setflags(write=False)
    return A


def product_transition(pi_a: float, K_a: int, pi_b: float, K_b: int) -> np.ndarray:
    """Transition matrix of two independent sticky chains (K_a states with stay ``pi_a``,
    K_b with ``pi_b``) on the product state s = b K_a + a (``np.kron``)."""
    def sticky(pi, K):
        return np.full((K, K), (1.0 - pi) / (K - 1)) + (pi - (1.0 - pi) / (K - 1)) * np.eye(K)
    return np.kron(sticky(check_pi(pi_b, K_b), K_b), sticky(check_pi(pi_a, K_a), K_a))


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
    out = [0.0] * len(rl)
    pn, m, P = 1.0, 0.0, float(s0_sq)  # P(nominal | past); d's collapsed posterior
    for t, (rt, vt) in enumerate(zip(rl, vl)):
        wc, we = max((1.0 - pn) * pi_p, 1e-300), max(pn * (1.0 - pi_p), 1e-300)
        Se = s0_sq + vt  # branches (log weight + log predictive, mean, variance)
        br = [(math.log(we) - 0.5 * (_LOG_2PI + math.log(Se) + rt * rt / Se), s0_sq / Se * rt, s0_sq * vt / Se)]
        for qi, wi in zip(qs, qw):
            mc, Pc = a * m, a * a * P + qi
            Sc, ec = Pc + vt, rt - a * m
            br.append((math.log(wc * wi) - 0.5 * (_LOG_2PI + math.log(Sc) + ec * ec / Sc),
                       mc + Pc / Sc * ec, Pc * vt / Sc))  # Kalman update of the branch
        top = max(b[0] for b in br)
        ps = [math.exp(b[0] - top) for b in br]
        tot = sum(ps)
        lp = top + math.log(tot) - math.log(wc + we)  # log p(r_t | perturbed, past)
        out[t] = lp
        m = sum(p * b[1] for p, b in zip(ps, br)) / tot
        P = sum(p * (b[2] + (b[1] - m) ** 2) for p, b in zip(ps, br)) / tot
        ln = -0.5 * (_LOG_2PI + math.log(vt) + rt * rt / vt)  # the nominal state's filter
        prior_n = pn * pi_p + (1.0 - pn) * (1.0 - pi_p)
        top = max(ln, lp)
        an, ap = prior_n * math.exp(ln - top), (1.0 - prior_n) * math.exp(lp - top)
        pn = an / (an + ap)
    return np.array(out)


def log_prior(labels: np.ndarray, K: int, pi: float) -> float:
    """log p(w) of the sticky K-state chain (paper Sec. IV-B, eq. (16), K states), or of
    the chain of transition matrix ``pi`` (``is_matrix``), p(w_0) = 1/K both."""
    labels = np.asarray(labels)
    if is_matrix(pi):
        return -math.log(K) + float(np.sum(np.log(pi[labels[:-1], labels[1:]])))
    same = int(np.count_nonzero(labels[1:] == labels[:-1]))
    move = math.log1p(-pi) - math.log(K - 1)
    return -math.log(K) + same * math.log(pi) + (labels.shape[0] - 1 - same) * move


def complete_data_objective(loglik: np.ndarray, labels: np.ndarray, pi: float) -> float:
    """log p(tau, w | Theta) = sum_t loglik[t, w_t] + log p(w) (paper Sec. IV-A)."""
    n, K = loglik.shape
    return float(np.sum(loglik[np.arange(n), labels]) + log_prior(labels, K, pi))


# ------------------------------------------------------------------- samplers
def _forward_matrix(ll: np.ndarray, A: np.ndarray):
    """``_forward`` for a transition matrix A[i, j] = p(j | i)."""
    n, K = ll.shape
    m = ll.max(axis=1)
    e = np.exp(ll - m[:, None])
    f = np.empty((n, K))
    log_s = np.empty(n)
    a = e[0] / K
    for t in range(n):
        if t:
            a = e[t] * (f[t - 1] @ A)
        s = a.sum()
        f[t] = a / s
        log_s[t] = math.log(s)
    return f.tolist(), float(np.sum(m) + math.fsum(log_s.tolist()))


def _forward(ll: np.ndarray, pi: float, unrolled: bool = True):
    """Scaled forward recursion (Rabiner 1989): filtered p(w_t | tau_0..t) as lists,
    and the log normaliser log sum_w p(tau | w) p(w); ``unrolled``: K = 2 by forward_two."""
    if is_matrix(pi):
        return _forward_matrix(ll, pi)
    n, K = ll.shape
    if K == 2 and unrolled:  # the same recursion unrolled (learning/sem_two_state.py)
        return forward_two(ll, pi)
    m = ll.max(axis=1)
    e = np.exp(ll - m[:, None]).tolist()
    move = (1.0 - pi) / (K - 1)
    A = [[pi if j == k else move for j in range(K)] for k in range(K)]  # A[k][j]: j -> k
    a = [(1.0 / K) * v for v in e[0]]
    f, log_s = [], []
    for t in range(n):
        if t:
            p = f[t - 1]
            a = []
            for k in range(K):
                acc = 0.0
                for j in range(K):
                    acc += p[j] * A[k][j]
                a.append(e[t][k] * acc)
        s = 0.0
        for v in a:
            s += v
        f.append([v / s for v in a])
        log_s.append(math.log(s))
    return f, float(np.sum(m) + math.fsum(log_s))


def _backward(f, pi: float, u, unrolled: bool = True) -> list:
    """One backward-sampling pass: w_t ~ f_t(j) A[j, w_{t+1}], from the uniforms
    ``u`` (n,); state K-1 takes the lowest slice of each draw, state 0 the rest;
    ``unrolled``: K = 2 by backward_two."""
    n, K = len(f), len(f[0])
    matrix = is_matrix(pi)
    if K == 2 and unrolled and not matrix:  # the same draw unrolled (learning/sem_two_state.py)
        return backward_two(f, pi, u)
    move = 0.0 if matrix else (1.0 - pi) / (K - 1)
    cols = pi.T.tolist() if matrix else None  # cols[k][j] = A[j, k]
    w = [0] * n
    c = 0.0
    for k in range(K - 1, 0, -1):  # the filtered p(w_{n-1}) sums to one
        c += f[n - 1][k]
        if u[n - 1] < c:
            w[n - 1] = k
            break
    for t in range(n - 2, -1, -1):
        if matrix:
            col = cols[w[t + 1]]
            g = [f[t][j] * col[j] for j in range(K)]
        else:
            g = [f[t][j] * (pi if j == w[t + 1] else move) for j in range(K)]
        tot = 0.0
        for v in g:
            tot += v
        thr, c = u[t] * tot, 0.0
        for k in range(K - 1, 0, -1):
            c += g[k]
            if thr < c:
                w[t] = k
                break
    return w


def _ffbs(ll: np.ndarray, pi: float, rng: np.random.Generator, size: int | None):
    f, logZ = _forward(ll, pi)
    n = ll.shape[0]
    S = 1 if size is None else int(size)
    u = rng.random(n if size is None else (S, n)).tolist()
    rows = [u] if size is None else u
    w = np.array([_backward(f, pi, row) for row in rows], dtype=np.int64)
    return (w[0] if size is None else w), logZ


def ffbs_k_state(loglik, pi: float, rng, return_logZ: bool = False, size: int | None = None):
    """Draw labels w (n,) in 0..K-1 from p(w | emissions) of the K-state sticky chain.

    ``loglik`` (n, K): log p(tau_t | w_t = k). Prior: p(w_0) = 1/K, p(w_t | w_{t-1}) =
    pi if equal else (1 - pi)/(K - 1) (paper Sec. IV-B generalised to K states).
    Forward filtering with the emissions scaled by their per-sample maximum and the
    filtered probabilities normalised at every step (stable for any log scale), then
    backward sampling w_t ~ a_t(j) A[j, w_{t+1}], an exact draw from p(w | tau) under
    fixed emissions (paper Sec. IV-A, eq. (11), for fixed Theta). ``size``: number of
    independent draws from one forward pass, returned as (size, n); None gives one
    draw (n,). With ``return_logZ`` also returns log sum_w p(tau | w) p(w).
    """
    ll = np.asarray(loglik, dtype=float)
    if ll.ndim != 2 or ll.shape[0] < 1 or ll.shape[1] < 2:
        raise ValueError(f"loglik must have shape (n >= 1, K >= 2), got {ll.shape}")
    if not np.all(np.isfinite(ll)):
        raise ValueError("loglik must be finite")
    pi = check_pi(pi, ll.shape[1])
    if size is not None and int(size) < 1:
        raise ValueError(f"size must be None or >= 1, got {size!r}")
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    w, logZ = _ffbs(np.ascontiguousarray(ll), pi, rng, size)
    return (w, logZ) if return_logZ else w


def ffbs_two_state(ll0: np.ndarray, ll1: np.ndarray, pi: float,
                   rng: np.random.Generator) -> np.ndarray:
    """``ffbs_k_state`` for K = 2 with the emissions as two arrays (any pi in (0, 1));
    labels as int8."""
    ll = np.column_stack([np.asarray(ll0, float), np.asarray(ll1, float)])
    return _ffbs(ll, float(pi), rng, None)[0].astype(np.int8)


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


def walk_block_loglik(r: np.ndarray, var: np.ndarray, labels: np.ndarray, s0: float,
                      q: float) -> np.ndarray:
    """Per-sample log p(r_t | r_s..r_{t-1}) of the perturbed blocks (labels == 1) under
    r_t = d_t + e_t, e_t ~ N(0, var_t), d_s ~ N(0, s0^2) at a block's first sample s and
    d_t = d_{t-1} + N(0, q^2) inside it (a Kalman filter per block, Anderson & Moore
    1979, ch. 3); their sum over a block is its marginal likelihood. Samples with an
    infinite ``var`` carry no information (0, the offset only diffuses). Zero outside
    the blocks."""
    n = r.shape[0]
    out = np.zeros(n)
    m = P = 0.0
    for t in range(n):
        if labels[t] != 1:
            continue
        if t == 0 or labels[t - 1] != 1:
            m, P = 0.0, s0 * s0
        else:
            P += q * q
        if not math.isfinite(var[t]):
            continue
        S = P + var[t]
        out[t] = -0.5 * (_LOG_2PI + math.log(S) + (r[t] - m) ** 2 / S)
        k = P / S
        m, P = m + k * (r[t] - m), P * (1.0 - k)
    return out


def _walk_forward(r, var, s0, q, pi):
    """Forward pass of ``ffbs_walk_blocks``: per t the filtered weight of nominal and of
    each perturbed block start s <= t (run length), scaled to sum to one."""
    n = r.shape[0]
    lp, lq = math.log(pi), math.log1p(-pi)
    aN, aP, logs = np.empty(n), [], np.empty(n)
    m = np.zeros(0)
    P = np.zeros(0)
    la = np.zeros(0)  # log weights of the runs
    laN = 0.0
    for t in range(n):
        if t == 0:
            laN_new, la_new = math.log(0.5), np.array([math.log(0.5)])
            m, P = np.zeros(1), np.array([s0 * s0])
        else:
            lP_tot = float(np.logaddexp.reduce(la)) if la.size else -np.inf
            laN_new = np.logaddexp(laN + lp, lP_tot + lq)
            la_new = np.append(la + lp, laN + lq)
            m, P = np.append(m, 0.0), np.append(P + q * q, s0 * s0)
        v = var[t]
        if math.isfinite(v):
            laN_new += -0.5 * (_LOG_2PI + math.log(v) + r[t] ** 2 / v)
            S = P + v
            la_new = la_new - 0.5 * (_LOG_2PI + np.log(S) + (r[t] - m) ** 2 / S)
            k = P / S
            m, P = m + k * (r[t] - m), P * (1.0 - k)
        c = float(np.logaddexp(laN_new, np.logaddexp.reduce(la_new)))
        laN, la = laN_new - c, la_new - c
        aN[t], logs[t] = laN, c
        aP.append(la)
    return aN, aP, float(math.fsum(logs.tolist()))


def ffbs_walk_blocks(r, var, s0: float, pi: float, q: float, rng, return_logZ: bool = False):
    """Draw labels w (n,) (1 = perturbed) from p(w | r) of the two-state sticky chain
    (paper Sec. IV-B, eq. (16), p(w_0) = 1/2) whose perturbed blocks carry a random-walk
    offset (``walk_block_loglik``) integrated out exactly: the forward pass keeps one
    Kalman filter per possible block start (run length, Fearnhead & Liu 2007), O(n^2);
    backward sampling draws a whole block's start at its end. ``var`` (n,) is the
    nominal variance (inf: an uninformative sample)."""
    r, var = np.asarray(r, float), np.asarray(var, float)
    n = r.shape[0]
    aN, aP, logZ = _walk_forward(r, var, float(s0), float(q), float(pi))
    lp, lq = math.log(pi), math.log1p(-pi)
    w = np.zeros(n, dtype=np.int64)
    t, end = n - 1, True  # end: t is the last sample, else w_{t+1} is nominal
    while t >= 0:
        logits = np.append(aN[t] + (0.0 if end else lp), aP[t] + (0.0 if end else lq))
        p = np.exp(logits - logits.max())
        k = min(int(np.searchsorted(np.cumsum(p), rng.random() * p.sum(), side="right")), p.size - 1)
        end = False
        if k == 0:  # nominal at t
            t -= 1
            continue
        w[k - 1:t + 1] = 1  # a block from s = k - 1 to t; w_{s-1} is nominal
        t = k - 3
    return (w, logZ) if return_logZ else w


def _draw(ll: np.ndarray, labels: np.ndarray, pi: float, rng, sampler: str) -> np.ndarray:
    if sampler == "ffbs":
        return ffbs_k_state(ll, pi, rng)
    if sampler == "gibbs" and ll.shape[1] == 2:
        return gibbs_two_state(labels, ll[:, 0], ll[:, 1], pi, rng)
    raise ValueError(f"sampler must be 'ffbs' or 'gibbs' (K = 2 only), got {sampler!r}")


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
               else _draw(ll, labels, pi, rng, sampler)).astype(labels.dtype, copy=False)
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
