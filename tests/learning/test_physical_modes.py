"""K payload modes (learning/physical_modes.py, classify_modes) against enumeration,
closed form and planted cases."""
import itertools
import math

import numpy as np
import pytest

from learning import Dataset, classify_modes, mode_accuracy, sem
from learning.physical_modes import (PhysicalModeEmissions, long_run_share, physical_basis,
                                     physical_mode_labels, select_n_modes)


def test_ffbs_with_a_transition_matrix_equals_enumeration():
    rng = np.random.default_rng(0)
    K, T = 4, 5
    A = sem.product_transition(0.9, 2, 0.8, 2)
    assert np.allclose(A.sum(axis=1), 1) and A[0, 0] == pytest.approx(0.72)
    ll = rng.normal(size=(T, K))
    post = np.zeros((T, K))
    logZ = -np.inf
    for w in itertools.product(range(K), repeat=T):
        w = np.array(w)
        lp = sem.complete_data_objective(ll, w, A)
        logZ = np.logaddexp(logZ, lp)
        post[np.arange(T), w] += math.exp(lp)
    draws, lz = sem.ffbs_k_state(ll, A, np.random.default_rng(1), return_logZ=True, size=40000)
    assert lz == pytest.approx(logZ, abs=1e-12)
    freq = np.stack([np.mean(draws == k, axis=0) for k in range(K)], axis=1)
    assert np.max(np.abs(freq - post / post.sum(axis=1, keepdims=True))) < 0.012  # 40k draws: 3 sd ~ 0.0075


def test_a_sticky_float_and_its_matrix_give_the_same_prior():
    lab = np.array([0, 0, 1, 1, 1, 2, 0])
    K, pi = 3, 0.9
    A = np.full((K, K), (1 - pi) / (K - 1)) + (pi - (1 - pi) / (K - 1)) * np.eye(K)
    assert sem.log_prior(lab, K, pi) == pytest.approx(sem.log_prior(lab, K, A), abs=1e-12)


