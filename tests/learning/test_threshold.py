"""The label threshold DisturbanceSEM chooses from the data (learning/sem/threshold.py): planted
cases where each alternative is the right one.

One back-and-forth run visits every state twice per direction.  The kept chain's membership
is planted: a sure push (P(perturbed) 0.99) and an ambiguous block (0.75), as a chain that
flags a stretch in half its draws has it.  The run is built twice, once with a push on the
ambiguous block (the right threshold is the MAP label 1/2, which flags it) and once without
(the right threshold is 0.9, above 0.75, which keeps it nominal); the hyperparameters are those
of a GP fitted on the MAP split's nominal set both times (what the kept chain knows), so the
truth enters only through the torque.  The criterion must pick the right threshold each way.
"""
from __future__ import annotations

import numpy as np
import pytest

from learning import DisturbanceSEM
from learning.sem.mean_model import standstill_mask
from learning.sem.threshold import THRESHOLD_CANDIDATES, THRESHOLD_CRITERION, ThresholdChoice, choose_threshold

from .two_periods import N, NAMES, two_period_run

SURE = np.arange(6, 26)            # rising visit of theta ~ 0.3-0.9 rad, period 0
AMBIGUOUS = np.arange(86, 106)     # falling visit of theta ~ -0.3 to -1 rad, period 0 (its twin: period 1)


def _run(push_ambiguous: bool, seed: int):
    """(X, tau): a 0.25 N m push of 1 s on SURE, and on AMBIGUOUS (the other way) when ``push_ambiguous``."""
    return two_period_run(seed, [(SURE, 1.0)] + ([(AMBIGUOUS, -1.0)] if push_ambiguous else []))


def _choice(push_ambiguous: bool, seed: int) -> ThresholdChoice:
    X, y = _run(push_ambiguous, seed)
    memb = np.full(N, 0.01)
    memb[SURE], memb[AMBIGUOUS] = 0.99, 0.75
    sem = DisturbanceSEM(feature_names=NAMES, random_state=seed)
    sem._tau_sd = float(np.std(y))
    rng = np.random.default_rng(seed)
    map_nominal = memb <= 0.5
    hyper = sem._fit_gp(X[map_nominal], y[map_nominal], None, True, 200, rng).hyperparameters_
    moving = standstill_mask(X[:, 1], sem.standstill_speed)
    return choose_threshold(memb, lambda Xs, ys: sem._fit_gp(Xs, ys, hyper, False, 0, rng), X, y, moving,
                            5, 0.95, (0.01, 1.0), 0.1, 40)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_pushed_ambiguous_block_is_flagged(seed):
    c = _choice(True, seed)
    assert c.chosen == 0.5, c.scores
    assert c.scores[0] > c.scores[2] + 1.0
    assert c.criterion == THRESHOLD_CRITERION and c.candidates == THRESHOLD_CANDIDATES


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_an_unpushed_ambiguous_block_stays_nominal(seed):
    c = _choice(False, seed)
    assert c.chosen > 0.75, c.scores
    assert c.chosen == 0.9 and c.scores[0] == c.scores[1]  # 0.5 and 0.7 make the same split here
    assert c.scores[2] > c.scores[0] + 1.0


def test_equal_splits_keep_the_map_label():
    X, y = _run(False, 0)
    memb = np.full(N, 0.01)
    memb[SURE] = 0.99  # nothing between 0.5 and 0.9: every candidate makes the same split
    sem = DisturbanceSEM(feature_names=NAMES)
    sem._tau_sd = float(np.std(y))
    rng = np.random.default_rng(0)
    hyper = sem._fit_gp(X, y, None, True, 200, rng).hyperparameters_
    c = choose_threshold(memb, lambda Xs, ys: sem._fit_gp(Xs, ys, hyper, False, 0, rng), X, y,
                         np.ones(N, bool), 5, 0.95, (0.01, 1.0), 0.1, 40)
    assert c.chosen == 0.5 and len(set(c.scores)) == 1


def test_bad_candidates_are_refused():
    with pytest.raises(ValueError, match="candidates must lie in"):
        choose_threshold(np.zeros(10), None, None, None, None, 5, 0.95, (0.01, 1.0), 0.1, 4, candidates=(0.5, 1.0))


def test_the_fit_records_its_threshold_and_labels_by_it():
    X, y = _run(True, 0)
    sem = DisturbanceSEM(feature_names=NAMES, random_state=0, n_iter=6, burn_in=3).fit(X, y)
    c = sem.threshold_choice_
    assert c.chosen in THRESHOLD_CANDIDATES and len(c.scores) == len(THRESHOLD_CANDIDATES)
    assert np.array_equal(sem.labels_, (sem.membership_ > c.chosen).astype(np.int8))
    given = DisturbanceSEM(feature_names=NAMES, random_state=0, n_iter=6, burn_in=3, label_threshold=0.5).fit(X, y)
    assert given.threshold_choice_ is None
    assert np.array_equal(given.labels_, (given.membership_ > 0.5).astype(np.int8))
