"""Tests of ``learning/gp/regressor.py`` written against mutants that survived (issue 22, docs/testing.md).

Each asserts a closed form (numpy's linear algebra on the kernel of the module docstring), a
documented policy (scaling, jitter, bounds) or a planted case, never the GP's own earlier
output; each names the mutants it kills.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from learning import CholeskyError, GaussianProcess
from learning.gp.regressor import IN_PLACE_ABOVE, JITTER_STEPS


def _closed_form(X, y, Xq, ls, sy, sn):
    """Posterior mean and latent variance (R&W eqs. 2.25-2.26) in the module's standardised
    units (population std; a constant column has scale 1), mapped back to N m."""
    xm, xs = X.mean(0), X.std(0)
    xs[xs <= 0] = 1.0
    ym, ys = y.mean(), y.std() or 1.0
    Z, Zq = (X - xm) / xs, (Xq - xm) / xs

    def k(A, B):
        return sy ** 2 * np.exp(-0.5 * (((A[:, None, :] - B[None, :, :]) / ls) ** 2).sum(-1))
    K = k(Z, Z) + sn ** 2 * np.eye(len(Z))
    Ks = k(Z, Zq)
    mean = ym + ys * Ks.T @ np.linalg.solve(K, (y - ym) / ys)
    var = sy ** 2 - np.sum(Ks * np.linalg.solve(K, Ks), axis=0)
    return mean, var * ys ** 2


def test_predictions_and_scalers_follow_the_closed_form_with_a_constant_column():
    """Kills the scaler slips of ``fit`` (population std, a constant column's scale 1, the
    output's mean and std) and of ``predict`` (the mean's y_scale, the variance's y_scale^2, the
    noise sigma_n^2 added with include_noise): against R&W eqs. 2.25-2.26 by numpy."""
    rng = np.random.default_rng(2)
    X = np.column_stack([rng.uniform(-1, 1, 25), np.full(25, 3.0)])
    y = 2.0 + np.sin(3 * X[:, 0]) + 0.05 * rng.standard_normal(25)
    ls, sy, sn = np.array([0.6, 1.0]), 1.2, 0.15
    gp = GaussianProcess(lengthscale=ls, sigma_y=sy, sigma_n=sn, optimizer=None).fit(X, y)
    assert gp.x_scale_.tolist() == [pytest.approx(X[:, 0].std()), 1.0]
    assert gp.y_scale_ == pytest.approx(y.std()) and gp.y_mean_ == pytest.approx(y.mean())
    Xq = np.column_stack([np.linspace(-1.2, 1.2, 7), np.full(7, 3.0)])
    mean, var = _closed_form(X, y, Xq, ls, sy, sn)
    m, v = gp.predict(Xq, return_var=True)
    assert np.allclose(m, mean, atol=1e-10) and np.allclose(v, var, atol=1e-12)
    assert np.allclose(gp.predict(Xq), mean, atol=1e-10)
    _, vn = gp.predict(Xq, return_var=True, include_noise=True)
    assert np.allclose(vn - v, sn ** 2 * y.std() ** 2, rtol=1e-10)
    assert np.allclose([gp.predict_one(x) for x in Xq], mean, atol=1e-10)


def test_a_constant_target_has_scale_one():
    """Kills ``y_scale <= 0`` -> 1 dropped or inverted: a constant y predicts that constant."""
    X = np.linspace(0, 1, 6)[:, None]
    gp = GaussianProcess(lengthscale=1.0, sigma_y=1.0, sigma_n=0.1, optimizer=None).fit(X, np.full(6, 0.5))
    assert gp.y_scale_ == 1.0
    assert np.allclose(gp.predict(np.array([[0.3], [5.0]])), 0.5)


def test_above_in_place_above_samples_the_in_place_factor_gives_the_same_gp():
    """Kills the in-place branch of ``_set_factorisation`` (the transpose, lower/upper): with
    IN_PLACE_ABOVE + 1 samples the predictions are still the closed form's."""
    rng = np.random.default_rng(0)
    n = IN_PLACE_ABOVE + 1
    X = rng.uniform(-1, 1, (n, 1))
    y = np.sin(2 * X[:, 0]) + 0.1 * rng.standard_normal(n)
    gp = GaussianProcess(lengthscale=0.5, sigma_y=1.0, sigma_n=0.3, optimizer=None).fit(X, y)
    Xq = np.linspace(-1, 1, 5)[:, None]
    mean, var = _closed_form(X, y, Xq, np.array([0.5]), 1.0, 0.3)
    m, v = gp.predict(Xq, return_var=True)
    assert np.allclose(m, mean, atol=1e-8) and np.allclose(v, var, atol=1e-9)
    assert np.allclose(np.triu(gp.L_, 1), 0.0)  # a lower factor, as the other branch gives


