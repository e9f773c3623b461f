"""Work the SEM skips or reuses since branch speed4 (issue 18), against the computation it replaces.

Equality, not closeness, as tests/learning/test_packed.py: the optimiser's iterates, the draws and
the labels depend on every bit.  Each fast path is pinned to the slow one it stands for:

- ``GaussianProcess.fitted_hyperparameters`` (the subset's optimum without its factorisation) to
  ``fit(...)``'s ``hyperparameters_``, ``x_scale_``, ``y_scale_``; predict_one's buffers made at its
  first call to ``predict``;
- ``leave_out.window_exclusions`` (windows of one padded vector) to the index arithmetic it replaced;
- ``disturbance.fit_sigma_d`` (in place, through ``fminbound``) to ``minimize_scalar`` on
  ``gauss_loglik``;
- ``chain_choice.split_key``: splits with equal keys score equally; the chain choice and the
  threshold choice score each key once and give what scoring every split gives;
- ``NominalDisturbanceEmissions.fit``: a repeated iteration without a refit returns what computing
  it again returns;
- ``two_state.forward_two(log_normaliser=False)``: the same filtered probabilities, hence draws;
- ``DisturbanceSEM``'s ``gp_`` taken from the threshold choice: the GP a fresh fit on ``labels_``'
  nominal set gives.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from learning import DisturbanceSEM, GaussianProcess
from learning.gp.leave_out import window_exclusions
from learning.sem import chain_choice, sampler
from learning.sem.disturbance import NominalDisturbanceEmissions, fit_sigma_d
from learning.sem.engine import gauss_loglik
from learning.sem.two_state import forward_two

NAMES = ("theta", "theta_dot", "theta_ddot", "sgn(theta_dot)")


def _run(n: int = 240, seed: int = 0):
    """(X, tau) of a back-and-forth run with two pushes, the ``NAMES`` inputs."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 20.0
    w = 2 * np.pi / 6.0
    th, thd = 1.1 * np.sin(w * t), 1.1 * w * np.cos(w * t)
    thdd = -1.1 * w * w * np.sin(w * t)
    tau = 0.7 * np.sin(th) + 0.08 * np.tanh(thd / 0.05) + 0.01 * thdd + rng.normal(0, 0.005, n)
    tau[40:60] += 0.3
    tau[150:165] -= 0.25
    X = np.column_stack([th, thd + rng.normal(0, 0.01, n), thdd, np.sign(thd)])
    return X, tau


def _old_window_exclusions(nominal, window):
    nominal = np.asarray(nominal, dtype=bool)
    n = nominal.shape[0]
    pos = np.cumsum(nominal) - 1
    J = np.arange(n)[:, None] + np.arange(-window, window + 1)[None, :]
    valid = (J >= 0) & (J < n)
    Jc = np.clip(J, 0, n - 1)
    valid &= nominal[Jc]
    return np.where(valid, pos[Jc], -1)


def _old_fit_sigma_d(r, var, bounds, current):
    if r.shape[0] == 0:
        return current
    lo, hi = math.log(bounds[0]), math.log(bounds[1])

    def nll(log_sd):
        return -float(np.sum(gauss_loglik(r, var + math.exp(2.0 * log_sd))))

    res = minimize_scalar(nll, bounds=(lo, hi), method="bounded", options={"xatol": 1e-3})
    return float(math.exp(res.x))


@pytest.mark.parametrize("n", [20, 101, 240])
def test_fitted_hyperparameters_are_the_fits(n):
    X, y = _run(max(n, 60))
    X, y = X[:n], y[:n]
    for kw in ({}, {"max_iter": 5}, {"n_restarts": 1, "random_state": 3}, {"objective": "loo", "max_iter": 4}):
        g = GaussianProcess(feature_names=NAMES, **kw)
        hp, xs, ys = g.fitted_hyperparameters(X, y)
        fitted = GaussianProcess(feature_names=NAMES, **kw).fit(X, y)
        assert np.array_equal(hp.to_log_params(), fitted.log_params_)
        assert np.array_equal(hp.lengthscale, fitted.lengthscale_) and hp.sigma_n == fitted.sigma_n_
        assert np.array_equal(xs, fitted.x_scale_) and ys == fitted.y_scale_
        assert not hasattr(g, "alpha_")  # nothing factorised, the estimator left unfitted


