"""Backward sampling with an asymmetric transition matrix, against exact enumeration
of the posterior over paths (issue 22: the matrix used untransposed survived)."""
from __future__ import annotations

import itertools

import numpy as np

from learning.sem import ffbs_k_state

# A[i, j] = p(w_t = j | w_{t-1} = i): far from symmetric, so A and A.T differ a lot
A = np.array([[0.80, 0.15, 0.05],
              [0.02, 0.60, 0.38],
              [0.30, 0.01, 0.69]])


def _posterior_over_paths(ll: np.ndarray, A: np.ndarray) -> dict[tuple, float]:
    """p(w | emissions) by brute force: p(w_0) = 1/K, prod A[w_{t-1}, w_t] exp(ll[t, w_t])."""
    n, K = ll.shape
    joint = {}
    for w in itertools.product(range(K), repeat=n):
        p = 1.0 / K * np.exp(ll[0, w[0]])
        for t in range(1, n):
            p *= A[w[t - 1], w[t]] * np.exp(ll[t, w[t]])
        joint[w] = p
    Z = sum(joint.values())
    return {w: p / Z for w, p in joint.items()}, Z


def test_k_state_draws_follow_the_enumerated_posterior_with_an_asymmetric_matrix():
    rng = np.random.default_rng(22)
    n, K, S = 4, 3, 40000
    ll = rng.normal(0.0, 0.7, (n, K))
    post, Z = _posterior_over_paths(ll, A)
    w, logZ = ffbs_k_state(ll, A, np.random.default_rng(5), return_logZ=True, size=S)
    assert abs(logZ - np.log(Z)) < 1e-10  # forward pass vs enumeration
    keys, counts = np.unique(w, axis=0, return_counts=True)
    freq = {tuple(int(x) for x in k): c / S for k, c in zip(keys, counts)}
    tv = 0.5 * sum(abs(freq.get(p, 0.0) - q) for p, q in post.items())
    # 81 paths, 40000 draws: the sampling noise in total variation is about 0.02
    assert tv < 0.04, f"draws are {tv:.3f} in total variation from the enumerated posterior"
    # the pairwise marginals p(w_t, w_{t+1}) are where A's orientation shows most
    for t in range(n - 1):
        exact = np.zeros((K, K))
        for path, q in post.items():
            exact[path[t], path[t + 1]] += q
        drawn = np.zeros((K, K))
        np.add.at(drawn, (w[:, t], w[:, t + 1]), 1.0 / S)
        assert np.max(np.abs(drawn - exact)) < 0.015, (t, drawn.round(3), exact.round(3))


def test_a_single_transition_forbidden_one_way_is_never_drawn_that_way():
    """A planted case: with A[0, 1] tiny and A[1, 0] large, and emissions forcing
    w_0 = 0, w_2 = 1, enumeration puts the middle state at 2 (0 -> 2 -> 1) with
    probability > 0.99; read with B's rows for columns, the sampler would draw 0 mostly."""
    B = np.array([[0.50, 1e-6, 0.5 - 1e-6],
                  [0.90, 0.05, 0.05],
                  [0.01, 0.98, 0.01]])
    ll = np.array([[0.0, -40.0, -40.0],
                   [0.0, 0.0, 0.0],
                   [-40.0, 0.0, -40.0]])
    post, _ = _posterior_over_paths(ll, B)
    w = ffbs_k_state(ll, B, np.random.default_rng(1), size=4000)
    assert np.all(w[:, 0] == 0) and np.all(w[:, 2] == 1)
    p_mid2 = post[(0, 2, 1)]
    assert p_mid2 > 0.99  # the enumeration: 0 -> 2 -> 1 carries nearly all the mass
    assert np.mean(w[:, 1] == 2) > 0.98
