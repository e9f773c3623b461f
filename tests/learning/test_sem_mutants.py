"""Backward sampling with an asymmetric transition matrix, against exact enumeration
of the posterior over paths (issue 22: the matrix used untransposed survived)."""
from __future__ import annotations

import itertools

import numpy as np

from learning.sem.sampler import ffbs_k_state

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


# ------------------------------------------------ tool survivors (tools/mutants.py)
import math  # noqa: E402

import pytest  # noqa: E402

from learning.sem import engine as sem  # noqa: E402
from learning.sem import sampler


@pytest.mark.parametrize("K", [2, 3, 5])
def test_pi_is_refused_outside_the_open_interval_one_over_k_to_one(K):
    """Kills the bounds of ``check_pi`` ((1/K, 1), open at both ends: its docstring): 1/K and
    1 are refused, just inside is accepted and returned as is."""
    for bad in (1.0 / K, 1.0, 0.0, 1.5):
        with pytest.raises(ValueError, match=r"\(1/K, 1\)"):
            sampler.check_pi(bad, K)
    for ok in (1.0 / K + 1e-9, 1.0 - 1e-9):
        assert sampler.check_pi(ok, K) == ok


def test_a_transition_matrix_must_be_square_positive_and_stochastic_and_comes_back_read_only():
    """Kills ``check_transition``'s checks: shape (K, K), every entry > 0 (0 refused), rows
    summing to one within 1e-9 (1e-8 off refused, 1e-10 off accepted); the result is read-only."""
    good = np.array([[0.7, 0.3], [0.4, 0.6]])
    A = sampler.check_transition(good, 2)
    assert np.array_equal(A, good) and not A.flags.writeable
    near = good + np.array([[1e-10, 0.0], [0.0, 0.0]])
    sampler.check_transition(near, 2)
    for bad in (good + np.array([[1e-8, 0.0], [0.0, 0.0]]), np.array([[1.0, 0.0], [0.4, 0.6]]),
                np.array([[0.7, 0.3]]), np.full((3, 3), 1 / 3)):
        with pytest.raises(ValueError, match="transition matrix"):
            sampler.check_transition(bad, 2)
    assert sampler.check_pi(good, 2).shape == (2, 2)  # a matrix is checked as a matrix


def test_product_transition_is_the_kronecker_product_of_two_sticky_chains():
    """Kills slips in ``product_transition``: entry (b K_a + a, b' K_a + a') is
    P_a(a -> a') P_b(b -> b') with P(i -> i) = pi, else (1 - pi) / (K - 1), enumerated."""
    pa, Ka, pb, Kb = 0.8, 3, 0.9, 2
    T = sampler.product_transition(pa, Ka, pb, Kb)

    def p(pi, K, i, j):
        return pi if i == j else (1 - pi) / (K - 1)
    for s, s2 in itertools.product(range(Ka * Kb), repeat=2):
        a, b, a2, b2 = s % Ka, s // Ka, s2 % Ka, s2 // Ka
        assert T[s, s2] == pytest.approx(p(pa, Ka, a, a2) * p(pb, Kb, b, b2), rel=1e-12)


def test_chain_settings_bounds():
    """Kills ``check_chain_settings``' bounds: window 0 and burn_in 0 allowed, window -1 and
    burn_in = n_iter refused, burn_in = n_iter - 1 allowed."""
    sem.check_chain_settings(0, 5, 0)
    sem.check_chain_settings(3, 5, 4)
    for args in ((-1, 5, 0), (0, 5, 5), (0, 5, -1)):
        with pytest.raises(ValueError):
            sem.check_chain_settings(*args)


def test_data_checks():
    """Kills ``check_data``: (n, d) and (n,) with equal n, finite; anything else refused."""
    X, y = sem.check_data([[1.0], [2.0]], [0.0, 1.0], "shape")
    assert X.shape == (2, 1) and y.shape == (2,)
    for Xb, yb in (([1.0, 2.0], [0.0, 1.0]), ([[1.0], [2.0]], [[0.0], [1.0]]), ([[1.0], [2.0]], [0.0]),
                   ([[1.0], [np.nan]], [0.0, 1.0]), ([[1.0], [2.0]], [0.0, np.inf])):
        with pytest.raises(ValueError):
            sem.check_data(Xb, yb, "shape")