def _planted(seed: int, gains=(0.72, 1.01, 1.31), n=900, dwell=150, push=False):
    """A quasi-static sweep whose m g r switches every ``dwell`` samples (closed form)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 20.0
    theta = 1.2 * np.sin(2 * np.pi * t / 8.25)
    thd = np.gradient(theta, t)
    thdd = np.gradient(thd, t)
    mode = (np.arange(n) // dwell) % len(gains)
    tau = (np.asarray(gains)[mode] * np.sin(theta) + 0.01 * thdd + 0.1 * np.tanh(thd / 0.05)
           + rng.normal(0, 0.01, n))
    label = np.zeros(n)
    if push:
        for start in rng.choice(np.arange(20, n - 30), 12, replace=False):
            tau[start:start + 15] += rng.choice([-1, 1]) * rng.uniform(0.3, 0.6)
            label[start:start + 15] = 1
    X = np.column_stack([theta, thd, thdd, np.sign(thd)])
    return X, tau, mode, label


def test_the_emissions_recover_the_planted_coefficients_in_closed_form():
    X, y, mode, _ = _planted(0)
    em = PhysicalModeEmissions(X, y, 3)
    em.fit(mode, 0, None)
    assert np.allclose(em.coef_[:, 1], (0.72, 1.01, 1.31), atol=0.01)
    assert math.sqrt(em.variance_) == pytest.approx(0.01, rel=0.2)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_planted_modes_are_found_without_labels(seed):
    X, y, mode, _ = _planted(seed)
    lab, mem, model = physical_mode_labels(X, y, 3, pi=0.995, rng=np.random.default_rng(seed))
    acc, perm, conf = mode_accuracy(lab, mode, 3)
    assert acc >= 0.97 and perm == (0, 1, 2)  # ordered by gravity gain
    assert np.allclose(mem.sum(axis=1), 1)


def test_planted_pushes_are_caught_beside_the_modes():
    X, y, mode, label = _planted(4, push=True)
    lab, mem, model = physical_mode_labels(X, y, 3, pi=0.995, rng=np.random.default_rng(4), perturbed=True)
    pert = lab >= 3
    assert np.mean(pert[label == 1]) >= 0.9 and np.mean(~pert[label == 0]) >= 0.95
    assert mode_accuracy(lab % 3, mode, 3)[0] >= 0.95


def test_one_mode_is_one_mode_and_three_are_three():
    X, y, mode, _ = _planted(5)
    assert select_n_modes(X, y, pi=0.995, seed=0)[0] == 3
    X1, y1, _, _ = _planted(6, gains=(1.01,))
    assert select_n_modes(X1, y1, pi=0.995, seed=0)[0] == 1


def test_long_run_share_counts_runs():
    lab = np.array([0] * 50 + [1] * 3 + [0] * 10 + [1] * 45)
    assert long_run_share(lab, 2, 40) == pytest.approx([50 / 60, 45 / 48])


def test_the_basis_is_the_rigid_body_one():
    X = np.array([[0.5, 1.0, 2.0, 1.0]])
    phi = physical_basis(X)[0]
    assert phi[1] == pytest.approx(math.sin(0.5)) and phi[4] == 2.0 and phi[3] == pytest.approx(math.tanh(20.0))


def test_modes_on_rig_data_are_recovered():
    from scenarios.identify import IdentifyConfig, run_identify

    ds = run_identify(IdentifyConfig(seed=300, duration=50.0, passes=6, perturb=False,
                                     payloads=(0.0, 0.3, 0.6))).dataset
    res = classify_modes(ds, 3, seed=0)
    assert res.accuracy >= 0.95 and res.permutation == (0, 1, 2)
    mgr = ds.meta["payload_mgr_Nm"]
    assert np.allclose(res.gravity_gains, mgr, rtol=0.03)
    assert len(res.gps) == 3 and res.confusion.shape == (3, 3)


def test_a_dataset_without_mode_gets_no_accuracy():
    X, y, mode, _ = _planted(7)
    t = np.arange(len(y)) / 20.0
    ds = Dataset(t=t, theta=X[:, 0], theta_dot=X[:, 1], theta_ddot=X[:, 2], tau=y)
    res = classify_modes(ds, 2, seed=0)
    assert res.accuracy is None and res.n_modes == 2


def test_the_ar1_perturbed_emission_is_shared_by_the_modes_and_white_is_not():
    X, y, mode, label = _planted(7, push=True)
    lab = np.where(label == 1, mode + 3, mode)
    ar = PhysicalModeEmissions(X, y, 3, perturbed=True).fit(lab, 0, None)
    white = PhysicalModeEmissions(X, y, 3, perturbed=True, disturbance="white").fit(lab, 0, None)
    assert ar.shape == white.shape == (len(y), 6)
    assert np.allclose(ar[:, 3:], ar[:, 3:4]) and not np.allclose(white[:, 3:], white[:, 3:4])
    assert np.allclose(ar[:, :3], white[:, :3])  # the nominal states are the same
    with pytest.raises(ValueError, match="disturbance must be one of"):
        PhysicalModeEmissions(X, y, 3, perturbed=True, disturbance="red")


def test_smooth_planted_pushes_are_caught_and_the_modes_carried_through_them():
    # pushes as on the rig: a smooth half-sine of 0.3-1.5 s and 0.1-0.8 N m
    X, y, mode, _ = _planted(8)
    rng = np.random.default_rng(8)
    label = np.zeros(len(y))
    for start in range(30, len(y) - 40, 75):
        n = int(rng.integers(6, 31))
        y[start:start + n] += rng.choice([-1, 1]) * rng.uniform(0.1, 0.8) * np.sin(np.linspace(0, np.pi, n))
        label[start + 1:start + n - 1] = 1
    lab, mem, model = physical_mode_labels(X, y, 3, pi=0.995, rng=np.random.default_rng(8), perturbed=True)
    pert = lab >= 3
    assert np.mean(pert[label == 1]) >= 0.8 and np.mean(~pert[label == 0]) >= 0.97
    assert mode_accuracy(lab % 3, mode, 3)[0] >= 0.97
