"""The chain choice's rule on small planted cases, with GPs of fixed hyperparameters (no
hyperparameter optimisation, no MuJoCo): survivors of tools/mutants.py on
learning/sem/chain_choice.py (issue 22, seed-1 sample).  Each test names the mutants it kills.

The rule (module doc): Theta_0 on the undisputed moving samples when there are at least
``min_common`` of them, else the hyperparameters of the chain of highest objective; the
chain of highest held-out score is kept, a tie (within 1e-9 nats) going to the higher
objective; with an explicit mean, every GP is fitted on the torque minus h' beta.
"""
from __future__ import annotations

import dataclasses
import types

import numpy as np
import pytest

from learning.gp.regressor import GaussianProcess
from learning.sem.chain_choice import ChainChoice, choose_chain, kept_chain, physics_labels, physics_start
from learning.sem.engine import ChainResult
from learning.sem.mean_model import FEATURE_ORDER, explicit_mean, mean_basis

N = 80


def _run(seed=0):
    """theta, theta_dot, theta_ddot of a sine sweep (rad, rad/s, rad/s^2) and a torque (N m):
    gravity, inertia and viscous terms, noise 5 mN m, one 0.3 N m push on samples 30-37."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) / 20.0
    th, thd, thdd = np.sin(t), np.cos(t), -np.sin(t)
    X = np.column_stack([th, thd, thdd])
    tau = 0.7 * np.sin(th) + 0.02 * thd + 8e-3 * thdd + rng.normal(0.0, 0.005, N)
    push = np.arange(30, 38)
    tau[push] += 0.3
    return X, tau, push


def _gp(Xs, ys):
    return GaussianProcess(lengthscale=[0.8, 0.8, 1.5], sigma_y=1.0, sigma_n=0.1, optimizer=None).fit(Xs, ys)


def _chain(c, flagged, objective, hyper="hyper-0"):
    lab = np.zeros(N, np.int8)
    lab[flagged] = 1
    memb = np.column_stack([1.0 - lab, lab]).astype(float)
    return ChainResult(chain=c, init=f"planted-{c}", trace=(), membership=memb, objective=objective,
                       labels=lab, model=types.SimpleNamespace(hyper=hyper, sigma_d=0.2))


class _Fits:
    """fit_common / fit_fixed that record what they are given and return fixed-hyperparameter GPs."""

    def __init__(self):
        self.common, self.fixed = [], []

    def fit_common(self, Xs, ys, start):
        self.common.append((ys.copy(), start))
        return types.SimpleNamespace(hyperparameters_="theta-0")

    def fit_fixed(self, Xs, ys, hyper):
        self.fixed.append((ys.copy(), hyper))
        return _gp(Xs, ys)


def _choose(results, fits, min_common=20, mean=None, y=None):
    X, tau, _ = _run()
    return choose_chain(results, fits.fit_common, fits.fit_fixed, X, tau if y is None else y, np.ones(N, bool), 3,
                        0.95, (0.01, 1.0), min_common, mean)


def test_the_choice_is_immutable():
    """Kills ``ChainChoice``'s ``frozen=True`` dropped (results are immutable, the guide)."""
    with pytest.raises(dataclasses.FrozenInstanceError):
        ChainChoice(0, (1.0,), 3).chosen = 1


def test_one_chain_is_kept_without_a_fit():
    """Kills the single-chain shortcut's ``== 1`` made ``== 0`` and its ``common_samples`` 0
    made 1 or -1: with one chain there is nothing to compare, so no GP is fitted, no Theta_0
    (common_samples 0) and no score."""
    fits = _Fits()
    _, _, push = _run()
    choice = _choose([_chain(0, push, 1.0)], fits)
    assert choice.chosen == 0 and choice.common_samples == 0 and np.isnan(choice.scores).all()
    assert fits.common == [] and fits.fixed == []


@pytest.mark.parametrize("extra, fitted", [(0, True), (1, False)])
def test_theta_0_needs_min_common_undisputed_samples(extra, fitted):
    """Kills ``>= min_common`` made ``>``: with exactly ``min_common`` undisputed samples
    Theta_0 is fitted on them (from the best chain's hyperparameters) and every split is
    scored with it; with one fewer, the best chain's own hyperparameters are used."""
    _, _, push = _run()
    results = [_chain(0, push, 1.0, "hyper-0"), _chain(1, np.arange(50, 60), 2.0, "hyper-1")]
    undisputed = N - len(push) - 10
    fits = _Fits()
    choice = _choose(results, fits, min_common=undisputed + extra)
    assert choice.common_samples == undisputed
    assert [h for _, h in fits.common] == (["hyper-1"] if fitted else [])
    assert [h for _, h in fits.fixed] == ["theta-0" if fitted else "hyper-1"] * 2


def test_the_higher_score_wins_even_by_a_fraction_of_a_nat():
    """Kills the tie tolerance 1e-9 nats made 1 + 1e-9: two splits whose scores differ by
    less than a nat (one flags a single extra nominal sample); the better split is kept even
    though the other chain has the higher objective."""
    _, _, push = _run()
    results = [_chain(0, push, 0.0), _chain(1, np.append(push, 60), 5.0)]
    choice = _choose(results, _Fits())
    gap = choice.scores[0] - choice.scores[1]
    assert 1e-6 < gap < 1.0, choice.scores  # the planted case: a real but small difference
    assert choice.chosen == 0


