"""The shared stochastic-EM engine (learning.sem.engine, paper Sec. IV-A/IV-B): the K-state
FFBS against the two-state recursion it replaced and against enumeration, the
complete-data objective, and the chain runner with a toy emission model."""
import dataclasses
import itertools
import math

import numpy as np
import pytest

from learning import DisturbanceSEM
from learning.sem import engine as sem
from learning.sem import sampler


def test_the_two_samplers_draw_the_same_posterior(exact_marginals):
    """K = 2: the K-state FFBS and the two-state one both draw from the exact posterior
    (marginals and the joint of neighbours, against enumeration of all 2^n paths)."""
    rng = np.random.default_rng(5)
    for trial in range(3):
        n = 6
        ll = np.column_stack([rng.normal(0, 2, n), rng.normal(-0.5, 2, n)])
        pi = float(rng.uniform(0.55, 0.95))
        marg, _ = exact_marginals(ll, pi)
        paths = np.array(list(itertools.product((0, 1), repeat=n)))
        logp = np.array([sem.complete_data_objective(ll, w, pi) for w in paths])
        p = np.exp(logp - logp.max())
        p /= p.sum()
        pair = np.array([p[(paths[:, t] == 1) & (paths[:, t + 1] == 1)].sum() for t in range(n - 1)])
        k = sampler.ffbs_k_state(ll, pi, np.random.default_rng(trial), size=20000)
        two = np.array([sampler.ffbs_two_state(ll[:, 0], ll[:, 1], pi, g) for g in
                        (np.random.default_rng(100 * trial + i) for i in range(4000))])
        for W, tol in ((k, 0.02), (two, 0.035)):
            np.testing.assert_allclose(np.mean(W == 1, axis=0), marg[:, 1], atol=tol)
            np.testing.assert_allclose(np.mean((W[:, :-1] == 1) & (W[:, 1:] == 1), axis=0), pair, atol=tol)
        assert two.dtype == np.int8 and k.dtype.kind == "i"


def test_k2_ffbs_matches_enumeration(exact_marginals):
    rng = np.random.default_rng(2)
    ll = rng.normal(0.0, 1.5, size=(7, 2))
    marg, logZ = exact_marginals(ll, 0.8)
    W, lz = sampler.ffbs_k_state(ll, 0.8, np.random.default_rng(0), size=20000,
                             return_logZ=True)
    assert lz == pytest.approx(logZ, abs=1e-9)
    np.testing.assert_allclose(np.mean(W == 1, axis=0), marg[:, 1], atol=0.02)


def test_objective_matches_direct_sum():
    rng = np.random.default_rng(0)
    n, K, pi = 9, 3, 0.7
    ll = rng.normal(size=(n, K))
    w = rng.integers(0, K, n)
    logA = np.full((K, K), math.log((1 - pi) / (K - 1)))
    np.fill_diagonal(logA, math.log(pi))
    direct = -math.log(K) + ll[np.arange(n), w].sum() + logA[w[:-1], w[1:]].sum()
    assert sem.complete_data_objective(ll, w, pi) == pytest.approx(direct, abs=1e-12)
    # K = 2 is the paper's two-state prior: log 1/2 + same log pi + switches log(1 - pi)
    w2 = w % 2
    same = int(np.sum(w2[1:] == w2[:-1]))
    assert sampler.log_prior(w2, 2, 0.9) == (math.log(0.5) + same * math.log(0.9)
                                         + (n - 1 - same) * math.log1p(-0.9))


class _FixedGaussians:
    """Toy emission model: state k emits N(k, 1); fit only counts its calls."""

    perturbed_state = None

    def __init__(self, y, K):
        self.y, self.n_states, self.calls = y, K, 0

    def fit(self, labels, iteration, rng):
        self.calls += 1
        k = np.arange(self.n_states)[None, :]
        return -0.5 * (math.log(2 * math.pi) + (self.y[:, None] - k) ** 2)

    def accept(self, labels):
        return True

    def parameters(self):
        return {"hyperparameters": ()}


