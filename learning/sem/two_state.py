"""The two-state sticky chain's forward filter and backward sampler, unrolled (speed only).

``learning.sem.sampler._forward`` / ``_backward`` loop over the K states in Python; the
disturbance SEM (K = 2) runs them 72 times per fit at n = 330, about 0.45 s of a
3 s profile (issue 18, benchmarks/bench_classify_rig.py).  These are the same
recursions for K = 2 with the state loops written out, the floating-point operations in
the same order (0.0 + x is x for the non-negative terms here), so every number and every
draw is the same bit for bit (tests/learning/test_sem.py checks them against the loops).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["forward_two", "backward_two"]


def forward_two(ll: np.ndarray, pi: float, log_normaliser: bool = True):
    """``sampler._forward`` for K = 2 and a stay probability ``pi``: filtered p(w_t | tau_0..t)
    (lists) and the log normaliser (None without ``log_normaliser``: a sampler that only draws
    skips the n logarithms; the filtered probabilities are the same)."""
    m = ll.max(axis=1)
    e = np.exp(ll - m[:, None]).tolist()
    move = 1.0 - pi  # (1 - pi) / (K - 1)
    a0, a1 = 0.5 * e[0][0], 0.5 * e[0][1]
    s = a0 + a1
    f, log_s = [[a0 / s, a1 / s]], [math.log(s)]
    p0, p1 = f[0]
    push_f, push_s, log = f.append, log_s.append, math.log  # local names: a hot loop
    for e0, e1 in e[1:]:
        a0 = e0 * (p0 * pi + p1 * move)
        a1 = e1 * (p0 * move + p1 * pi)
        s = a0 + a1
        p0, p1 = a0 / s, a1 / s
        push_f([p0, p1])
        if log_normaliser:
            push_s(log(s))
    return f, (float(np.sum(m) + math.fsum(log_s)) if log_normaliser else None)


def backward_two(f, pi: float, u) -> list:
    """``sampler._backward`` for K = 2 and a stay probability ``pi``: state 1 takes the lowest
    slice of each uniform of ``u``."""
    n = len(f)
    move = 1.0 - pi
    w = [0] * n
    nxt = 1 if u[n - 1] < f[n - 1][1] else 0
    w[n - 1] = nxt
    for t in range(n - 2, -1, -1):
        q0, q1 = f[t]
        if nxt:
            g0, g1 = q0 * move, q1 * pi
        else:
            g0, g1 = q0 * pi, q1 * move
        nxt = 1 if u[t] * (g0 + g1) < g1 else 0
        w[t] = nxt
    return w