def _exact_physics():
    """Torque exactly on the mean basis (plus 1 mN m noise) and the basis: the explicit mean
    explains it, so every GP sees residuals of about 1 mN m."""
    X, _, _ = _run()
    H = mean_basis(X[:, 0], X[:, 1], X[:, 2])
    beta = np.array([0.05, 0.7, 0.02, 0.1, 8e-3, 0.05, 0.02, 0.01])
    y = H @ beta + np.random.default_rng(3).normal(0.0, 1e-3, N)
    return X, H, y


def test_with_an_explicit_mean_theta_0_is_fitted_on_the_residual():
    """Kills ``y - mean(common)`` made ``y + mean(common)`` in the common fit."""
    X, H, y = _exact_physics()
    _, _, push = _run()
    fits = _Fits()
    _choose([_chain(0, push, 1.0), _chain(1, np.arange(50, 60), 2.0)], fits,
            mean=lambda train: explicit_mean(H, y, train), y=y)
    assert np.max(np.abs(y)) > 0.5
    assert len(fits.common) == 1 and np.max(np.abs(fits.common[0][0])) < 0.01
    assert all(np.max(np.abs(ys)) < 0.01 for ys, _ in fits.fixed)


def _est(exact_max_samples, calls):
    def fit_gp(Xs, ys, h, optimise, max_iter, rng, project):
        calls.append((ys.copy(), project, optimise))
        return _gp(Xs, ys)
    return types.SimpleNamespace(chain_choice="heldout", exact_max_samples=exact_max_samples, hyper_max_iter=5,
                                 window=3, pi=0.95, _fit_gp=fit_gp)


@pytest.mark.parametrize("exact_max_samples, project", [(N, False), (N - 1, True), (10, True)])
def test_the_gps_are_projected_only_above_exact_max_samples(exact_max_samples, project):
    """Kills ``n > exact_max_samples`` made ``>=`` and n read from ``X.shape[1]`` (the number
    of inputs, 3): the chain choice's GPs are exact up to ``exact_max_samples`` samples and
    projected above (``DisturbanceSEM.exact_max_samples``).  Also kills the fixed fits'
    ``optimise=False`` made True: Theta_0 is optimised once (the common fit) and then kept."""
    X, tau, push = _run()
    calls = []
    results = [_chain(0, push, 1.0), _chain(1, np.arange(50, 60), 2.0)]
    kept_chain(_est(exact_max_samples, calls), X, tau, results, np.random.default_rng(0), 20, (0.01, 1.0),
               np.ones(N, bool), None)
    assert len(calls) == 3 and all(p is project for _, p, _ in calls)
    assert [o for *_, o in calls] == [True, False, False]  # Theta_0 optimised once, then kept


def test_kept_chain_passes_the_explicit_mean_on():
    """Kills ``None if H is None`` made ``H is not None`` (the explicit mean dropped when a
    basis is given): every GP of the choice sees the torque minus h' beta."""
    X, H, y = _exact_physics()
    _, _, push = _run()
    calls = []
    kept_chain(_est(N, calls), X, y, [_chain(0, push, 1.0), _chain(1, np.arange(50, 60), 2.0)],
               np.random.default_rng(0), 20, (0.01, 1.0), np.ones(N, bool), H)
    assert len(calls) == 3 and all(np.max(np.abs(ys)) < 0.01 for ys, *_ in calls)


@pytest.mark.parametrize("c", [1.0, 2.5])
def test_physics_start_on_noise_free_physics_flags_exactly_the_push(c):
    """Kills the scale floor ``max(robust_scale, 1e-12)`` made ``max(..., -1 + 1e-12)``: torque
    exactly on the basis but for one push, so after the first trim the residuals are rounding
    (MAD about 1e-16); the floor keeps rounding from being flagged, and exactly the push starts
    perturbed, at any threshold ``c`` (at c = 1 a zero-floored scale flags rounding)."""
    X, H, y = _exact_physics()
    y = H @ np.array([0.05, 0.7, 0.02, 0.1, 8e-3, 0.05, 0.02, 0.01])
    y[40:46] += 0.2
    lab = physics_start(H, y, np.ones(N, bool), c)
    assert np.array_equal(np.flatnonzero(lab), np.arange(40, 46))


def test_physics_labels_read_the_inputs_by_name():
    """Kills ``feature_names or FEATURE_ORDER`` made ``and``: no names means FEATURE_ORDER's
    columns; names in another order pick the same physical inputs (the same labels as the
    columns in FEATURE_ORDER); without theta_ddot among them, the fallback."""
    X, tau, push = _run()
    ref = physics_labels(X, tau, None, np.ones(N, bool), 2.5, "fallback")
    assert tuple(FEATURE_ORDER) == ("theta", "theta_dot", "theta_ddot")
    assert ref[push].all() and ref.sum() < len(push) + 4
    perm = [2, 0, 1]
    names = [FEATURE_ORDER[i] for i in perm]
    assert np.array_equal(physics_labels(X[:, perm], tau, names, np.ones(N, bool), 2.5, "fallback"), ref)
    assert physics_labels(X[:, :2], tau, ["theta", "theta_dot"], np.ones(N, bool), 2.5, "fallback") == "fallback"
