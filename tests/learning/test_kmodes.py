"""K-mode stochastic EM with one GP per mode (learning.multimodal, paper Sec. IV).

Synthetic data: a 1-DOF load whose payload changes mid-run, at 20 Hz,

    tau = J_k theta_ddot + m_k g r sin(theta) + f_c(theta) sgn(theta_dot)
          + 0.01 theta_dot + noise(0.005)                                  [N m]

with J_k = J_arm + m_k r^2 (r = 0.1 m, J_arm + 0.73 r^2 = 7.8e-3 kg m^2 as in
conftest.py), m_1 = 0.73 kg, m_2 = 1.2 kg (m_3 = 1.7 kg for K = 3), regime blocks of
3-5 s, theta = 0.7 + 0.6 sin(2 pi t / 4 s) rad (sin(theta) > 0 throughout), and a
sweep theta = 1.3 sin(2 pi t / 4 s) through 0, where the residual-k-means start alone
fails (see the initialisation note in learning/multimodal.py). Measured while writing
(defaults, sampler seed = data seed, data seeds 0-4, 360 samples): K = 2 recovery
1.000 on all 5 (also at noise 0.02 N m), K = 3 1.000 on all 5; sweep K = 2 1.0, 0.997,
1.0, 1.0, 1.0 and K = 3 1.000 on all 5 (residual start only: 0.50-0.56); about 2 s per
fit. Since the one SEM engine the draws differ (docs/learning.md, numerical choices):
sweep K = 3 seed 1 gave 0.722. The assertions leave margin for BLAS rounding across
machines.
"""
import dataclasses
import itertools

import numpy as np
import pytest

from learning.kmodes import MultimodalSEM, ffbs_k_state

G, R = 9.81, 0.10
J_ARM = 7.8e-3 - 0.73 * R * R
FS = 20.0
NAMES = ("theta", "theta_dot", "theta_ddot", "sgn_theta_dot")


def make_payload_data(masses, blocks_s, seed=0, noise=0.005, offset=0.7, amp=0.6,
                      period=4.0):
    """(X, tau, labels): regime i of ``blocks_s`` (seconds) uses masses[i % K]."""
    rng = np.random.default_rng(seed)
    n = int(round(sum(blocks_s) * FS))
    t = np.arange(n) / FS
    edges = np.cumsum([0.0] + list(blocks_s))
    lab = np.zeros(n, dtype=int)
    for i in range(len(blocks_s)):
        lab[(t >= edges[i]) & (t < edges[i + 1])] = i % len(masses)
    w = 2 * np.pi / period
    phase = rng.uniform(0, 2 * np.pi)
    th = offset + amp * np.sin(w * t + phase)
    thd = amp * w * np.cos(w * t + phase)
    thdd = -amp * w * w * np.sin(w * t + phase)
    m = np.asarray(masses, dtype=float)[lab]
    fc = 0.05 + 0.15 * np.abs(0.73 * G * R * np.sin(th))
    tau = ((J_ARM + m * R * R) * thdd + m * G * R * np.sin(th) + fc * np.sign(thd)
           + 0.01 * thd + noise * rng.standard_normal(n))
    X = np.column_stack([th, thd + 0.01 * rng.standard_normal(n),
                         thdd + 0.05 * rng.standard_normal(n), np.sign(thd)])
    return X, tau, lab


def recovery(pred, truth, K):
    """Best label agreement over the K! mode permutations."""
    return max(np.mean(np.asarray(p)[pred] == truth) for p in itertools.permutations(range(K)))


