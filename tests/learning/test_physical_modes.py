"""K payload modes (learning/sem/physical_modes.py, classify_modes) against enumeration,
closed form and planted cases."""
import itertools
import math

import numpy as np
import pytest

from learning import Dataset, classify_modes, mode_accuracy
from learning.sem import engine as sem
from learning.sem import sampler
from learning.sem.mode_selection import long_run_share, select_modes
from learning.sem.physical_modes import PhysicalModeEmissions, physical_basis, physical_mode_labels


def test_ffbs_with_a_transition_matrix_equals_enumeration():
    rng = np.random.default_rng(0)
    K, T = 4, 5
    A = sampler.product_transition(0.9, 2, 0.8, 2)
    assert np.allclose(A.sum(axis=1), 1) and A[0, 0] == pytest.approx(0.72)
    ll = rng.normal(size=(T, K))
    post = np.zeros((T, K))
    logZ = -np.inf
    for w in itertools.product(range(K), repeat=T):
        w = np.array(w)
        lp = sem.complete_data_objective(ll, w, A)
        logZ = np.logaddexp(logZ, lp)
        post[np.arange(T), w] += math.exp(lp)
    draws, lz = sampler.ffbs_k_state(ll, A, np.random.default_rng(1), return_logZ=True, size=40000)
    assert lz == pytest.approx(logZ, abs=1e-12)
    freq = np.stack([np.mean(draws == k, axis=0) for k in range(K)], axis=1)
    assert np.max(np.abs(freq - post / post.sum(axis=1, keepdims=True))) < 0.012  # 40k draws: 3 sd ~ 0.0075


def test_a_sticky_float_and_its_matrix_give_the_same_prior():
    lab = np.array([0, 0, 1, 1, 1, 2, 0])
    K, pi = 3, 0.9
    A = np.full((K, K), (1 - pi) / (K - 1)) + (pi - (1 - pi) / (K - 1)) * np.eye(K)
    assert sampler.log_prior(lab, K, pi) == pytest.approx(sampler.log_prior(lab, K, A), abs=1e-12)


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
    assert select_modes(X, y, perturbed=False, pi=0.995, seed=0)[0].n_modes == 3
    X1, y1, _, _ = _planted(6, gains=(1.01,))
    assert select_modes(X1, y1, perturbed=False, pi=0.995, seed=0)[0].n_modes == 1


def test_long_run_share_counts_runs():
    lab = np.array([0] * 50 + [1] * 3 + [0] * 10 + [1] * 45)
    assert long_run_share(lab, 2, 40) == pytest.approx([50 / 60, 45 / 48])


def test_the_basis_is_the_rigid_body_one():
    X = np.array([[0.5, 1.0, 2.0, 1.0]])
    phi = physical_basis(X)[0]
    assert phi[1] == pytest.approx(math.sin(0.5)) and phi[4] == 2.0 and phi[3] == pytest.approx(math.tanh(20.0))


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


# --------------------------------------------------------------- the choices of classify_modes
def _dataset(X, y, mode, label=None):
    t = np.arange(len(y)) / 20.0
    return Dataset(t=t, theta=X[:, 0], theta_dot=X[:, 1], theta_ddot=X[:, 2], tau=y, mode=mode.astype(np.int64),
                   label=None if label is None else label.astype(np.int8))


def _smooth_pushes(y, seed: int, every: int = 75):
    """Half-sine pushes of 0.3-1.5 s and 0.1-0.8 N m, as on the rig; returns (y, label)."""
    rng = np.random.default_rng(seed)
    y, label = y.copy(), np.zeros(len(y))
    for start in range(30, len(y) - 40, every):
        n = int(rng.integers(6, 31))
        y[start:start + n] += rng.choice([-1, 1]) * rng.uniform(0.1, 0.8) * np.sin(np.linspace(0, np.pi, n))
        label[start + 1:start + n - 1] = 1
    return y, label


def test_auto_picks_among_the_very_fits_that_fixed_k_makes():
    # the same code path and seed: --modes auto's chosen fit is --modes K's, label for label
    X, y, mode, _ = _planted(9)
    auto = classify_modes(_dataset(X, y, mode), "auto", seed=3, fit_gps=False)
    fixed = classify_modes(_dataset(X, y, mode), auto.n_modes, seed=3, fit_gps=False)
    assert auto.n_modes == 3 and np.array_equal(auto.labels, fixed.labels)
    assert auto.gravity_gains == fixed.gravity_gains
    rec = auto.choices["n_modes"]["candidates"]
    assert [r["n_modes"] for r in rec] == [1, 2, 3, 4] and sum(r["chosen"] for r in rec) == 1
    bic3 = next(r["bic"] for r in rec if r["n_modes"] == 3)
    assert bic3 == pytest.approx(fixed.choices["n_modes"]["bic"])


@pytest.mark.parametrize("gains, K", [((1.01,), 1), ((0.72, 1.31), 2), ((0.72, 1.01, 1.31), 3)])
def test_auto_picks_the_planted_number_of_modes(gains, K):
    X, y, mode, _ = _planted(10 + K, gains=gains)
    assert classify_modes(_dataset(X, y, mode), "auto", seed=0, fit_gps=False).n_modes == K


def test_auto_with_pushes_fits_its_candidates_with_the_perturbed_state():
    # the bug of issue 18: the K = 3 candidate fitted without the perturbed state merged the modes
    X, y, mode, _ = _planted(12)
    y, label = _smooth_pushes(y, 12)
    res = classify_modes(_dataset(X, y, mode, label), "auto", perturbed=True, seed=0, fit_gps=False)
    assert res.n_modes == 3 and res.accuracy >= 0.95
    assert all(r["perturbed"] for r in res.choices["n_modes"]["candidates"])
    assert np.mean(res.perturbed[label == 1]) >= 0.8


@pytest.mark.parametrize("noise", [0.01, 0.05])
def test_the_perturbed_state_is_added_for_pushes_and_not_without(noise):
    # planted both ways: smooth pushes -> added; the same record without them -> not, also
    # when the sensor noise (0.05 N m) is above the perturbed model's nominal floor
    from learning.sem.mode_selection import fit_modes, perturbed_evidence

    X, y, mode, _ = _planted(13)
    y = y + np.random.default_rng(14).normal(0, noise, len(y))
    pushed, label = _smooth_pushes(y, 13)
    for data, want in ((y, False), (pushed, True)):
        nominal = fit_modes(X, data, 3, perturbed=False, pi=0.995, seed=0)
        ev = perturbed_evidence(X, data, nominal, pi=0.995)
        assert ev["added"] is want, ev
    res = classify_modes(_dataset(X, pushed, mode, label), 3, perturbed="auto", seed=0, fit_gps=False)
    clean = classify_modes(_dataset(X, y, mode), 3, perturbed="auto", seed=0, fit_gps=False)
    assert res.perturbed is not None and res.choices["perturbed"]["added"]
    assert res.accuracy >= 0.95  # pushes of 0.1 N m under 0.05 N m noise: caught is not the point here
    assert np.mean(res.perturbed[label == 1]) >= (0.8 if noise < 0.02 else 0.6)
    assert clean.perturbed is None and not clean.choices["perturbed"]["added"]
    with pytest.raises(ValueError, match="perturbed must be"):
        classify_modes(_dataset(X, y, mode), 3, perturbed="yes")