def test_the_jitter_is_the_first_step_that_factorises_times_the_mean_diagonal():
    """Kills slips in the jitter policy (module docstring): two identical inputs with
    sigma_n = 1e-9 make K singular to rounding, and the first level, 1e-10 x mean(diag K),
    factorises it; with jitter=False the error says so."""
    X = np.array([[0.0], [0.0], [1.0]])
    y = np.array([0.1, 0.1, -0.2])
    kw = dict(lengthscale=1.0, sigma_y=2.0, sigma_n=1e-9, optimizer=None)
    gp = GaussianProcess(**kw).fit(X, y)
    assert JITTER_STEPS[0] == 1e-10
    assert gp.jitter_ == pytest.approx(1e-10 * (4.0 + 1e-18), rel=1e-9)
    with pytest.raises(CholeskyError, match="jitter disabled"):
        GaussianProcess(**kw, jitter=False).fit(X, y)


def test_a_factor_that_needs_more_jitter_takes_a_later_step():
    """Kills the jitter loop's levels: with 60 copies of 3 inputs and sigma_n 1e-12 the level
    used is one of JITTER_STEPS x mean(diag K), and every smaller level fails to factorise."""
    from scipy.linalg import cholesky
    X = np.repeat(np.array([[0.1, 0.2], [0.5, -0.3], [0.9, 0.0]]), 20, axis=0)
    y = np.repeat([1.0, 2.0, 0.5], 20)
    gp = GaussianProcess(lengthscale=1.0, sigma_y=1.0, sigma_n=1e-12, optimizer=None).fit(X, y)
    scale = 1.0 + 1e-24
    levels = [e * scale for e in JITTER_STEPS]
    i = int(np.argmin(np.abs(np.array(levels) - gp.jitter_)))
    assert gp.jitter_ == pytest.approx(levels[i], rel=1e-9)  # a documented level
    Z = (X - gp.x_mean_) / gp.x_scale_
    K = np.exp(-0.5 * ((Z[:, None, :] - Z[None, :, :]) ** 2).sum(-1)) + 1e-24 * np.eye(len(Z))
    for lower in levels[:i]:
        with pytest.raises(np.linalg.LinAlgError):
            cholesky(K + lower * np.eye(len(Z)), lower=True)


@pytest.mark.parametrize("bounds, ok", [((0.5, 0.5), True), ((1e-6, 1e6), True), ((0.0, 1.0), False),
                                        ((1.0, 0.5), False), ((0.1, math.inf), False), ((-1.0, 1.0), False)])
def test_bounds_are_zero_below_low_at_most_high_finite(bounds, ok):
    """Kills ``_check_bounds`` (0 < low <= high < inf, its message): equal bounds allowed."""
    X, y = np.linspace(0, 1, 5)[:, None], np.linspace(0, 1, 5) ** 2
    gp = GaussianProcess(sigma_y_bounds=bounds, max_iter=5)
    if ok:
        gp.fit(X, y)
    else:
        with pytest.raises(ValueError, match="0 < low <= high < inf"):
            gp.fit(X, y)


def test_lengthscale_bounds_by_pair_per_feature_or_refused():
    """Kills ``_resolve_bounds``' shapes: one (low, high) for all features, one per feature, or
    an error; the optimised length scales stay inside."""
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (20, 2))
    y = X[:, 0] + 0.1 * rng.standard_normal(20)
    gp = GaussianProcess(lengthscale_bounds=(2.0, 3.0)).fit(X, y)
    assert np.allclose(np.exp(gp.log_bounds_[:2]), [[2.0, 3.0], [2.0, 3.0]])
    assert np.all((gp.lengthscale_ >= 2.0 - 1e-9) & (gp.lengthscale_ <= 3.0 + 1e-9))
    gp = GaussianProcess(lengthscale_bounds=[(0.4, 0.5), (5.0, 6.0)]).fit(X, y)
    assert np.allclose(np.exp(gp.log_bounds_[:2]), [[0.4, 0.5], [5.0, 6.0]])
    with pytest.raises(ValueError, match="one pair per feature"):
        GaussianProcess(lengthscale_bounds=[(0.4, 0.5)] * 3).fit(X, y)
    assert np.allclose(np.exp(gp.log_bounds_[2:]), [(1e-2, 1e2), (1e-3, 1e1)])  # the documented defaults