def _enumerate_log_prior(w, K, A):
    return -math.log(K) + sum(math.log(A[w[t - 1], w[t]]) for t in range(1, len(w)))


def test_log_prior_and_objective_against_enumeration_for_sticky_and_matrix_chains():
    """Kills slips in ``log_prior`` (the switch term log((1 - pi) / (K - 1)), p(w_0) = 1/K, the
    matrix branch) and ``complete_data_objective``: against the product of transition
    probabilities, for every path of length 4 over 3 states; and the objective is the sum of
    the labelled emissions plus that prior."""
    K, pi = 3, 0.7
    S = np.full((K, K), (1 - pi) / (K - 1)) + (pi - (1 - pi) / (K - 1)) * np.eye(K)
    ll = np.random.default_rng(4).normal(size=(4, K))
    for w in itertools.product(range(K), repeat=4):
        w = np.array(w)
        assert sampler.log_prior(w, K, pi) == pytest.approx(_enumerate_log_prior(w, K, S), abs=1e-12)
        assert sampler.log_prior(w, K, A) == pytest.approx(_enumerate_log_prior(w, K, A), abs=1e-12)
        want = sum(ll[t, w[t]] for t in range(4)) + _enumerate_log_prior(w, K, A)
        assert sem.complete_data_objective(ll, w, A) == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize("pi", [0.7, A])
def test_the_log_normaliser_is_the_enumerated_evidence(pi):
    """Kills slips in the forward recursions (``_forward``, ``_forward_matrix``: the 1/K start,
    the transition, the scaling by the per-sample maximum): log Z = log sum_w p(tau | w) p(w)
    by enumeration of the 3^5 paths, with emissions on a large log scale."""
    rng = np.random.default_rng(8)
    ll = rng.normal(-300.0, 2.0, (5, 3))
    M = pi if isinstance(pi, np.ndarray) else (np.full((3, 3), 0.15) + 0.55 * np.eye(3))
    logs = [sum(ll[t, w[t]] for t in range(5)) + _enumerate_log_prior(w, 3, M)
            for w in itertools.product(range(3), repeat=5)]
    want = float(np.logaddexp.reduce(logs))
    _, logZ = sampler.ffbs_k_state(ll, pi, np.random.default_rng(0), return_logZ=True)
    assert logZ == pytest.approx(want, abs=1e-9)


def test_ffbs_input_checks():
    """Kills ``ffbs_k_state``'s checks: (n >= 1, K >= 2) finite emissions, size >= 1; n = 1
    and size = 1 are valid (a (1, n) draw)."""
    assert sampler.ffbs_k_state(np.zeros((1, 2)), 0.9, 0).shape == (1,)
    assert sampler.ffbs_k_state(np.zeros((3, 2)), 0.9, 0, size=1).shape == (1, 3)
    for ll in (np.zeros((0, 2)), np.zeros((3, 1)), np.zeros(3), np.array([[0.0, np.inf]])):
        with pytest.raises(ValueError):
            sampler.ffbs_k_state(ll, 0.9, 0)
    with pytest.raises(ValueError, match="size"):
        sampler.ffbs_k_state(np.zeros((3, 2)), 0.9, 0, size=0)


