"""The block form of the leave-window-out predictions (learning/gp/block_leave_out.py).

Checked against a peer (the general block-inverse formula of ``GaussianProcess.predict_excluding``)
and against the brute-force GP refitted without each window, on data with gaps (perturbed
samples, not nominal), both ends, and a query mask.
"""
from __future__ import annotations

import numpy as np
import pytest

from learning.gp.block_leave_out import leave_window_out_exact
from learning.gp.regressor import GaussianProcess
from learning.gp.leave_out import leave_window_out, window_exclusions


def _data(n=90, seed=4):
    """Two inputs along a back-and-forth run, a sine plus noise; blocks of samples not nominal."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 20.0
    X = np.column_stack([np.sin(0.8 * t), np.cos(0.8 * t) + 0.05 * rng.standard_normal(n)])
    y = np.sin(2 * X[:, 0]) + 0.3 * X[:, 1] + 0.05 * rng.standard_normal(n)
    nominal = np.ones(n, bool)
    nominal[[0, 1, 17, 18, 19, 20, 44, 60, 61, n - 1]] = False
    return X, y, nominal


def _gp(X, y, nominal):
    return GaussianProcess(lengthscale=[0.6, 0.9], sigma_y=1.1, sigma_n=0.15, optimizer=None).fit(X[nominal], y[nominal])


@pytest.mark.parametrize("window", [1, 5])
def test_equals_the_general_block_inverse_formula(window):
    """The training samples' closed form and the general formula agree to rounding at every sample."""
    X, y, nominal = _data()
    gp = _gp(X, y, nominal)
    ex = window_exclusions(nominal, window)
    m0, v0 = gp.predict_excluding(X, ex, include_noise=True)
    m1, v1 = leave_window_out_exact(gp, X, nominal, ex)
    assert np.max(np.abs(m1 - m0)) < 1e-10 * np.std(y)
    assert np.max(np.abs(v1 / v0 - 1.0)) < 1e-9
    assert np.array_equal(leave_window_out(gp, X, nominal, window)[0], m1)  # the exact GP's path


def test_equals_the_gp_refitted_without_each_window():
    """Each sample, nominal or not, is predicted by the same GP (same hyperparameters and scalers)
    refitted on the nominal samples outside its window: mean and variance with the noise."""
    X, y, nominal = _data(n=70)
    window = 3
    gp = _gp(X, y, nominal)
    mu, var = leave_window_out_exact(gp, X, nominal, window_exclusions(nominal, window))
    idx = np.flatnonzero(nominal)
    for t in range(len(y)):
        keep = idx[np.abs(idx - t) > window]
        ref = GaussianProcess.from_state(X[keep], y[keep], x_mean=gp.x_mean_, x_scale=gp.x_scale_, y_mean=gp.y_mean_,
                                         y_scale=gp.y_scale_, hyperparameters=gp.hyperparameters_)
        m, v = ref.predict(X[t:t + 1], return_var=True, include_noise=True)
        assert mu[t] == pytest.approx(m[0], abs=1e-9), t
        assert var[t] == pytest.approx(v[0], rel=1e-8), t


def test_query_mask_leaves_only_the_unasked_off_training_samples_out():
    """Off-training samples outside ``query`` get mean NaN and variance inf; every other sample
    is the unmasked answer (the training samples are always predicted)."""
    X, y, nominal = _data()
    gp = _gp(X, y, nominal)
    ex = window_exclusions(nominal, 5)
    query = np.ones(len(y), bool)
    query[[0, 18, 44, 50]] = False  # three off the training set, one on it
    m_all, v_all = leave_window_out_exact(gp, X, nominal, ex)
    m, v = leave_window_out_exact(gp, X, nominal, ex, query)
    out = ~nominal & ~query
    assert out.sum() == 3
    assert np.all(np.isnan(m[out])) and np.all(np.isinf(v[out]))
    assert np.allclose(m[~out], m_all[~out], rtol=0, atol=1e-12) and np.allclose(v[~out], v_all[~out], rtol=1e-12)


def test_bad_inputs_name_the_problem():
    X, y, nominal = _data()
    gp = _gp(X, y, nominal)
    ex = window_exclusions(nominal, 2)
    with pytest.raises(ValueError, match="2 window"):
        leave_window_out_exact(gp, X, nominal, ex[:, :4])
    other = nominal.copy()
    other[30] = False
    with pytest.raises(ValueError, match="fit it on X"):
        leave_window_out_exact(gp, X, other, window_exclusions(other, 2))