def test_chain_runner_with_a_toy_emission_model():
    truth = (np.arange(300) // 60) % 3
    y = truth + 0.3 * np.random.default_rng(0).standard_normal(300)
    model = _FixedGaussians(y, 3)
    assert isinstance(model, sem.EmissionModel)
    res = sem.run_chain(model, np.zeros(300, np.int64), chain=0, init="zeros", n_iter=6,
                        burn_in=2, pi=0.95, rng=np.random.default_rng(0))
    assert model.calls == 6 and len(res.trace) == 6
    assert res.membership.shape == (300, 3)
    np.testing.assert_allclose(res.membership.sum(axis=1), 1.0)
    assert np.mean(np.argmax(res.membership, axis=1) == truth) > 0.97
    assert res.objective == pytest.approx(np.mean([r.log_likelihood for r in res.trace[2:]]))
    rec = res.trace[0]
    assert rec.counts == (300, 0, 0) and rec.sigma_d is None and rec.n_perturbed is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        rec.iteration = 1
    assert sem.best_chain([dataclasses.replace(res, objective=v) for v in (1.0, 3.0, 2.0)]) == 1


def test_gibbs_needs_two_states():
    model = _FixedGaussians(np.zeros(30), 3)
    with pytest.raises(ValueError, match="K = 2 only"):
        sem.run_chain(model, np.zeros(30, np.int64), chain=0, init="zeros", n_iter=2,
                      burn_in=1, pi=0.9, rng=np.random.default_rng(0), sampler="gibbs")


def test_estimators_are_keyword_configured():
    with pytest.raises(TypeError):
        DisturbanceSEM(0.9)
    assert DisturbanceSEM(pi=0.9).pi == 0.9


def test_k_state_labels_are_all_states():
    ll = np.log(np.full((5, 4), 0.25))
    W = sampler.ffbs_k_state(ll, 0.3, np.random.default_rng(0), size=4000)
    assert set(np.unique(W)) == set(range(4))
    assert W.shape == (4000, 5)


# ------------------------------------------------ random-walk perturbed blocks
def _walk_enumeration(r, var, s0, q, pi):
    """Label marginals and log normaliser of the walk-block chain by enumerating every
    sequence: nominal N(r; 0, var) (0 where var is inf), perturbed blocks by
    ``walk_block_loglik``, the sticky two-state prior."""
    n = len(r)
    lj, seqs = [], np.array(list(itertools.product((0, 1), repeat=n)))
    fin = np.isfinite(var)
    ll0 = np.where(fin, sem.gauss_loglik(r, np.where(fin, var, 1.0)), 0.0)
    for w in seqs:
        lj.append(np.sum(np.where(w == 0, ll0, 0.0)) + np.sum(sampler.walk_block_loglik(r, var, w, s0, q))
                  + sampler.log_prior(w, 2, pi))
    lj = np.array(lj)
    logZ = np.logaddexp.reduce(lj)
    return (seqs * np.exp(lj - logZ)[:, None]).sum(axis=0), logZ


def test_walk_block_loglik_is_the_gaussian_marginal_of_a_block():
    # one block of three samples: r ~ N(0, s0^2 11' + q^2 min(i, j) + diag(var)), closed form
    r, var, s0, q = np.array([0.3, -0.1, 0.5]), np.array([0.04, 0.09, 0.01]), 0.7, 0.2
    C = s0 ** 2 + q ** 2 * np.minimum.outer(np.arange(3), np.arange(3)) + np.diag(var)
    _, logdet = np.linalg.slogdet(C)
    exact = -0.5 * (3 * np.log(2 * np.pi) + logdet + r @ np.linalg.solve(C, r))
    got = sampler.walk_block_loglik(r, var, np.ones(3, int), s0, q)
    assert got.sum() == pytest.approx(exact, rel=1e-12)
    # a nominal sample splits it into two independent blocks; nominal samples give 0
    split = sampler.walk_block_loglik(r, var, np.array([1, 0, 1]), s0, q)
    assert split[1] == 0.0
    assert split[2] == pytest.approx(-0.5 * (np.log(2 * np.pi * (s0 ** 2 + var[2])) + r[2] ** 2 / (s0 ** 2 + var[2])))


def test_walk_ffbs_matches_enumeration():
    rng = np.random.default_rng(0)
    n = 7
    r = 0.3 * rng.standard_normal(n)
    r[2:5] += 1.0
    var = np.full(n, 0.1)
    var[3] = np.inf  # an uninformative (standstill) sample
    s0, q, pi = 0.8, 0.2, 0.8
    marg, logZ = _walk_enumeration(r, var, s0, q, pi)
    _, lz = sampler.ffbs_walk_blocks(r, var, s0, pi, q, rng, return_logZ=True)
    assert lz == pytest.approx(logZ, rel=1e-12)
    draws = np.array([sampler.ffbs_walk_blocks(r, var, s0, pi, q, rng) for _ in range(8000)])
    # 8000 draws: standard error <= 0.0056 per marginal
    np.testing.assert_allclose(draws.mean(axis=0), marg, atol=0.025)


def test_chain_runner_uses_a_model_draw():
    class Fixed:
        n_states, perturbed_state = 2, 1

        def fit(self, labels, iteration, rng):
            return np.zeros((labels.shape[0], 2))

        def draw(self, labels, pi, rng):
            return np.r_[np.zeros(3, int), np.ones(3, int)]

        def accept(self, labels):
            return True

        def parameters(self):
            return {"hyperparameters": {}, "sigma_d": 0.0}

    res = sem.run_chain(Fixed(), np.zeros(6, int), chain=0, init="x", n_iter=3, burn_in=1, pi=0.9,
                        rng=np.random.default_rng(0))
    np.testing.assert_array_equal(res.membership[:, 1], [0, 0, 0, 1, 1, 1])


def _gauss(r, var):
    return -0.5 * (np.log(2 * np.pi * var) + r * r / var)


def test_ar_disturbance_with_no_memory_is_white_extra_noise():
    # a = 0 and q = s0^2: "continued" and "entered" predict the same N(0, s0^2 + v), so
    # the filter's log-likelihood is the white model's, sample by sample (closed form)
    rng = np.random.default_rng(0)
    r, var = rng.normal(0, 0.3, 50), rng.uniform(0.001, 0.01, 50)
    ll = sem.ar_disturbance_loglik(r, var, 0.09, 0.0, 0.09, 0.95)
    assert np.allclose(ll, _gauss(r, var + 0.09), atol=1e-12)


def test_ar_disturbance_first_sample_and_a_smooth_push():
    r = np.concatenate([np.zeros(20), 0.4 * np.sin(np.linspace(0, np.pi, 20)), np.zeros(20)])
    var = np.full(60, 0.02 ** 2)
    ll = sem.ar_disturbance_loglik(r, var, 0.25, 0.9, 0.04, 0.95)
    assert ll[0] == pytest.approx(_gauss(0.0, 0.25 + 0.02 ** 2))  # entered only: nominal before t = 0
    # the smooth excursion is likelier as one AR(1) push than as white extra noise of any
    # single sd (the white model's best is its ML sd, the push's own RMS)
    push = slice(20, 40)
    white = _gauss(r[push], var[push] + np.mean(r[push] ** 2)).sum()
    assert ll[push].sum() > white + 5.0


def test_unrolled_two_state_loops_equal_the_k_state_loops_bit_for_bit():
    """learning/sem/two_state.py is a speed change only: the same filtered probabilities,
    log normaliser and draws as the K-state loops, to the last bit (standstill rows of
    log-likelihood 0 in both states included)."""
    from learning.sem.two_state import backward_two, forward_two

    rng = np.random.default_rng(11)
    for _ in range(40):
        n = int(rng.integers(1, 400))
        ll = np.column_stack([rng.normal(0, 3, n), rng.normal(-1, 3, n)])
        ll[rng.random(n) < 0.1] = 0.0
        pi = float(rng.uniform(0.51, 0.999))
        f, z = sampler._forward(ll, pi, unrolled=False)
        assert forward_two(ll, pi) == (f, z)
        for _ in range(3):
            u = rng.random(n).tolist()
            assert backward_two(f, pi, u) == sampler._backward(f, pi, u, unrolled=False)