def test_a_gibbs_sweep_leaves_the_enumerated_posterior_invariant():
    """Kills slips in ``gibbs_two_state`` (the neighbours' log-odds log pi - log(1 - pi), their
    sign, the ends): paths drawn from the exact posterior (enumerated over 2^4 paths), after one
    sweep each, still follow it (total variation < 0.03 with 20,000 paths); and a sweep with
    overwhelming emissions returns them."""
    rng = np.random.default_rng(11)
    n, pi = 4, 0.8
    ll = rng.normal(0.0, 1.0, (n, 2))
    paths = list(itertools.product((0, 1), repeat=n))
    logp = np.array([sum(ll[t, w[t]] for t in range(n)) + math.log(0.5)
                     + sum(math.log(pi if w[t] == w[t - 1] else 1 - pi) for t in range(1, n)) for w in paths])
    post = np.exp(logp - np.logaddexp.reduce(logp))
    S = 20000
    start = rng.choice(len(paths), size=S, p=post)
    g = np.random.default_rng(12)
    after = [tuple(sampler.gibbs_two_state(np.array(paths[i]), ll[:, 0], ll[:, 1], pi, g).tolist()) for i in start]
    index = {p: i for i, p in enumerate(paths)}
    freq = np.bincount([index[a] for a in after], minlength=len(paths)) / S
    assert 0.5 * np.abs(freq - post).sum() < 0.03
    forced = np.array([0, 1, 1, 0])
    big = np.where(forced[:, None] == np.arange(2)[None, :], 0.0, -800.0)
    assert sampler.gibbs_two_state(1 - forced, big[:, 0], big[:, 1], pi, g).tolist() == forced.tolist()


def _log_n(r, mean, var):
    return -0.5 * (math.log(2 * math.pi * var) + (r - mean) ** 2 / var)


@pytest.mark.parametrize("q, qw, r0", [(0.01, None, 0.35), ([0.0004, 0.04], [0.7, 0.3], 0.35), (0.01, None, 0.05)])
def test_ar_disturbance_second_sample_is_exact_bayes_over_the_first_label(q, qw, r0):
    """Kills slips in ``ar_disturbance_loglik``'s filter over the label (the nominal state's
    weight an / ap, prior_n, the branch weights wc, we, the Kalman update m, P) and in its
    q mixture: with nominal before the record (as the existing first-sample test has it), the
    second sample's log p(r_1 | perturbed at 1, r_0) is the mixture, enumerated over w_0, of
    "continued" (d_1 = a d_0 + u, d_0 | r_0 Gaussian) and "entered" (d_1 ~ N(0, s0^2)), each
    weighted by p(w_0 | r_0) p(w_1 = perturbed | w_0); GPB1 is exact up to t = 1.  r_0 = 0.35
    is likelier perturbed, r_0 = 0.05 likelier nominal (each scaling of the filter's weights seen)."""
    s0, a, pi = 0.09, 0.8, 0.9
    r, v = np.array([r0, 0.3]), np.array([0.01, 0.02])
    qs = np.atleast_1d(q)
    ws = np.full(len(qs), 1 / len(qs)) if qw is None else np.asarray(qw)
    ll = sem.ar_disturbance_loglik(r, v, s0, a, q, pi, q_weights=qw)
    # t = 0: perturbed only by entering from nominal; p(w_0 = nominal) = pi
    assert ll[0] == pytest.approx(_log_n(r[0], 0.0, s0 + v[0]), abs=1e-12)
    pn = pi * math.exp(_log_n(r[0], 0, v[0]))
    pp = (1 - pi) * math.exp(_log_n(r[0], 0, s0 + v[0]))
    pn, pp = pn / (pn + pp), pp / (pn + pp)
    m0, P0 = s0 / (s0 + v[0]) * r[0], s0 * v[0] / (s0 + v[0])
    wc, we = pp * pi, pn * (1 - pi)
    cont = sum(w * math.exp(_log_n(r[1], a * m0, a * a * P0 + qi + v[1])) for qi, w in zip(qs, ws))
    ent = math.exp(_log_n(r[1], 0.0, s0 + v[1]))
    assert ll[1] == pytest.approx(math.log((wc * cont + we * ent) / (wc + we)), abs=1e-10)


class _Overwhelming:
    """Two-state toy emission model whose emissions force planted labels."""

    n_states, perturbed_state = 2, 1

    def __init__(self, truth):
        self.truth = truth

    def fit(self, labels, iteration, rng):
        return np.where(self.truth[:, None] == np.arange(2)[None, :], 0.0, -50.0)

    def accept(self, labels):
        return True

    def parameters(self):
        return {"hyperparameters": ()}


