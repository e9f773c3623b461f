"""The AR(1) push of the two-state chain (learning/sem/correlated.py): its block likelihood against the
Gaussian density of the block (scipy), white as its a = 0 case, and the fitted coefficient on planted
white and correlated pushes."""
import numpy as np
import pytest
from scipy.stats import multivariate_normal

from learning.sem.correlated import AR_GRID, ar_block_loglik, ar_emission, fit_ar
from learning.sem.engine import gauss_loglik


def _ar_cov(n, sd, a, var):
    i = np.arange(n)
    return sd * sd * a ** np.abs(i[:, None] - i[None, :]) + np.diag(var)


@pytest.mark.parametrize("a", [0.0, 0.5, 0.9, 0.98])
def test_block_loglik_is_the_blocks_gaussian_density(a):
    rng = np.random.default_rng(1)
    n = 40
    r = rng.normal(0, 0.1, n)
    var = rng.uniform(0.0004, 0.002, n)
    labels = np.zeros(n, np.int8)
    labels[3:15] = 1
    labels[20:38] = 1
    sd = 0.15
    want = sum(multivariate_normal(np.zeros(b.stop - b.start), _ar_cov(b.stop - b.start, sd, a, var[b])).logpdf(r[b])
               for b in (slice(3, 15), slice(20, 38)))
    assert ar_block_loglik(r, var, labels, sd, [a])[0] == pytest.approx(want, rel=1e-10)


def test_unobserved_samples_are_marginalised():
    """A sample with var = inf inside a block is left out of the density, not out of the time lags."""
    rng = np.random.default_rng(2)
    r, var = rng.normal(0, 0.1, 12), np.full(12, 0.001)
    labels = np.ones(12, np.int8)
    var_inf = var.copy()
    var_inf[5] = np.inf
    keep = np.arange(12) != 5
    cov = _ar_cov(12, 0.2, 0.9, var)[np.ix_(keep, keep)]
    want = multivariate_normal(np.zeros(11), cov).logpdf(r[keep])
    assert ar_block_loglik(r, var_inf, labels, 0.2, [0.9])[0] == pytest.approx(want, rel=1e-10)


def test_white_emission_is_paper_eq_22():
    rng = np.random.default_rng(3)
    r, var = rng.normal(0, 0.1, 50), rng.uniform(0.001, 0.004, 50)
    var[7] = np.inf
    got = ar_emission(r, var, 0.2, 0.0, 0.95)
    want = gauss_loglik(r, var + 0.04)
    want[7] = 0.0
    np.testing.assert_allclose(got, want, rtol=1e-12)


def _planted(a, seed, n=400, sd=0.2, noise=0.02):
    """Residuals with three pushes whose disturbance is a stationary AR(1) of coefficient a."""
    rng = np.random.default_rng(seed)
    labels = np.zeros(n, np.int8)
    r = rng.normal(0, noise, n)
    for s in (50, 180, 300):
        d = rng.normal(0, sd)
        for t in range(s, s + 40):
            labels[t] = 1
            if t > s:
                d = a * d + rng.normal(0, sd * np.sqrt(1 - a * a))
            r[t] += d
    return r, np.full(n, noise * noise), labels


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fit_picks_white_on_white_pushes(seed):
    r, var, labels = _planted(0.0, seed)
    assert fit_ar(r, var, labels, 0.2) == 0.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fit_picks_correlated_on_smooth_pushes(seed):
    r, var, labels = _planted(0.95, seed)
    assert fit_ar(r, var, labels, 0.2) in (0.9, 0.95, 0.98)


def test_correlated_emission_catches_a_smooth_push_better():
    """On a smooth push the filter's log p(r | perturbed, past) exceeds the white one once the push
    is under way, and on nominal stretches both are the same density (no push to carry)."""
    r, var, labels = _planted(0.98, 4)
    ll_ar = ar_emission(r, var, 0.2, 0.98, 0.95)
    ll_w = ar_emission(r, var, 0.2, 0.0, 0.95)
    inside = labels == 1
    assert np.sum(ll_ar[inside]) > np.sum(ll_w[inside]) + 50
    assert AR_GRID[0] == 0.0


from learning import DisturbanceSEM  # noqa: E402
from learning.sem.multimodal import DISTURBANCES  # noqa: E402

from .two_periods import NAMES, two_period_run  # noqa: E402


@pytest.mark.parametrize("disturbance", ["ar", "ar-final", "ar-post"])
def test_the_sem_with_the_correlated_push_catches_a_planted_push(disturbance):
    """A smooth 1 s push on one visit: caught, its twin and the rest kept; the fitted coefficient is
    the smooth one (the push is a half-sine root, lag-one correlation near 1), white's is 0."""
    push = np.arange(30, 50)
    X, tau = two_period_run(0, [(push, 1.0)])
    truth = np.zeros(len(tau), bool)
    truth[push] = True
    sem = DisturbanceSEM(feature_names=NAMES, random_state=0, disturbance=disturbance).fit(X, tau)
    assert disturbance in DISTURBANCES
    assert np.mean(sem.labels_[push] == 1) >= 0.8
    assert np.mean(sem.labels_[~truth] == 0) >= 0.97
    assert sem.ar_coef_ >= 0.8
    white = DisturbanceSEM(feature_names=NAMES, random_state=0).fit(X, tau)
    assert white.ar_coef_ == 0.0