def test_predict_one_buffers_follow_the_fit():
    X, y = _run()
    gp = GaussianProcess(feature_names=NAMES, max_iter=5).fit(X[:120], y[:120])
    assert gp._A_aug is None  # not made by fit
    x = X[130]
    assert gp.predict_one(x) == pytest.approx(float(gp.predict(x[None])[0]), abs=1e-12)
    gp.fit(X[100:], y[100:])  # a refit drops the old buffers
    assert gp._A_aug is None
    assert gp.predict_one(x) == pytest.approx(float(gp.predict(x[None])[0]), abs=1e-12)


@pytest.mark.parametrize("window", [0, 1, 5, 8])
def test_window_exclusions_as_before(window):
    rng = np.random.default_rng(window)
    for n in (1, 7, 60, 333):
        for p in (0.0, 0.3, 0.9, 1.0):
            nominal = rng.random(n) < p
            new = window_exclusions(nominal, window)
            old = _old_window_exclusions(nominal, window)
            assert new.dtype == old.dtype and new.shape == old.shape and np.array_equal(new, old)
            assert new.flags.writeable and new.flags.c_contiguous


def test_fit_sigma_d_as_minimize_scalar_bit_for_bit():
    rng = np.random.default_rng(4)
    for m in (0, 1, 2, 17, 90, 400):
        r = rng.normal(0, rng.uniform(0.01, 1.0), m)
        var = rng.uniform(1e-4, 1e-2, m)
        for bounds in ((0.01, 1.0), (1e-3, 10.0)):
            assert fit_sigma_d(r, var, bounds, 0.3) == _old_fit_sigma_d(r, var, bounds, 0.3)


def _scorer(X, y, sem, hyper):
    return lambda Xs, ys: sem._fit_gp(Xs, ys, hyper, False, 0, np.random.default_rng(0))


def _scored_run():
    """(X, y, moving, sem, fit): the planted run, its moving samples (|theta_dot| > 0.3), a
    DisturbanceSEM and a split scorer with hyperparameters fitted once on 30 samples."""
    X, y = _run()
    moving = np.abs(X[:, 1]) > 0.3
    sem = DisturbanceSEM(feature_names=NAMES)
    sem._tau_sd = float(np.std(y))
    hyper = sem._fit_gp(X, y, None, True, 30, np.random.default_rng(0)).hyperparameters_
    return X, y, moving, sem, _scorer(X, y, sem, hyper)


def test_split_key_equal_keys_equal_scores():
    """Two splits that differ at standstill samples only have one key and one score; a split
    that differs at a moving sample has another key."""
    X, y, moving, sem, fit = _scored_run()
    a = np.zeros(len(y), np.int8)
    a[40:60] = 1
    b = a.copy()
    b[np.flatnonzero(~moving)[:5]] ^= 1  # standstill samples only
    c = a.copy()
    c[np.flatnonzero(moving)[0]] ^= 1
    key = chain_choice.split_key
    assert key(a, moving, 0.1) == key(b, moving, 0.1) != key(c, moving, 0.1)
    sa, sb = (chain_choice.split_score(fit, X, y, s, moving, 5, 0.95, (0.01, 1.0), 0.1) for s in (a, b))
    assert sa == sb
    none = np.zeros(len(y), np.int8)  # no perturbed sample: sigma_d is the start, which then counts
    assert key(none, moving, 0.1) != key(none, moving, 0.2)


def test_chain_and_threshold_choices_score_each_key_once_as_scoring_all():
    from learning.sem.threshold import choose_threshold

    X, y, moving, sem, fit = _scored_run()
    memb = np.full(len(y), 0.02)
    memb[40:60], memb[150:165], memb[100:104] = 0.98, 0.95, 0.6
    memb[~moving] = 0.75  # between 0.7 and 0.9 at standstill only: 0.7 and 0.9 split alike where it counts
    calls = []

    def counted(Xs, ys):
        calls.append(len(ys))
        return fit(Xs, ys)
    fits = {}
    c = choose_threshold(memb, counted, X, y, moving, 5, 0.95, (0.01, 1.0), 0.1, 40, fits=fits)
    every = [chain_choice.split_score(fit, X, y, (memb > t).astype(np.int8), moving, 5, 0.95, (0.01, 1.0), 0.1)
             for t in c.candidates]
    assert list(c.scores) == every and len(calls) == 2 and len(fits) == 2
    nom = (memb <= 0.5) & moving
    gp = fits[nom.tobytes()]
    fresh = fit(X[nom], y[nom])
    assert np.array_equal(gp.alpha_, fresh.alpha_) and np.array_equal(gp.L_, fresh.L_)


