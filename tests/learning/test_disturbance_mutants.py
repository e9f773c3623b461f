"""Tests of the disturbance model of ``DisturbanceSEM`` written against mutants that survived
(issue 22, docs/testing.md): the emission models (``learning/sem/disturbance.py``) and their helpers
(``learning/gp/leave_out.py``, ``mean_model.py``, ``robust.py``; they sat in ``learning/sem/multimodal.py``).

Each test asserts a closed form, an enumeration or a planted case, never the code's own
earlier output; each names the mutants it kills.  The emission models are driven through a
stand-in nominal GP with a known predictive (mean 0, variance ``V``), so that the residuals
and variances eq. (22) is evaluated on are known exactly.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from learning import GaussianProcess
from learning.sem.disturbance import NominalDisturbanceEmissions, WalkDisturbanceEmissions
from learning.sem.disturbance import fit_sigma_d as _fit_sigma_d
from learning.gp.leave_out import leave_window_out, window_exclusions
from learning.sem.mean_model import explicit_mean, standstill_mask
from learning.robust import MAD_TO_STD, robust_scale
from learning.sem.sampler import walk_block_loglik

V = 0.01  # N m^2, the stand-in GP's predictive variance (noise included)


def _log_normal(r, var):
    return -0.5 * (math.log(2 * math.pi) + np.log(var) + np.asarray(r) ** 2 / var)


class _KnownGP:
    """Stand-in nominal GP: predicts mean 0 and variance ``V`` everywhere; records its fits."""

    calls: list = []

    def __init__(self, X, y, optimise):
        self.X_train_, self.y_train_, self.optimise = X, y, optimise
        self.hyperparameters_ = ("hp", len(y))
        self.lengthscale_, self.sigma_y_, self.sigma_n_ = (1.0,), 1.0, 0.1

    def predict_excluding(self, X, exclude, include_noise=True):
        assert include_noise, "eq. (22) uses the predictive variance with the noise"
        return np.zeros(len(X)), np.full(len(X), V)


def _fit_known(calls):
    def fit_gp(X, y, start, optimise, rng):
        calls.append((np.asarray(X).copy(), np.asarray(y).copy(), start, optimise))
        return _KnownGP(X, y, optimise)
    return fit_gp


def _model(y, moving=None, cls=NominalDisturbanceEmissions, calls=None, **kw):
    X = np.arange(len(y), dtype=float)[:, None]
    opts = dict(sd_bounds=(1e-3, 10.0), window=1, refit_iters=2, min_nominal=3, moving=moving)
    opts.update(kw)
    return cls(X, np.asarray(y, float), _fit_known([] if calls is None else calls), "h0", 0.5, **opts)


# ---------------------------------------------------------------- helpers
def test_robust_scale_is_the_normal_scaled_median_absolute_deviation():
    """Kills the MAD_TO_STD factor and the median's centre: [-2, -1, 0, 1, 2] has MAD 1
    (deviations 2, 1, 0, 1, 2 from the median 0), so the scale is MAD_TO_STD = 1.4826, whatever
    the shift and even with one sample replaced by an outlier."""
    assert robust_scale([-2, -1, 0, 1, 2]) == pytest.approx(1.4826, rel=1e-12)
    assert MAD_TO_STD == pytest.approx(1.4826)
    assert robust_scale(np.array([-2, -1, 0, 1, 2]) + 5.0) == pytest.approx(1.4826, rel=1e-12)
    assert robust_scale([-2, -1, 0, 1, 1e6]) == pytest.approx(1.4826, rel=1e-12)


@pytest.mark.parametrize("window", [0, 1, 2])
def test_window_exclusions_enumerate_the_nominal_neighbours(window):
    """Kills slips in the window's range (-window .. +window), its clipping at the ends (0 and
    n - 1), the nominal mask and the index into the nominal subset: against a loop over every t."""
    nominal = np.array([1, 1, 0, 1, 0, 0, 1, 1, 1, 0, 1], bool)
    n = len(nominal)
    sub = {t: i for i, t in enumerate(np.flatnonzero(nominal))}
    ex = window_exclusions(nominal, window)
    assert ex.shape == (n, 2 * window + 1)
    for t in range(n):
        want = [sub[j] if 0 <= j < n and nominal[j] else -1 for j in range(t - window, t + window + 1)]
        assert ex[t].tolist() == want, t


def _two_gap_data(n: int):
    """(X, y, nominal): a sine on n sorted inputs with two samples (4, 9) not nominal, seed 3."""
    rng = np.random.default_rng(3)
    X = np.sort(rng.uniform(-2, 2, n))[:, None]
    y = np.sin(2 * X[:, 0]) + 0.1 * rng.standard_normal(n)
    nominal = np.ones(n, bool)
    nominal[[4, 9]] = False
    return X, y, nominal


def test_leave_window_out_is_the_gp_refitted_without_the_window():
    """Kills the exclusion set and the noise flag of ``leave_window_out`` (and its exact-GP
    threshold, "more than exact_max"): each sample's mean and variance equal those of the same
    GP (fixed hyperparameters, same scalers) fitted on the nominal samples outside t +- window."""
    n, window = 14, 1
    X, y, nominal = _two_gap_data(n)
    kw = dict(lengthscale=0.7, sigma_y=1.0, sigma_n=0.2, optimizer=None)
    gp = GaussianProcess(**kw).fit(X[nominal], y[nominal])
    for exact_max in (n, int(nominal.sum())):  # at exact_max training samples: still the exact GP
        mu, var = leave_window_out(gp, X, nominal, window, exact_max=exact_max)
        idx = np.flatnonzero(nominal)
        for t in range(n):
            keep = idx[np.abs(idx - t) > window]
            # the brute-force GP on the kept samples, in the full fit's standardised units
            Z = (X - gp.x_mean_) / gp.x_scale_
            ys = (y - gp.y_mean_) / gp.y_scale_
            d2 = (Z[keep] - Z[keep].T) ** 2
            K = np.exp(-0.5 * d2 / gp.lengthscale_[0] ** 2) * gp.sigma_y_ ** 2 + gp.sigma_n_ ** 2 * np.eye(len(keep))
            k = np.exp(-0.5 * (Z[keep, 0] - Z[t, 0]) ** 2 / gp.lengthscale_[0] ** 2) * gp.sigma_y_ ** 2
            m = k @ np.linalg.solve(K, ys[keep])
            v = gp.sigma_y_ ** 2 - k @ np.linalg.solve(K, k) + gp.sigma_n_ ** 2
            assert mu[t] == pytest.approx(gp.y_mean_ + gp.y_scale_ * m, abs=1e-8), t
            assert var[t] == pytest.approx(gp.y_scale_ ** 2 * v, rel=1e-8), t


def test_sigma_d_is_the_closed_form_maximiser():
    """Kills slips in ``_fit_sigma_d``'s objective (sign, the 2 in exp(2 log sd), the variance
    sum): with a constant var v the maximiser of sum log N(r; 0, v + s^2) is s^2 = mean(r^2) - v;
    below v it is the lower bound; without residuals the current value is kept."""
    r = np.array([0.3, -0.2, 0.25, -0.35, 0.1, -0.15])
    want = math.sqrt(np.mean(r ** 2) - V)
    assert _fit_sigma_d(r, np.full(r.shape, V), (1e-3, 10.0), 0.5) == pytest.approx(want, rel=1e-2)
    tiny = 0.01 * r
    assert _fit_sigma_d(tiny, np.full(r.shape, V), (1e-3, 10.0), 0.5) == pytest.approx(1e-3, rel=1e-2)
    assert _fit_sigma_d(np.zeros(0), np.zeros(0), (1e-3, 10.0), 0.42) == 0.42
    one = _fit_sigma_d(np.array([0.3]), np.array([V]), (1e-3, 10.0), 0.42)  # one residual is fitted too
    assert one == pytest.approx(math.sqrt(0.09 - V), rel=1e-2)


def test_explicit_mean_recovers_a_planted_basis_fit_from_the_training_samples_only():
    """Kills ``train`` ignored or inverted in ``explicit_mean``: y = H beta exactly on the
    training samples and junk elsewhere gives H beta everywhere; H None gives zeros."""
    rng = np.random.default_rng(1)
    H = rng.standard_normal((20, 3))
    beta = np.array([0.5, -1.0, 2.0])
    train = np.arange(20) % 3 != 0
    y = np.where(train, H @ beta, 100.0)
    assert np.allclose(explicit_mean(H, y, train), H @ beta, atol=1e-9)
    assert explicit_mean(None, y, train).tolist() == [0.0] * 20


def test_standstill_mask_is_speed_at_or_above_the_threshold():
    """Kills ``>=`` to ``>`` and a dropped abs in ``standstill_mask`` (True: the load moves)."""
    v = np.array([-0.2, -0.1, 0.0, 0.05, 0.1, 0.3])
    assert standstill_mask(v, 0.1).tolist() == [True, True, False, False, True, True]
    assert standstill_mask(v, None).tolist() == [True] * 6


# ------------------------------------------------------ white disturbance
def test_nominal_emissions_are_eq_22_with_standstill_at_zero():
    """Kills slips in ``NominalDisturbanceEmissions.fit``: the nominal column is log N(r; 0, V),
    the perturbed one log N(r; 0, V + sigma_d^2) with sigma_d the closed-form maximiser over the
    moving perturbed samples, and a standstill sample has 0 in both (docs/learning.md)."""
    y = np.array([0.01, -0.02, 0.3, -0.25, 0.02, 0.35, 5.0, -0.01, 0.0, -0.3])
    labels = np.array([0, 0, 1, 1, 0, 1, 1, 0, 0, 1])
    moving = np.ones(10, bool)
    moving[6] = False  # a stuck, perturbed-labelled sample: must not enter sigma_d
    m = _model(y, moving)
    ll = m.fit(labels, 0, np.random.default_rng(0))
    pert = (labels == 1) & moving
    sd = math.sqrt(np.mean(y[pert] ** 2) - V)
    assert m.sigma_d == pytest.approx(sd, rel=1e-2)
    assert np.allclose(ll[moving, 0], _log_normal(y[moving], V))
    assert np.allclose(ll[moving, 1], _log_normal(y[moving], V + m.sigma_d ** 2))
    assert ll[6].tolist() == [0.0, 0.0]
    assert m.parameters()["sigma_d"] == m.sigma_d


def test_nominal_gp_is_trained_on_the_moving_nominal_samples_and_refit_while_iteration_below_refit_iters():
    """Kills ``labels == 0`` / ``& moving`` slips in the training set and ``iteration < refit_iters``
    to ``<=``: the GP sees exactly the moving label-0 samples, and re-optimises in iterations
    0 and 1 of refit_iters = 2, not in 2 and 3 (docs: "re-optimised during the first
    hyper_refit_iters iterations")."""
    y = np.linspace(-1, 1, 8)
    labels = np.array([0, 1, 0, 0, 1, 0, 0, 0])
    moving = np.array([1, 1, 1, 0, 1, 1, 1, 1], bool)
    calls = []
    m = _model(y, moving, calls=calls)
    for it in range(4):
        m.fit(labels, it, np.random.default_rng(it))
    want = np.flatnonzero((labels == 0) & moving)
    for X, yy, start, optimise in calls:
        assert X[:, 0].tolist() == want.tolist()
        assert np.allclose(yy, y[want])
    assert [c[3] for c in calls] == [True, True, False, False]
    assert calls[1][2] == ("hp", len(want))  # warm start: the previous fit's hyperparameters


def test_a_draw_needs_min_nominal_nominal_samples():
    """Kills ``>=`` to ``>`` and the count of label 0 in ``accept``: 3 nominal of min_nominal = 3
    is accepted, 2 is refused."""
    m = _model(np.zeros(6), min_nominal=3)
    assert m.accept(np.array([0, 0, 0, 1, 1, 1]))
    assert not m.accept(np.array([0, 0, 1, 1, 1, 1]))


def test_explicit_mean_is_removed_before_the_residuals():
    """Kills the explicit mean dropped or fitted on the wrong samples in ``_residuals``: with a
    basis H and y = H beta exactly on the moving nominal samples, their residuals are 0, so the
    nominal log-likelihood there is log N(0; 0, V)."""
    H = np.column_stack([np.ones(8), np.linspace(0, 1, 8)])
    y = H @ np.array([0.3, -0.5])
    labels = np.array([0, 0, 1, 0, 0, 1, 0, 0])
    y[labels == 1] += 0.4
    m = _model(y, basis=H)
    ll = m.fit(labels, 0, np.random.default_rng(0))
    assert np.allclose(ll[labels == 0, 0], _log_normal(0.0, V))


# ------------------------------------------------------ walk disturbance
def test_walk_emissions_are_gaussian_nominal_and_block_marginal_perturbed():
    """Kills slips in ``WalkDisturbanceEmissions.fit``: column 0 is log N(r; 0, V) on moving
    samples (0 at standstill), column 1 the blocks' random-walk marginal (``walk_block_loglik``
    at the fitted sigma_d and q), and the fitted (sigma_d, q) are no worse than the start or
    the planted truth on the blocks' likelihood."""
    rng = np.random.default_rng(5)
    n = 60
    labels = np.zeros(n, int)
    labels[10:30] = 1
    labels[40:55] = 1
    d = np.zeros(n)
    for s, e in ((10, 30), (40, 55)):
        d[s:e] = 0.4 * rng.standard_normal() + np.cumsum(0.05 * rng.standard_normal(e - s))
    y = d + math.sqrt(V) * rng.standard_normal(n)
    moving = np.ones(n, bool)
    moving[[3, 20]] = False
    m = _model(y, moving, cls=WalkDisturbanceEmissions, q=0.2, q_bounds=(1e-3, 1.0))
    ll = m.fit(labels, 0, rng)
    var = np.where(moving, V, np.inf)
    assert np.allclose(ll[moving, 0], _log_normal(y[moving], V))
    assert ll[3, 0] == 0.0 and ll[20, 0] == 0.0
    assert np.allclose(ll[:, 1], walk_block_loglik(y, var, labels, m.sigma_d, m.q))
    assert 1e-3 <= m.sigma_d <= 10.0 and 1e-3 <= m.q <= 1.0

    def total(s0, q):
        return float(np.sum(walk_block_loglik(y, var, labels, s0, q)))
    assert total(m.sigma_d, m.q) > total(0.5, 0.2) + 5.0  # fitted: far better than the start (21.7 vs 10.6)
    assert total(m.sigma_d, m.q) >= total(0.4, 0.05) - 0.5  # and no worse than the truth, up to Nelder-Mead's tolerance
    every = _model(y, moving, cls=WalkDisturbanceEmissions, q=0.2, q_bounds=(1e-3, 1.0))
    every.fit(np.ones(n, int), 0, rng)  # all perturbed: one block, still fitted (27.2 vs 15.8 at the start)
    ones = np.ones(n, int)
    assert (np.sum(walk_block_loglik(y, var, ones, every.sigma_d, every.q))
            > np.sum(walk_block_loglik(y, var, ones, 0.5, 0.2)) + 5.0)
    w = m.draw(labels, 0.9, np.random.default_rng(0))
    assert set(np.unique(w)) <= {0, 1} and w.shape == (n,)


def test_above_exact_max_training_samples_the_projected_process_answers():
    """Kills the size test of ``leave_window_out`` (the training-set size ``X_train_.shape[0]``,
    "more than exact_max"): with 12 training samples and exact_max = 11 the answer is the
    projected process's on the same hyperparameters (``learning.gp.inducing``, docs/learning.md
    "scaling"), which differs from the exact GP's by its approximation (~1e-8 here)."""
    from learning.gp.inducing import ProjectedProcess
    n, window = 14, 1
    X, y, nominal = _two_gap_data(n)
    gp = GaussianProcess(lengthscale=0.7, sigma_y=1.0, sigma_n=0.2, optimizer=None).fit(X[nominal], y[nominal])
    pp = ProjectedProcess(gp.hyperparameters_).fit(gp.X_train_, gp.y_train_)
    want = pp.predict_excluding(X, window_exclusions(nominal, window), include_noise=True,
                                train_index=np.where(nominal, np.cumsum(nominal) - 1, -1))
    got = leave_window_out(gp, X, nominal, window, exact_max=11)
    exact = leave_window_out(gp, X, nominal, window, exact_max=12)
    assert np.allclose(got[0], want[0], rtol=0, atol=1e-12) and np.allclose(got[1], want[1], rtol=0, atol=1e-12)
    assert np.max(np.abs(got[0] - exact[0])) > 1e-9  # the two answers are told apart


def test_the_walk_model_settings_are_keyword_only():
    """Kills the keyword-only ``*`` of ``WalkDisturbanceEmissions.__init__`` turned into ``/``."""
    X, y = np.zeros((4, 1)), np.zeros(4)
    with pytest.raises(TypeError):
        WalkDisturbanceEmissions(X, y, _fit_known([]), "h0", 0.5, 0.2, (1e-3, 1.0), sd_bounds=(1e-3, 10.0), window=1,
                                 refit_iters=1, min_nominal=1)


def test_the_white_model_settings_are_keyword_only():
    """Kills the keyword-only ``*`` of ``NominalDisturbanceEmissions.__init__`` turned into ``/``."""
    X, y = np.zeros((4, 1)), np.zeros(4)
    with pytest.raises(TypeError):
        NominalDisturbanceEmissions(X, y, _fit_known([]), "h0", 0.5, (1e-3, 10.0), window=1, refit_iters=1,
                                    min_nominal=1)


def test_the_engine_counts_label_one_as_perturbed():
    """Kills ``perturbed_state = 1`` changed (paper eq. (22): state 1 is the perturbed one): a
    chain on the white model reports, per iteration, the number of label-1 samples as
    ``n_perturbed``, and summarises the perturbed membership of state 1."""
    from learning.sem import engine as sem
    y = np.array([0.0, 0.01, 0.5, 0.45, -0.6, 0.02, -0.01, 0.0, 0.01, 0.55])
    labels = np.array([0, 0, 1, 1, 1, 0, 0, 0, 0, 1])
    res = sem.run_chain(_model(y), labels, chain=0, init="test", n_iter=2, burn_in=1, pi=0.9,
                        rng=np.random.default_rng(0))
    assert res.trace[0].n_perturbed == 4 and res.trace[0].counts == (6, 4)
    (summary,) = sem.summarise_chains([res], 0, 1)
    assert summary.n_perturbed == int(np.count_nonzero(res.membership[:, 1] > 0.5))


def test_fit_on_subset_carries_hyperparameters_over_for_constant_targets():
    """Kills fit_on_subset's scale of constant targets `y.std() or 1.0` made `or 0.0` (the
    carried-over hyperparameters divided by 0; issue 22, tools/mutants.py on learning/gp/leave_out.py):
    a GP optimised on a seeded subset of a constant torque and carried to the whole set keeps
    the subset's physical hyperparameters (both have scale 1: "a constant column has scale 1")
    and predicts the constant."""
    from learning import GaussianProcess
    from learning.gp.leave_out import fit_on_subset
    rng = np.random.default_rng(3)
    X = rng.normal(size=(60, 2))
    y = np.full(60, 0.5)  # exact in binary: std 0 (0.37 has a rounding std of 1e-16)
    def make(start, opt):
        kw = {} if start is None else start.as_kwargs()
        return GaussianProcess(**kw, optimizer="L-BFGS-B" if opt else None, max_iter=5)
    gp = fit_on_subset(make, X, y, None, True, 20, np.random.default_rng(0))
    sub = np.sort(np.random.default_rng(0).choice(60, size=20, replace=False))
    g = make(None, True).fit(X[sub], y[sub])
    assert gp.y_scale_ == g.y_scale_ == 1.0
    np.testing.assert_allclose(gp.hyperparameters_.sigma_y, g.hyperparameters_.sigma_y, rtol=1e-12)
    np.testing.assert_allclose(gp.predict(rng.normal(size=(5, 2))), 0.5, atol=1e-12)
