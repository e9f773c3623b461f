"""Student-t GP on planted outliers; the ROC metrics against closed forms."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from learning import (GaussianProcess, ResidualThresholdBaseline, SingleGPBaseline, StudentTGPBaseline, auc,
                      caught_at_kept, roc_curve, roc_on_grid)


@pytest.fixture(scope="module")
def planted():
    """sin(x) + 0.05 noise on 120 points, 8 of them shifted by +1.0 (outliers)."""
    rng = np.random.default_rng(0)
    x = np.sort(rng.uniform(-3, 3, 120))
    y = np.sin(x) + rng.normal(0, 0.05, 120)
    out = rng.choice(120, 8, replace=False)
    y[out] += 1.0
    return x[:, None], y, out


def test_student_t_downweights_planted_outliers_where_the_gaussian_gp_does_not(planted):
    X, y, out = planted
    b = StudentTGPBaseline(feature_names=["theta"]).fit(X, y)
    inliers = np.setdiff1d(np.arange(len(y)), out)
    assert np.all(b.weights_[out] < 0.1) and np.median(b.weights_[inliers]) > 0.9
    assert set(np.flatnonzero(b.labels_)) >= set(out) and b.labels_.sum() <= len(out) + 3
    truth = np.sin(X[out, 0])
    robust_err = np.abs(b.mean_[out] - truth).max()
    gauss_err = np.abs(GaussianProcess(feature_names=["theta"]).fit(X, y).predict(X[out]) - truth).max()
    assert robust_err < 0.05 < 0.1 < gauss_err  # measured 0.010 and 0.165 N m
    assert auc(b.score_, np.isin(np.arange(len(y)), out).astype(int)) == 1.0


def test_student_t_is_close_to_the_gaussian_gp_without_outliers():
    rng = np.random.default_rng(1)
    x = np.sort(rng.uniform(-3, 3, 80))[:, None]
    y = np.sin(x[:, 0]) + rng.normal(0, 0.05, 80)
    b = StudentTGPBaseline(feature_names=["theta"]).fit(x, y)
    g = GaussianProcess(feature_names=["theta"]).fit(x, y)
    assert np.abs(b.mean_ - g.predict(x)).max() < 0.03 and b.weights_.min() > 0.3
    assert b.scale_ == pytest.approx(0.05, rel=0.4)


def test_every_baseline_has_a_score(planted):
    X, y, out = planted
    truth = np.isin(np.arange(len(y)), out).astype(int)
    for b in (SingleGPBaseline(feature_names=["theta"]), ResidualThresholdBaseline(feature_names=["theta"], window=1)):
        b.fit(X, y)
        assert b.score_.shape == y.shape and auc(b.score_, truth) > 0.9


def test_auc_is_the_share_of_correctly_ordered_pairs():
    rng = np.random.default_rng(2)
    label = rng.integers(0, 2, 60)
    label[:5] = -1  # ambiguous: left out
    score = np.round(rng.normal(size=60) + label, 1)  # ties on purpose
    pos, neg = score[label == 1], score[label == 0]
    pairs = [(p > n) + 0.5 * (p == n) for p, n in itertools.product(pos, neg)]
    assert auc(score, label) == pytest.approx(np.mean(pairs), abs=1e-12)
    assert auc(-score, label) == pytest.approx(1 - np.mean(pairs), abs=1e-12)
    assert auc(np.zeros(60), label) == 0.5
    fpr, tpr = roc_curve(score, label)
    assert np.trapezoid(tpr, fpr) == pytest.approx(np.mean(pairs), abs=1e-12)


def test_caught_at_kept_closed_forms():
    label = np.array([0] * 100 + [1] * 10)
    separated = np.r_[np.zeros(100), np.ones(10)]
    assert caught_at_kept(separated, label, 0.95) == 1.0
    # 8 unperturbed share the perturbed samples' score 1: at 95 % kept the randomised
    # threshold flags 5 of those 8 and so 5/8 of the perturbed ones
    tied = np.r_[np.zeros(92), np.ones(8), np.ones(10)]
    assert caught_at_kept(tied, label, 0.95) == pytest.approx(5 / 8)
    assert roc_on_grid(tied, label)[[0, -1]].tolist() == [0.0, 1.0]
    assert np.isnan(caught_at_kept(np.zeros(5), np.zeros(5)))


def test_sticky_marginals_equal_the_enumeration(exact_marginals):
    from learning.baselines import sticky_marginals

    rng = np.random.default_rng(5)
    for K in (2, 3):
        ll = rng.normal(scale=2.0, size=(7, K))
        assert sticky_marginals(ll, 0.8) == pytest.approx(exact_marginals(ll, 0.8)[0], abs=1e-12)


def test_oracle_separates_what_the_model_class_allows(make_dataset):
    """On a synthetic two-mode dataset the oracle (told the labels) catches the planted
    pushes and keeps the rest; it needs labels with both classes."""
    from learning import FEATURE_SETS, OracleBaseline, classify, confusion, make_features

    ds = make_dataset(seed=3)
    X = make_features(ds, "augmented")
    o = OracleBaseline(feature_names=FEATURE_SETS["augmented"]).fit(X, ds.tau, ds.label)
    c = confusion(o.labels_, ds.label)
    assert c.unperturbed_kept_rate > 0.97 and c.perturbed_caught_rate > 0.9
    assert auc(o.score_, ds.label) >= auc(classify(ds, "augmented").membership, ds.label) - 0.02
    assert 0.02 < o.sigma_d_ < 1.0
    with pytest.raises(ValueError, match="ground-truth label"):
        OracleBaseline().fit(X, ds.tau, np.zeros(ds.n_samples))
