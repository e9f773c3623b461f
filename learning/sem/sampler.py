"""The label chain's prior and its samplers (paper Sec. IV-A/B): the sticky transition of
eq. (16) generalised to K states or a full transition matrix (``check_pi``,
``check_transition``, ``product_transition``, ``log_prior``), forward filtering and
backward sampling of a whole label sequence (``ffbs_k_state``; two states unrolled in
``learning.sem.two_state``), the single-site Gibbs sweep of eq. (15) kept to compare
mixing (``gibbs_two_state``), and the exact sampler of the random-walk disturbance's
blocks (``walk_block_loglik``, ``ffbs_walk_blocks``).  The engine (``learning.sem.engine``)
draws through ``draw``.
"""
from __future__ import annotations

import math

import numpy as np

from .two_state import backward_two, forward_two

__all__ = ["SAMPLERS", "check_pi", "is_matrix", "check_transition", "product_transition", "log_prior",
           "ffbs_k_state", "ffbs_two_state", "gibbs_two_state", "walk_block_loglik", "ffbs_walk_blocks", "draw"]

SAMPLERS = ("ffbs", "gibbs")
_LOG_2PI = math.log(2.0 * math.pi)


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


def log_prior(labels: np.ndarray, K: int, pi: float) -> float:
    """log p(w) of the sticky K-state chain (paper Sec. IV-B, eq. (16), K states), or of
    the chain of transition matrix ``pi`` (``is_matrix``), p(w_0) = 1/K both."""
    labels = np.asarray(labels)
    if is_matrix(pi):
        return -math.log(K) + float(np.sum(np.log(pi[labels[:-1], labels[1:]])))
    same = int(np.count_nonzero(labels[1:] == labels[:-1]))
    move = math.log1p(-pi) - math.log(K - 1)
    return -math.log(K) + same * math.log(pi) + (labels.shape[0] - 1 - same) * move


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
    if K == 2 and unrolled:  # the same recursion unrolled (learning/sem/two_state.py)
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
    if K == 2 and unrolled and not matrix:  # the same draw unrolled (learning/sem/two_state.py)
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


def _ffbs(ll: np.ndarray, pi: float, rng: np.random.Generator, size: int | None, log_normaliser: bool = True):
    if ll.shape[1] == 2 and not log_normaliser and not is_matrix(pi):  # the draws only (two_state.forward_two)
        f, logZ = forward_two(ll, pi, False)
    else:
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
    w, logZ = _ffbs(np.ascontiguousarray(ll), pi, rng, size, bool(return_logZ))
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


def draw(ll: np.ndarray, labels: np.ndarray, pi: float, rng, sampler: str) -> np.ndarray:
    if sampler == "ffbs":
        return ffbs_k_state(ll, pi, rng)
    if sampler == "gibbs" and ll.shape[1] == 2:
        return gibbs_two_state(labels, ll[:, 0], ll[:, 1], pi, rng)
    raise ValueError(f"sampler must be 'ffbs' or 'gibbs' (K = 2 only), got {sampler!r}")