def test_restarts_keep_the_best_start():
    """Kills the best-start rule (``-res.fun > best_val``): with restarts the fitted log
    marginal likelihood is the largest of the single-start fits from the same starts, here
    no lower than the fit from the given start alone."""
    rng = np.random.default_rng(6)
    X = rng.uniform(-1, 1, (30, 1))
    y = np.sin(6 * X[:, 0]) + 0.1 * rng.standard_normal(30)
    start = dict(lengthscale=50.0, sigma_y=0.05, sigma_n=5.0, lengthscale_bounds=(0.01, 100.0))
    one = GaussianProcess(**start).fit(X, y)
    many = GaussianProcess(**start, n_restarts=4, random_state=0).fit(X, y)
    assert many.log_marginal_likelihood() >= one.log_marginal_likelihood() - 1e-9
    assert many.n_evals_ > one.n_evals_ > 0


def test_input_checks_name_the_problem():
    """Kills ``_validate_xy`` / ``fit``'s checks: X 2-D, y 1-D of matching length, at least 2
    samples, finite; the objective and optimizer names; feature names one per column."""
    X, y = np.linspace(0, 1, 4)[:, None], np.arange(4.0)
    GaussianProcess(optimizer=None).fit(X[:2], y[:2])  # 2 samples are enough
    cases = [((X[:, 0], y), "2-D"), ((X, y[:, None]), "1-D"), ((X[:1], y[:1]), "at least 2"),
             ((np.where(X > 0.5, np.inf, X), y), "finite")]
    for (Xb, yb), msg in cases:
        with pytest.raises(ValueError, match=msg):
            GaussianProcess(optimizer=None).fit(Xb, yb)
    with pytest.raises(ValueError, match="objective"):
        GaussianProcess(objective="x").fit(X, y)
    with pytest.raises(ValueError, match="optimizer"):
        GaussianProcess(optimizer="x").fit(X, y)
    with pytest.raises(ValueError, match="one name per column"):
        GaussianProcess(optimizer=None, feature_names=("a", "b")).fit(X, y)
    with pytest.raises(ValueError, match="positive and finite"):
        GaussianProcess(optimizer=None, sigma_n=0.0).fit(X, y)


def test_predict_excluding_checks_its_exclusion_array():
    """Kills ``predict_excluding``'s checks: one row per query, indices in [0, n) or -1; an
    empty exclusion (w = 0) is the plain posterior with the noise."""
    X, y = np.linspace(0, 1, 5)[:, None], np.sin(np.arange(5.0))
    gp = GaussianProcess(lengthscale=0.5, optimizer=None).fit(X, y)
    m, v = gp.predict_excluding(X, np.zeros((5, 0), dtype=int))
    pm, pv = gp.predict(X, return_var=True, include_noise=True)
    assert np.allclose(m, pm) and np.allclose(v, pv)
    for ex in (np.zeros((4, 1), dtype=int), np.full((5, 1), 5), np.full((5, 1), -2)):
        with pytest.raises(ValueError, match="exclude"):
            gp.predict_excluding(X, ex)
    gp.predict_excluding(X, np.full((5, 1), 4))  # the last index and -1 padding are valid
    gp.predict_excluding(X, np.full((5, 1), -1))


def test_from_state_refuses_non_positive_scales_and_a_foreign_hyperparameter_object():
    """Kills ``from_state``'s checks (x_scale, y_scale > 0; a Hyperparameters object)."""
    X, y = np.linspace(0, 1, 5)[:, None], np.sin(np.arange(5.0))
    gp = GaussianProcess(lengthscale=0.5, optimizer=None).fit(X, y)
    kw = dict(x_mean=gp.x_mean_, x_scale=gp.x_scale_, y_mean=gp.y_mean_, y_scale=gp.y_scale_,
              hyperparameters=gp.hyperparameters_)
    back = GaussianProcess.from_state(X, y, **kw)
    assert np.allclose(back.predict(X), gp.predict(X))
    for bad in (dict(x_scale=np.zeros(1)), dict(y_scale=0.0)):
        with pytest.raises(ValueError, match="positive"):
            GaussianProcess.from_state(X, y, **{**kw, **bad})
    with pytest.raises(TypeError, match="Hyperparameters"):
        GaussianProcess.from_state(X, y, **{**kw, "hyperparameters": {"lengthscale": 1.0}})


