"""The projected process (learning/gp/inducing.py) against the exact GP it approximates."""
from __future__ import annotations

import numpy as np
import pytest

from learning import FEATURE_SETS, GaussianProcess, make_features
from learning.gp.inducing import ProjectedProcess, pivoted_inducing
from learning.gp.leave_out import leave_window_out, window_exclusions
from learning.sem.multimodal import DisturbanceSEM

from .conftest import make_two_mode_dataset


def _exact(X, y, names=None, n_hyper=300):
    """An exact GP with hyperparameters optimised on the first ``n_hyper`` rows, refitted on all."""
    g = GaussianProcess(feature_names=names).fit(X[:n_hyper], y[:n_hyper])
    xs = X.std(axis=0)
    xs[xs <= 0] = 1.0
    hp = g.hyperparameters_.rescaled(g.x_scale_ / xs, g.y_scale_ / float(y.std()))
    return GaussianProcess(optimizer=None, feature_names=names, **hp.as_kwargs()).fit(X, y)


@pytest.fixture(scope="module")
def rig_like():
    ds = make_two_mode_dataset(seed=3, n=1200, n_periods=1200 / 360.0)
    X = make_features(ds, "augmented")
    nominal = ds.label != 1
    return X, ds.tau, nominal, _exact(X[nominal], ds.tau[nominal], FEATURE_SETS["augmented"])


def test_with_every_training_input_inducing_it_is_the_exact_gp(smooth_regression_data):
    """m = n: Q = K, so mean, variance and every leave-set-out prediction are the exact GP's."""
    X, y = smooth_regression_data
    gp = _exact(X, y, n_hyper=40)
    pp = ProjectedProcess(gp.hyperparameters_, max_inducing=40, tol=1e-14).fit(X, y)
    rng = np.random.default_rng(3)
    Xq = np.vstack([X[5], rng.normal(size=3) * 0.5, X[17], X[30]])
    exclude = np.array([[4, 5, 6, -1], [0, 1, 2, 3], [-1, -1, -1, -1], [29, -1, 30, 31]])
    m_ref, v_ref = gp.predict_excluding(Xq, exclude)
    for train_index in (None, np.array([5, -1, 17, 30])):
        m, v = pp.predict_excluding(Xq, exclude, train_index=train_index)
        np.testing.assert_allclose(m, m_ref, rtol=0, atol=1e-6 * float(np.std(y)))
        np.testing.assert_allclose(v, v_ref, rtol=1e-5)
    m, v = pp.predict(Xq, return_var=True, include_noise=True)
    m_ref, v_ref = gp.predict(Xq, return_var=True, include_noise=True)
    np.testing.assert_allclose(m, m_ref, atol=1e-6 * float(np.std(y)))
    np.testing.assert_allclose(v, v_ref, rtol=1e-5)


def test_pivoting_skips_duplicated_inputs_and_stops_at_the_tolerance():
    """Each input doubled: the greedy pivot takes at most one copy of each (the copy's
    residual is zero once its twin is chosen); a loose tolerance stops it early."""
    rng = np.random.default_rng(0)
    Z = rng.uniform(-2, 2, size=(30, 2))
    Z2 = np.vstack([Z, Z])
    chosen = pivoted_inducing(Z2, np.array([0.3, 0.3]), 1.0, tol_var=1e-12, max_inducing=60)
    assert len(set(chosen % 30)) == len(chosen)
    loose = pivoted_inducing(Z2, np.array([0.3, 0.3]), 1.0, tol_var=0.1, max_inducing=60)
    assert 0 < len(loose) < len(chosen)
    capped = pivoted_inducing(Z2, np.array([0.3, 0.3]), 1.0, tol_var=1e-12, max_inducing=7)
    np.testing.assert_array_equal(capped, chosen[:7])


def test_default_tolerance_tracks_the_exact_leave_window_out_emissions(rig_like):
    """n = 1200 rig-like samples (1 kHz-free synthetic): with the default tolerance the
    projected emissions are within 0.05 sigma_n of the exact ones (docs/learning.md)."""
    X, y, nominal, gp = rig_like
    exact = leave_window_out(gp, X, nominal, 5, exact_max=10 ** 9)
    approx = leave_window_out(gp, X, nominal, 5, exact_max=100)
    sn = gp.sigma_n_ * gp.y_scale_
    assert np.max(np.abs(exact[0] - approx[0])) < 0.05 * sn
    np.testing.assert_allclose(approx[1], exact[1], rtol=1e-3)
    pp = ProjectedProcess(gp.hyperparameters_).fit(gp.X_train_, gp.y_train_)
    assert len(pp.inducing_) < 0.5 * nominal.sum()  # the point: far fewer than n


def test_the_sem_on_projected_emissions_finds_the_exact_sems_labels():
    """DisturbanceSEM with its iterations on the projected process (exact_max_samples
    below n) labels a dataset as the exact one does, up to a few boundary samples."""
    ds = make_two_mode_dataset(seed=1, n=500, n_periods=500 / 360.0)
    X = make_features(ds, "augmented")
    # the paper's model (no standstill rule): the synthetic load never sticks, and with
    # the rule this dataset's labels are 0.924 right (exact and projected alike)
    kw = dict(feature_names=FEATURE_SETS["augmented"], random_state=0, standstill_speed=None)
    exact = DisturbanceSEM(**kw).fit(X, ds.tau)
    approx = DisturbanceSEM(exact_max_samples=200, **kw).fit(X, ds.tau)
    assert type(approx.initial_gp_).__name__ == "ProjectedProcess"
    assert type(approx.gp_) is GaussianProcess  # the model handed on is exact
    assert np.mean(approx.labels_ == exact.labels_) >= 0.98
    ok = ds.label >= 0
    assert np.mean(approx.labels_[ok] == ds.label[ok]) >= 0.95


@pytest.mark.parametrize("kwargs, match", [
    (dict(max_inducing=0), "max_inducing"), (dict(tol=0.0), "tol"),
])
def test_bad_settings_are_one_line_errors(smooth_regression_data, kwargs, match):
    X, y = smooth_regression_data
    hp = _exact(X, y, n_hyper=40).hyperparameters_
    with pytest.raises(ValueError, match=match):
        ProjectedProcess(hp, **kwargs).fit(X, y)


def test_exclusions_out_of_range_are_refused(smooth_regression_data):
    X, y = smooth_regression_data
    pp = ProjectedProcess(_exact(X, y, n_hyper=40).hyperparameters_).fit(X, y)
    with pytest.raises(ValueError, match="exclude"):
        pp.predict_excluding(X[:2], np.array([[0, 40], [1, 2]]))
    with pytest.raises(ValueError, match="shape"):
        pp.predict_excluding(X[:2], np.array([0, 1]))
    ex = window_exclusions(np.ones(40, bool), 2)
    assert pp.predict_excluding(X, ex)[0].shape == (40,)