# --------------------------------------------------------------------- FFBS
def test_ffbs_matches_enumeration(exact_marginals):
    rng = np.random.default_rng(3)
    n, K, pi = 6, 3, 0.7
    ll = rng.normal(0.0, 1.5, size=(n, K))
    marg, logZ = exact_marginals(ll, pi)
    draw_rng = np.random.default_rng(0)
    n_draws = 20000
    W = ffbs_k_state(ll, pi, draw_rng, size=n_draws)
    assert W.shape == (n_draws, n)
    counts = np.stack([(W == k).sum(axis=0) for k in range(K)], axis=1)
    assert np.max(np.abs(counts / n_draws - marg)) < 0.02
    _, lz = ffbs_k_state(ll, pi, draw_rng, return_logZ=True)
    assert lz == pytest.approx(logZ, abs=1e-9)
    # single draws (the SEM path) follow the same distribution
    single = np.zeros((n, K))
    for _ in range(3000):
        single[np.arange(n), ffbs_k_state(ll, pi, draw_rng)] += 1
    assert np.max(np.abs(single / 3000 - marg)) < 0.04
    # pairwise check: joint of (w_0, w_1) from the draws vs enumeration
    seqs = np.array(list(itertools.product(range(K), repeat=n)))
    logA = np.full((K, K), np.log((1 - pi) / (K - 1)))
    np.fill_diagonal(logA, np.log(pi))
    lj = -np.log(K) + ll[np.arange(n), seqs].sum(axis=1) + logA[seqs[:, :-1], seqs[:, 1:]].sum(axis=1)
    p = np.exp(lj - logZ)
    for a in range(K):
        for b in range(K):
            exact = p[(seqs[:, 0] == a) & (seqs[:, 1] == b)].sum()
            assert abs(np.mean((W[:, 0] == a) & (W[:, 1] == b)) - exact) < 0.02


def test_ffbs_stable_and_blocky():
    n, K = 300, 3
    truth = (np.arange(n) // 50) % K
    ll = np.full((n, K), -800.0)  # extreme values: needs log-space arithmetic
    ll[np.arange(n), truth] = -790.0
    ll += np.random.default_rng(1).normal(0, 2.0, size=(n, K))
    rng = np.random.default_rng(0)
    for _ in range(5):
        w = ffbs_k_state(ll, 0.999, rng)
        assert w.shape == (n,) and w.dtype.kind == "i"
        np.testing.assert_array_equal(w, truth)
        assert np.count_nonzero(np.diff(w)) == n // 50 - 1  # contiguous blocks


def test_ffbs_bad_arguments():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="pi must lie"):
        ffbs_k_state(np.zeros((5, 3)), 0.3, rng)
    with pytest.raises(ValueError, match="shape"):
        ffbs_k_state(np.zeros(5), 0.9, rng)


# ----------------------------------------------------------- MultimodalSEM
@pytest.fixture(scope="module")
def two_regimes():
    X, y, lab = make_payload_data([0.73, 1.2], [4, 5, 4, 5], seed=0)
    fit = lambda: MultimodalSEM(2, feature_names=NAMES, random_state=0).fit(X, y)  # noqa: E731
    return X, y, lab, fit(), fit()


def test_two_mode_recovery(two_regimes):
    X, y, lab, sem, _ = two_regimes
    assert recovery(sem.labels_, lab, 2) >= 0.90
    # modes are ordered by ascending mean tau: the lighter payload is mode 0 here
    assert np.mean(sem.labels_ == lab) >= 0.90
    assert sem.mode_means_[0] < sem.mode_means_[1]


def test_each_gp_predicts_its_own_regime(two_regimes):
    sem = two_regimes[3]
    Xh, yh, labh = make_payload_data([0.73, 1.2], [4, 5, 4, 5], seed=100)
    # map fitted modes to true regimes by majority vote on the training data
    lab = two_regimes[2]
    mapping = [int(np.bincount(lab[sem.labels_ == k], minlength=2).argmax()) for k in range(2)]
    assert sorted(mapping) == [0, 1]
    for k, regime in enumerate(mapping):
        sel = labh == regime
        own = np.sqrt(np.mean((sem.gps_[k].predict(Xh[sel]) - yh[sel]) ** 2))
        other = np.sqrt(np.mean((sem.gps_[1 - k].predict(Xh[sel]) - yh[sel]) ** 2))
        assert own < 0.5 * other, (k, own, other)


