"""The chain DisturbanceSEM keeps (learning/sem/chain_choice.py): planted cases for both alternatives.

The failure it addresses: every region of a back-and-forth run is visited twice in each
direction, and a push on one visit can be explained the other way round, the pushed visit
nominal (absorbed by the GP) and its unpushed twin flagged.  The planted data put one push
on the first or on the second visit; two chains carry the true split and the swapped one
(each with the hyperparameters of a GP fitted on its own nominal set, as a chain has them);
the criterion must keep the true split both ways.
"""
from __future__ import annotations

import types

import numpy as np
import pytest

from learning import DisturbanceSEM
from learning.sem.chain_choice import CHAIN_CRITERION, choose_chain, kept_chain, physics_start
from learning.sem.mean_model import mean_basis, standstill_mask
from learning.sem.engine import ChainResult

from .two_periods import N, NAMES, PERIOD, two_period_run


def _run(push_period: int, seed: int):
    """(X, tau, push indices, twin indices): one 0.25 N m push of 1 s on the rising visit
    of theta ~ 0.3-0.9 rad in period ``push_period`` (0 or 1); the twin is the same stretch
    of the other period."""
    start = 6 + PERIOD * push_period
    push = np.arange(start, start + 20)
    twin = push - PERIOD if push_period else push + PERIOD
    X, tau = two_period_run(seed, [(push, 1.0)])
    return X, tau, push, twin


def _chains(sem, X, y, splits, rng):
    """ChainResults carrying ``splits``, each with its own GP's hyperparameters."""
    out = []
    for c, lab in enumerate(splits):
        gp = sem._fit_gp(X[lab == 0], y[lab == 0], None, True, 200, rng)
        memb = np.column_stack([1.0 - lab, lab]).astype(float)
        model = types.SimpleNamespace(hyper=gp.hyperparameters_, sigma_d=0.1)
        out.append(ChainResult(chain=c, init=f"planted-{c}", trace=(), membership=memb, objective=0.0,
                               labels=lab, model=model))
    return out


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("push_period", [0, 1])
def test_the_true_split_is_kept_whichever_visit_was_pushed(push_period, seed):
    X, y, push, twin = _run(push_period, seed)
    sem = DisturbanceSEM(feature_names=NAMES, random_state=seed)
    sem._tau_sd = float(np.std(y))
    true, swapped = np.zeros(N, np.int8), np.zeros(N, np.int8)
    true[push], swapped[twin] = 1, 1
    moving = standstill_mask(X[:, 1], sem.standstill_speed)
    rng = np.random.default_rng(seed)
    for order in ((true, swapped), (swapped, true)):  # the order of the chains does not decide
        results = _chains(sem, X, y, order, rng)
        best, scores, choice = kept_chain(sem, X, y, results, rng, 40, (0.01, 1.0), moving, None)
        assert np.array_equal(order[best], true), (scores, push_period)
        assert scores[best] > max(s for i, s in enumerate(scores) if i != best)
        assert choice.criterion == CHAIN_CRITERION and choice.chosen == best


def test_identical_splits_fall_back_to_the_objective():
    X, y, push, _ = _run(1, 0)
    lab = np.zeros(N, np.int8)
    lab[push] = 1
    rng = np.random.default_rng(0)
    sem = DisturbanceSEM(feature_names=NAMES)
    sem._tau_sd = float(np.std(y))
    results = _chains(sem, X, y, (lab, lab), rng)
    results[1] = results[1].__class__(**{**results[1].__dict__, "objective": 5.0})
    moving = np.ones(N, bool)
    choice = choose_chain(results, lambda a, b, h: sem._fit_gp(a, b, h, True, 15, rng),
                          lambda a, b, h: sem._fit_gp(a, b, h, False, 0, rng), X, y, moving, 5, 0.95,
                          (0.01, 1.0), 40)
    assert choice.scores[0] == pytest.approx(choice.scores[1]) and choice.chosen == 1


def test_physics_start_flags_the_push_and_not_its_twin():
    X, y, push, twin = _run(1, 0)
    moving = np.ones(N, bool)
    lab = physics_start(mean_basis(X[:, 0], X[:, 1], X[:, 2]), y, moving, 2.5)
    assert lab[push].mean() > 0.5 and lab[twin].mean() < 0.1


def test_theta_0_is_fitted_on_the_samples_every_chain_calls_nominal():
    """Kills the loop that removes each chain's disturbed samples from the common set emptied
    (issue 22, tools/mutants.py on learning/sem/chain_choice.py): with two planted splits and all
    samples moving, Theta_0 is fitted on the samples neither flags, and only on them."""
    X, y, push, twin = _run(1, 0)
    sem = DisturbanceSEM(feature_names=NAMES)
    sem._tau_sd = float(np.std(y))
    rng = np.random.default_rng(0)
    a, b = np.zeros(N, np.int8), np.zeros(N, np.int8)
    a[push], b[twin] = 1, 1
    results = _chains(sem, X, y, (a, b), rng)
    seen = []

    def fit_common(Xs, ys, h):
        seen.append(len(ys))
        return sem._fit_gp(Xs, ys, h, True, 15, rng)
    choice = choose_chain(results, fit_common, lambda Xs, ys, h: sem._fit_gp(Xs, ys, h, False, 0, rng), X, y,
                          np.ones(N, bool), 5, 0.95, (0.01, 1.0), 40)
    undisputed = int(np.sum((a == 0) & (b == 0)))
    assert 40 <= undisputed < N - 10
    assert choice.common_samples == undisputed and seen == [undisputed]
