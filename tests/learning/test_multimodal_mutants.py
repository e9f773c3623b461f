"""DisturbanceSEM's set-up on a small planted run (80 samples, 4 SEM iterations, no MuJoCo):
survivors of tools/mutants.py on learning/sem/multimodal.py (issue 22, seed 2, 2026-12-24).
Each test names the mutants it kills."""
from __future__ import annotations

import numpy as np
import pytest

from learning import DisturbanceSEM
from learning.gp.leave_out import leave_window_out
from learning.sem.engine import gauss_loglik
from learning.sem.multimodal import _random_blocks

N = 80
NAMES = ("theta", "theta_dot", "theta_ddot")


def _run():
    """A sine sweep (rad, rad/s, rad/s^2), gravity and viscous torque (N m), noise 10 mN m,
    one 0.3 N m push on samples 20-27."""
    rng = np.random.default_rng(0)
    t = np.arange(N) / 20.0
    X = np.column_stack([np.sin(t), np.cos(t), -np.sin(t)])
    y = 0.7 * np.sin(X[:, 0]) + 0.02 * X[:, 1] + rng.normal(0.0, 0.01, N)
    y[20:28] += 0.3
    return X, y


def _sem(inits=("all_nominal", "threshold"), **kw):
    return DisturbanceSEM(feature_names=NAMES, n_iter=4, burn_in=2, inits=inits, random_state=0, **kw)


@pytest.mark.parametrize("disturbance", ["white", "walk", "ar"])
def test_the_fit_is_equivariant_to_the_torques_unit(disturbance):
    """Kills the residual scale's floor ``1e-6 x std(tau)`` made ``1e-6 / std(tau)`` and the
    walk's lower q bound ``0.05 x s_rob`` made ``0.05 / s_rob`` ("ar": the AR(1) push, whose
    coefficient and emissions are scale-free, too): torque in N m or in kN m
    (tau x 1e-3) is the same data, so the labels are the same and every scale (the robust
    residual scale, sigma_d) is 1e-3 times as large."""
    X, y = _run()
    # one chain (the cost of a test), labelled by the draws at 1/2: on this 4-iteration run the
    # walk model's final posterior flags nothing, and the split is what the test compares
    opts = dict(disturbance=disturbance, posterior="draws", label_threshold=0.5)
    a = _sem(("threshold",), **opts).fit(X, y)
    b = _sem(("threshold",), **opts).fit(X, 1e-3 * y)
    assert 0 < a.labels_.sum() < N and a.labels_[20:28].sum() >= 2  # a split to compare, with part of the push
    assert np.array_equal(a.labels_, b.labels_)
    assert b.residual_scale_ == pytest.approx(1e-3 * a.residual_scale_, rel=1e-9)
    assert b.sigma_d_ == pytest.approx(1e-3 * a.sigma_d_, rel=1e-5)


def test_the_emissions_are_eq_22_of_the_final_gp_and_sigma_d_and_the_bounds_are_the_users():
    """Kills ``var + sigma_d^2`` made ``var - sigma_d^2`` in the final emissions and the
    bounds check ``low < high`` read as ``low < low``: with sigma_d_bounds (0.01, 2) N m given,
    they are used as given, and ``emissions_`` are log N(r; 0, var) and log N(r; 0, var +
    sigma_d^2) of the final GP's leave-window-out residuals (paper eq. (22)); reversed
    bounds are refused with the name of the option."""
    X, y = _run()
    est = _sem(sigma_d_bounds=(0.01, 2.0)).fit(X, y)
    assert est.sigma_d_bounds_ == (0.01, 2.0) and 0.01 <= est.sigma_d_ <= 2.0
    nom = (est.labels_ == 0) & est.moving_
    mu, var = leave_window_out(est.gp_, X, nom, int(est.window), int(est.exact_max_samples))
    r = y - mu
    assert np.allclose(est.emissions_[:, 0], gauss_loglik(r, var), rtol=0, atol=1e-12)
    assert np.allclose(est.emissions_[:, 1], gauss_loglik(r, var + est.sigma_d_ ** 2), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="sigma_d_bounds"):
        _sem(sigma_d_bounds=(2.0, 0.01)).fit(X, y)


@pytest.mark.parametrize("key", ["hyper_max_samples", "final_max_samples"])
def test_a_sample_cap_of_20_is_accepted_and_19_refused(key):
    """Kills ``>= 20`` made ``> 20`` in the caps' check ("an integer >= 20"): 20 passes the
    check (the next check, a bad ``mean``, is what refuses the settings), 19 is refused."""
    X, y = _run()
    with pytest.raises(ValueError, match="mean must be one of"):
        _sem(**{key: 20}, mean="no-such-mean").fit(X, y)
    with pytest.raises(ValueError, match=f"{key} must be an integer >= 20"):
        _sem(**{key: 19}).fit(X, y)


@pytest.mark.parametrize("window", [1, 3, 5])
def test_random_start_blocks_flag_samples_in_blocks_of_at_least_a_window(window):
    """Kills the block assignment ``w[t:t + L]`` made ``w[t:t - L]`` (an all-nominal "random"
    start): every seed's start has perturbed blocks, each at least ``window`` samples long
    (the last may be cut by the end of the run), with nominal samples between them."""
    for seed in range(5):
        w = _random_blocks(200, window, np.random.default_rng(seed))
        edges = np.diff(np.concatenate([[0], w, [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        assert starts.size >= 2 and (w == 0).sum() > 0
        lengths = ends - starts
        assert np.all(lengths[:-1] >= window) and (lengths[-1] >= window or ends[-1] == 200)
