"""DisturbanceSEM's membership_ (posterior="final"): the exact marginals of the sticky chain
under the final GP and sigma_d, checked against brute-force enumeration, and on a planted run
flagging the push and passing the rest; posterior="draws" keeps the chains' draw frequencies."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from learning import DisturbanceSEM
from learning.baselines import sticky_marginals

from .two_periods import N, NAMES, two_period_run

PUSH = np.arange(6, 26)


def _run(seed: int):
    return two_period_run(seed, [(PUSH, 1.0)])


def test_sticky_marginals_match_enumeration():
    rng = np.random.default_rng(3)
    ll, pi = rng.normal(0, 2, (7, 2)), 0.8
    p = np.zeros(2)
    acc = np.zeros(7)
    for w in itertools.product((0, 1), repeat=7):
        w = np.array(w)
        lp = np.log(0.5) + np.sum(np.where(w[1:] == w[:-1], np.log(pi), np.log1p(-pi))) + ll[np.arange(7), w].sum()
        acc += np.exp(lp) * w
        p[0] += np.exp(lp)
    np.testing.assert_allclose(sticky_marginals(ll, pi)[:, 1], acc / p[0], rtol=1e-10)


@pytest.mark.parametrize("seed", [0, 1])
def test_final_membership_is_the_posterior_and_separates_the_planted_push(seed):
    X, y = _run(seed)
    sem = DisturbanceSEM(feature_names=NAMES, random_state=seed, n_iter=8, burn_in=4).fit(X, y)
    np.testing.assert_allclose(sem.membership_, sticky_marginals(sem.emissions_, sem.pi)[:, 1], rtol=0, atol=1e-12)
    others = np.setdiff1d(np.arange(N), np.arange(PUSH[0] - 2, PUSH[-1] + 3))
    assert np.mean(sem.membership_[PUSH] > 0.5) >= 0.9     # caught
    assert np.mean(sem.membership_[others] < 0.5) >= 0.95  # passed (the reversals may flag a few)
    assert sem.gp_.X_train_.shape[0] == int(np.count_nonzero((sem.labels_ == 0) & sem.moving_))


def test_draws_membership_is_the_chains_draw_frequency():
    X, y = _run(0)
    sem = DisturbanceSEM(feature_names=NAMES, random_state=0, n_iter=8, burn_in=4, posterior="draws").fit(X, y)
    k = sem.membership_ * (8 - 4)
    np.testing.assert_allclose(k, np.round(k), atol=1e-12)  # multiples of 1 / (post-burn-in draws)
    with pytest.raises(ValueError, match="posterior must be one of"):
        DisturbanceSEM(posterior="exact").fit(X, y)
