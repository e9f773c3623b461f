"""Baselines and metrics."""
import numpy as np
import pytest

from learning import (FEATURE_SETS, GaussianProcess, ResidualThresholdBaseline,
                      SingleGPBaseline, confusion, heldout_rmse, make_features)


def test_confusion_counts():
    pred = np.array([0, 0, 1, 1, 0, 1, 0, 1])
    true = np.array([0, 0, 0, 1, 1, 1, -1, -1])
    c = confusion(pred, true)
    assert (c.unperturbed_kept, c.unperturbed_total, c.perturbed_kept, c.perturbed_total) == (2, 3, 1, 3)
    assert isinstance(c.unperturbed_kept, int)
    assert c.unperturbed_kept_rate == pytest.approx(2 / 3)
    assert c.perturbed_caught_rate == pytest.approx(2 / 3)
    assert c.as_dict()["perturbed_total"] == 3
    with pytest.raises(ValueError, match="equal length"):
        confusion(pred[:-1], true)
    with pytest.raises(ValueError, match="only 0"):
        confusion(pred + 1, true)


def test_threshold_baseline(two_mode_dataset):
    ds = two_mode_dataset
    X = make_features(ds, "augmented")
    names = FEATURE_SETS["augmented"]
    single = SingleGPBaseline(feature_names=names).fit(X, ds.tau)
    assert np.all(single.labels_ == 0) and single.gp_.X_train_.shape[0] == ds.n_samples
    thr = ResidualThresholdBaseline(c=2.5, feature_names=names).fit(X, ds.tau)
    r = thr.residuals_
    expected = np.abs(r - np.median(r)) > 2.5 * thr.sigma_
    np.testing.assert_array_equal(thr.labels_, expected.astype(np.int8))
    assert thr.sigma_ == pytest.approx(1.4826 * np.median(np.abs(r - np.median(r))))
    assert thr.gp_.X_train_.shape[0] == int(np.count_nonzero(thr.labels_ == 0))
    # measured: kept 0.97, caught 0.13 here -- a GP fitted on everything absorbs most
    # episodes, which is what the multimodal model is for (see test_multimodal)
    c = confusion(thr.labels_, ds.label)
    assert c.unperturbed_kept_rate > 0.9 and c.perturbed_caught_rate < 0.6
    with pytest.raises(ValueError, match="positive"):
        ResidualThresholdBaseline(c=0).fit(X, ds.tau)


def test_heldout_rmse_closed_form(smooth_regression_data, two_mode_dataset):
    ds = two_mode_dataset
    X = make_features(ds, "nominal")
    keep = ds.label == 0
    gp = GaussianProcess(lengthscale=1.0, sigma_y=1.0, sigma_n=0.1, optimizer=None).fit(X[keep], ds.tau[keep])
    ref = np.sqrt(np.mean((gp.predict(X[keep]) - ds.tau[keep]) ** 2))
    assert heldout_rmse(gp, ds, "nominal") == pytest.approx(ref)