def test_fitted_state(two_regimes):
    X, y, lab, sem, _ = two_regimes
    n = X.shape[0]
    assert sem.n_modes_ == 2 and len(sem.gps_) == 2
    assert sem.labels_.shape == (n,) and set(np.unique(sem.labels_)) <= {0, 1}
    assert sem.membership_.shape == (n, 2)
    np.testing.assert_allclose(sem.membership_.sum(axis=1), 1.0)
    np.testing.assert_array_equal(sem.labels_, sem.membership_.argmax(axis=1))
    n_chains = len(sem.chain_objectives_)
    assert n_chains == 2  # init="both": residual k-means and linear-mixture starts
    assert len(sem.trace_) == n_chains * sem.n_iter
    assert [r.iteration for r in sem.trace_[:sem.n_iter]] == list(range(sem.n_iter))
    rec = sem.trace_[-1]
    assert rec.labels.shape == (n,) and sum(rec.counts) == n
    assert np.isfinite(rec.log_likelihood)
    with pytest.raises(dataclasses.FrozenInstanceError):
        rec.iteration = 0  # frozen record


def test_same_seed_same_labels(two_regimes):
    a, b = two_regimes[3], two_regimes[4]
    np.testing.assert_array_equal(a.labels_, b.labels_)
    np.testing.assert_array_equal(a.membership_, b.membership_)
    for s, t in zip(a.trace_, b.trace_):
        np.testing.assert_array_equal(s.labels, t.labels)
        assert s.log_likelihood == t.log_likelihood


def test_three_modes():
    X, y, lab = make_payload_data([0.73, 1.2, 1.7], [3, 3, 3, 3, 3, 3], seed=1)
    sem = MultimodalSEM(3, feature_names=NAMES, random_state=1).fit(X, y)
    assert sem.n_modes_ == 3 and sem.membership_.shape == (X.shape[0], 3)
    assert recovery(sem.labels_, lab, 3) >= 0.80
    assert list(sem.mode_means_) == sorted(sem.mode_means_)


def test_sweep_through_zero():
    """Gravity difference changes sign with theta: the linear-mixture start is needed."""
    X, y, lab = make_payload_data([0.73, 1.2], [4, 5, 4, 5], seed=2, offset=0.0, amp=1.3)
    sem = MultimodalSEM(2, feature_names=NAMES, random_state=2).fit(X, y)
    assert recovery(sem.labels_, lab, 2) >= 0.90


@pytest.mark.parametrize("kwargs, match", [
    (dict(n_modes=1), "n_modes must be an integer >= 2"),
    (dict(n_modes=2.5), "n_modes must be an integer >= 2"),
    (dict(n_modes=3, pi=0.3), r"pi must lie in \(1/K, 1\)"),
    (dict(n_modes=2, pi=1.0), r"pi must lie in \(1/K, 1\)"),
    (dict(n_modes=2, burn_in=30, n_iter=24), "burn_in < n_iter"),
    (dict(n_modes=2, window=-1), "window must be >= 0"),
    (dict(n_modes=2, min_mode_samples=1), "min_mode_samples must be >= 2"),
    (dict(n_modes=2, init="kmeans"), "init must be one of"),
])
def test_bad_arguments(kwargs, match):
    X, y, _ = make_payload_data([0.73, 1.2], [4, 4], seed=0)
    with pytest.raises(ValueError, match=match):
        MultimodalSEM(**kwargs).fit(X, y)


def test_bad_data():
    X, y, _ = make_payload_data([0.73, 1.2], [4, 4], seed=0)
    with pytest.raises(ValueError, match="too few"):
        MultimodalSEM(3).fit(X[:40], y[:40])
    with pytest.raises(ValueError, match=r"X must be \(n, d\)"):
        MultimodalSEM(2).fit(X, y[:-1])
    Xn = X.copy()
    Xn[3, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        MultimodalSEM(2).fit(Xn, y)