def test_a_factor_without_jitter_reports_zero_jitter():
    """Kills ``jitter_`` set to non-zero when the plain Cholesky factor works (module doc:
    ``jitter_`` is the value used)."""
    X, y = np.linspace(0, 1, 6)[:, None], np.sin(np.arange(6.0))
    assert GaussianProcess(lengthscale=0.5, sigma_n=0.3, optimizer=None).fit(X, y).jitter_ == 0.0


def test_leaving_one_training_sample_out_is_the_refit_without_it():
    """Kills ``if w > 0`` changed to ``w > 1`` in ``predict_excluding``: a one-wide exclusion
    (S = {i}, R&W eq. 5.12) gives the closed-form posterior of the GP on the other samples
    (same scalers and hyperparameters), noise included."""
    rng = np.random.default_rng(4)
    X = np.sort(rng.uniform(-1, 1, 9))[:, None]
    y = np.cos(3 * X[:, 0]) + 0.1 * rng.standard_normal(9)
    gp = GaussianProcess(lengthscale=0.4, sigma_y=1.1, sigma_n=0.2, optimizer=None).fit(X, y)
    m, v = gp.predict_excluding(X, np.arange(9)[:, None])
    Z, ys = (X - gp.x_mean_) / gp.x_scale_, (y - gp.y_mean_) / gp.y_scale_
    for i in range(9):
        keep = np.arange(9) != i
        K = 1.21 * np.exp(-0.5 * (Z[keep] - Z[keep].T) ** 2 / 0.16) + 0.04 * np.eye(8)
        k = 1.21 * np.exp(-0.5 * (Z[keep, 0] - Z[i, 0]) ** 2 / 0.16)
        assert m[i] == pytest.approx(gp.y_mean_ + gp.y_scale_ * k @ np.linalg.solve(K, ys[keep]), abs=1e-10)
        assert v[i] == pytest.approx(gp.y_scale_ ** 2 * (1.21 - k @ np.linalg.solve(K, k) + 0.04), rel=1e-9)


def test_from_state_takes_its_state_by_keyword():
    """Kills the keyword-only ``*`` of ``from_state`` turned into ``/``."""
    X, y = np.linspace(0, 1, 5)[:, None], np.sin(np.arange(5.0))
    gp = GaussianProcess(lengthscale=0.5, optimizer=None).fit(X, y)
    with pytest.raises(TypeError):
        GaussianProcess.from_state(X, y, gp.x_mean_, gp.x_scale_, gp.y_mean_, gp.y_scale_, gp.hyperparameters_)


def test_a_model_that_needed_jitter_loads_from_its_state_by_default():
    """Kills from_state's default jitter=True made False: a GP fitted on a repeated input
    (K singular to rounding, jitter 1e-10 x mean diag) is rebuilt from its stored state with the
    defaults, and predicts as it did (model files store no jitter flag)."""
    X = np.array([[0.0], [0.0], [1.0]])
    y = np.array([0.1, 0.1, -0.2])
    gp = GaussianProcess(lengthscale=1.0, sigma_y=2.0, sigma_n=1e-9, optimizer=None).fit(X, y)
    assert gp.jitter_ > 0
    back = GaussianProcess.from_state(gp.X_train_, gp.y_train_, x_mean=gp.x_mean_, x_scale=gp.x_scale_,
                                      y_mean=gp.y_mean_, y_scale=gp.y_scale_, hyperparameters=gp.hyperparameters_)
    Xs = np.array([[0.3], [-0.4]])
    np.testing.assert_allclose(back.predict(Xs), gp.predict(Xs), rtol=1e-9, atol=1e-12)


# Survivors of tools/mutants.py on learning/gp/regressor.py (seed 2, 2026-12-24).

def test_at_in_place_above_the_factor_is_the_copying_lower_one():
    """Kills ``n <= IN_PLACE_ABOVE`` made ``<`` (and IN_PLACE_ABOVE 1000 -> 999): at exactly
    IN_PLACE_ABOVE training samples the factor is the one earlier results used, scipy's lower
    Cholesky factor of K + sigma_n^2 I bit for bit (the in-place upper one differs by ~1e-14)."""
    from scipy.linalg import cholesky

    from learning.gp.kernels import se_ard_self
    rng = np.random.default_rng(0)
    n = IN_PLACE_ABOVE
    assert n == 1000
    X = rng.standard_normal((n, 2))
    gp = GaussianProcess(lengthscale=[1.0, 1.0], sigma_y=1.0, sigma_n=0.1, optimizer=None).fit(X, np.sin(X[:, 0]))
    K = se_ard_self(gp._Xs, gp.lengthscale_, gp.sigma_y_)
    K.flat[:: n + 1] += gp.sigma_n_ ** 2
    assert gp.jitter_ == 0.0 and np.array_equal(gp.L_, cholesky(K, lower=True))