def test_a_repeated_iteration_reuses_what_computing_it_again_gives():
    X, y = _run()
    sem = DisturbanceSEM(feature_names=NAMES)
    sem._tau_sd = float(np.std(y))
    rng = np.random.default_rng(1)

    def fit_gp(Xs, ys, start, optimise, rng):
        return sem._fit_gp(Xs, ys, start, optimise, 15, rng)
    start = sem._fit_gp(X, y, None, True, 30, rng).hyperparameters_
    model = NominalDisturbanceEmissions(X, y, fit_gp, start, 0.1, sd_bounds=(0.01, 1.0), window=5,
                                        refit_iters=1, min_nominal=40)
    labels = np.zeros(len(y), np.int8)
    labels[40:60] = 1
    model.fit(labels, 0, rng)  # a refit: never reused
    first = [model.fit(labels, it, rng) for it in (1, 2, 3, 4)]  # the hyperparameters settle, then repeat
    assert model._last_fit is not None  # the last one was a fixed point: the next is reused
    again = model.fit(labels, 5, rng)
    model._last_fit = None  # the same call computed
    computed = model.fit(labels, 5, rng)
    assert np.array_equal(again, computed) and np.array_equal(again, first[-1])
    other = labels.copy()
    other[100] = 1
    assert not np.array_equal(model.fit(other, 6, rng), computed)  # other labels: computed


def test_forward_without_the_normaliser_draws_the_same():
    rng = np.random.default_rng(2)
    for n in (1, 2, 50, 331):
        ll = rng.normal(0, 3, (n, 2))
        for pi in (0.6, 0.95):
            f, z = forward_two(ll, pi)
            g, none = forward_two(ll, pi, log_normaliser=False)
            assert g == f and none is None and np.isfinite(z)
            a = sampler.ffbs_k_state(ll, pi, np.random.default_rng(5))
            b, logz = sampler.ffbs_k_state(ll, pi, np.random.default_rng(5), return_logZ=True)
            assert np.array_equal(a, b) and logz == z


def test_the_fits_gp_is_the_refit_it_replaces(monkeypatch):
    """``gp_`` on ``labels_``' nominal set when they differ from the kept chain's split (here: the
    threshold 0.99 forced, so the final posterior's uncertain samples turn nominal): the threshold
    choice's fit of that set, or (reuse disabled) a refit with the same hyperparameters; equal."""
    import learning.sem.multimodal as multimodal
    import learning.sem.threshold as threshold

    X, y = _run(seed=1)
    y = y.copy()
    y[100:108] += 0.03  # a weak push: P(perturbed) between 1/2 and 0.99 on a few samples
    kw = dict(feature_names=NAMES, n_iter=8, burn_in=4, random_state=0)
    original = threshold.choose_threshold
    results = []
    for reuse in (True, False):
        def forced(*args, fits=None, **kwargs):
            return original(*args, **dict(kwargs, candidates=(0.99,)), fits=fits if reuse else {})
        monkeypatch.setattr(multimodal, "choose_threshold", forced)  # the name DisturbanceSEM calls
        results.append(DisturbanceSEM(**kw).fit(X, y))
    a, b = results
    assert a.gp_.optimizer is None and b.gp_.optimizer is None  # refitted on labels_' nominal set
    assert np.array_equal(a.labels_, b.labels_) and np.array_equal(a.membership_, b.membership_)
    assert np.array_equal(a.gp_.X_train_, b.gp_.X_train_)
    assert np.array_equal(a.gp_.alpha_, b.gp_.alpha_) and np.array_equal(a.gp_.L_, b.gp_.L_)