def test_the_gibbs_sampler_of_the_chain_runner_reads_both_emission_columns():
    """Kills ``_draw``'s Gibbs branch reading the wrong column: a chain with sampler="gibbs"
    on emissions that force a planted two-state path recovers it from all-nominal labels."""
    truth = np.array([0] * 5 + [1] * 6 + [0] * 4)
    res = sem.run_chain(_Overwhelming(truth), np.zeros(15, int), chain=0, init="zeros", n_iter=3, burn_in=1,
                        pi=0.9, rng=np.random.default_rng(0), sampler="gibbs")
    assert res.labels.tolist() == truth.tolist()
    assert res.trace[-1].n_perturbed == 6


# Survivors of tools/mutants.py on learning/sem/engine.py and two_state.py (seed 2, 2026-12-24).

def _planted_chain(c, membership, objective=0.0):
    import types
    it = sem.SEMIteration(chain=c, iteration=0, labels=np.zeros(len(membership), np.int8), log_likelihood=0.0,
                          hyperparameters=(), flip_rate=0.25)
    memb = np.column_stack([1.0 - np.asarray(membership), membership])
    return sem.ChainResult(chain=c, init=f"planted-{c}", trace=(it, it), membership=memb, objective=objective,
                           labels=np.zeros(len(membership), np.int8),
                           model=types.SimpleNamespace(perturbed_state=1))


def test_chain_summaries_mark_the_kept_chain_and_count_only_the_majority_perturbed():
    """Kills ``selected = (chain == best)`` made ``!=`` and ``P(perturbed) > 1/2`` made ``>=``:
    of three planted chains the kept one (index 1) alone is selected; a sample perturbed in
    exactly half of the draws is not counted (ChainSummary: samples with P(perturbed) > 1/2)."""
    results = [_planted_chain(0, [0.0, 0.5, 1.0, 1.0]), _planted_chain(1, [0.5, 0.5, 0.75, 0.0]),
               _planted_chain(2, [1.0, 1.0, 1.0, 0.5])]
    out = sem.summarise_chains(results, best=1, burn_in=1, scores=[0.5, 2.0, 1.0])
    assert [s.selected for s in out] == [False, True, False]
    assert [s.n_perturbed for s in out] == [2, 1, 3]
    assert [s.choice_score for s in out] == [0.5, 2.0, 1.0] and out[0].mean_flip_rate == 0.25


def test_blas_limit_none_is_no_limit_and_one_is_one_thread():
    """Kills ``threads is not None and <threadpoolctl>`` made ``or``: None leaves BLAS as it
    is (no call of threadpoolctl with None); 1 limits every BLAS library to one thread."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    before = [(i["internal_api"], i["num_threads"]) for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"]
    with sem.blas_limit(None):
        inside = [(i["internal_api"], i["num_threads"]) for i in threadpoolctl.threadpool_info()
                  if i["user_api"] == "blas"]
    assert inside == before
    with sem.blas_limit(1):
        assert all(i["num_threads"] == 1 for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas")


def test_the_two_state_backward_pass_never_draws_an_impossible_state():
    """Kills ``u (g0 + g1) < g1`` made ``<=`` in ``backward_two``: a state of zero filtered
    probability has an empty slice of the uniform, so it is not drawn even at u = 0 (a value
    numpy's ``random()`` in [0, 1) can return)."""
    from learning.sem.two_state import backward_two
    assert backward_two([(1.0, 0.0)] * 4, 0.9, [0.0] * 4) == [0, 0, 0, 0]
    # state 1 possible at t = 1 only: u = 0 there is its slice, and it is drawn nowhere else
    assert backward_two([(1.0, 0.0), (0.6, 0.4), (1.0, 0.0), (1.0, 0.0)], 0.9, [0.0] * 4) == [0, 1, 0, 0]