@pytest.mark.parametrize("step", range(5))
def test_the_jitter_is_the_first_level_that_makes_k_positive_definite(step):
    """Kills any level of JITTER_STEPS (1e-10 ... 1e-6 x mean diag K) changed: a planted K with
    one eigenvalue -0.45 eps (eps the level, mean diag K ~0.9) is factorised with jitter eps x mean diag,
    the first level above it (the one before, eps/10, is not enough); beyond the last level,
    CholeskyError naming it."""
    eps = (1e-10, 1e-9, 1e-8, 1e-7, 1e-6)[step]
    K = np.diag(np.r_[np.ones(9), -0.45 * eps])  # mean diag ~0.9: eps x 0.9 is enough, eps / 10 x 0.9 is not
    scale = float(np.mean(np.diag(K)))
    L, jitter = GaussianProcess()._factor(K)
    assert jitter == pytest.approx(eps * scale, rel=1e-12)
    assert np.allclose(L @ L.T, K + jitter * np.eye(10), rtol=0, atol=1e-15)
    if step == 4:
        K[-1, -1] = -2.0 * eps
        with pytest.raises(CholeskyError, match="1e-06 x mean diagonal"):
            GaussianProcess()._factor(K)


def test_from_state_refuses_scalers_of_the_wrong_length():
    """Kills the shape check's ``or`` made ``and`` (a wrong x_mean passed when the length scales
    fit): x_mean or x_scale of another length than X's columns is refused in one line."""
    X = np.random.default_rng(1).standard_normal((12, 2))
    gp = GaussianProcess(lengthscale=[1.0, 1.0], sigma_y=1.0, sigma_n=0.1, optimizer=None).fit(X, X[:, 0])
    state = dict(x_mean=gp.x_mean_, x_scale=gp.x_scale_, y_mean=gp.y_mean_, y_scale=gp.y_scale_,
                 hyperparameters=gp.hyperparameters_)
    for bad in ({"x_mean": np.zeros(3)}, {"x_scale": np.ones(1)}):
        with pytest.raises(ValueError, match="pass one per column"):
            GaussianProcess.from_state(X, X[:, 0], **{**state, **bad})


@pytest.mark.parametrize("name", ["loo", "marginal"])
def test_the_objectives_values_are_the_brute_force_sums(name):
    """Kills the constant of the leave-one-out objective, ``- n/2 log 2 pi`` made ``- 1/(2n) log
    2 pi`` or ``- n / (2 log 2 pi)`` (learning/gp/objective.py): on 9 standardised samples the
    value is, by brute force in scipy.stats, sum_i log N(y_i; mean, var of the GP on the other 8)
    (R&W eq. 5.10-5.11; noise included), or log N(y; 0, K + sigma_n^2 I) (R&W eq. 5.8)."""
    from scipy.stats import multivariate_normal, norm

    from learning.gp.linalg import cholesky_lower
    from learning.gp.objective import objective
    rng = np.random.default_rng(7)
    Xs, ys = rng.standard_normal((9, 2)), rng.standard_normal(9)
    ls, sf, sn = np.array([0.8, 1.3]), 1.1, 0.3
    d2 = ((Xs[:, None, :] - Xs[None, :, :]) / ls) ** 2
    K = sf ** 2 * np.exp(-0.5 * d2.sum(axis=2)) + sn ** 2 * np.eye(9)
    if name == "marginal":
        ref = multivariate_normal(np.zeros(9), K).logpdf(ys)
    else:
        ref = 0.0
        for i in range(9):
            o = np.arange(9) != i
            w = np.linalg.solve(K[np.ix_(o, o)], K[o, i])
            ref += norm(w @ ys[o], math.sqrt(K[i, i] - w @ K[o, i])).logpdf(ys[i])
    got = objective(np.log(np.r_[ls, sf, sn]), Xs, ys, name, False, None, lambda A: (cholesky_lower(A), 0.0))
    assert got == pytest.approx(ref, rel=1e-10)
