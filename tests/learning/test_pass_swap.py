"""Which pass through a region is the nominal one: the held-out criterion (learning.sem.selection.heldout_loglik,
the score the chain choice ranks splits by) on a planted "pass swap" (issue 18, docs/learning.md "The post-release
false alarms are a pass swap").

A region of (theta, direction) is crossed on two passes. Pass A is nominal and borders a 0.3 N m push (it is
flagged at no extra switch if it is called perturbed); pass B carries a slow ramp push, 0 -> 0.08 N m, whose edges
the residual cannot see (it rises from zero and ends in the standstill at the reversal). The data then admit two
splits that differ only in which pass is nominal, and the criterion prefers the wrong one (A perturbed, B
nominal): this is the mechanism of the tuning box's worst false alarms (tune-rig 2013, tune-rig-2x 2008). With a
third, clean pass through the region the data decide, and the criterion prefers the truth. The two-pass test stays
a known limitation of the criterion (nothing in it changed); identify's default now gives every region the third
crossing (``scenarios.identify.PASSES`` 3, checked in tests/testbed/test_identification.py).
"""
import numpy as np
import pytest

from learning.gp.leave_out import leave_window_out
from learning.gp.regressor import GaussianProcess
from learning.sem.engine import gauss_loglik
from learning.sem.selection import heldout_loglik

SIGMA_D, PI, WINDOW = 0.15, 0.95, 5  # N m; the 20 Hz chain's stay and leave-out window


def _planted(passes: int, seed: int):
    """(X, y, truth (0/1, ambiguous as 1), moving, pass A's indices, pass B's pushed indices)."""
    rng = np.random.default_rng(seed)
    line = np.linspace
    hold = lambda th: (np.full(4, th), np.zeros(4), False)  # standstill at a reversal: no label evidence
    parts = [(line(-0.4, -0.65, 10), np.full(10, 0.3), True),  # a push ...
             (line(-0.7, -1.2, 16), np.zeros(16), True),  # ... and right after it pass A, nominal
             hold(-1.2), (line(-1.2, 1.2, 60), np.zeros(60), True), hold(1.2),
             (line(1.2, -0.5, 40), np.zeros(40), True),
             (line(-0.5, -1.2, 31), np.r_[line(0.0, 0.02, 12), line(0.02, 0.08, 19)], True),  # pass B: a slow ramp
             hold(-1.2), (line(-1.2, 1.2, 60), np.zeros(60), True)]
    if passes == 3:
        parts += [hold(1.2), (line(1.2, -1.2, 60), np.zeros(60), True), hold(-1.2),
                  (line(-1.2, 0.0, 30), np.zeros(30), True)]
    theta = np.concatenate([p[0] for p in parts])
    push = np.concatenate([p[1] for p in parts])
    moving = np.concatenate([np.full(len(p[0]), p[2]) for p in parts])
    direction = np.where(moving, np.sign(np.gradient(theta)), 0.0)
    y = 0.7 * np.sin(theta) + 0.05 * direction + push + 0.01 * rng.standard_normal(theta.size)  # gravity, friction
    truth = (np.abs(push) >= 0.02).astype(np.int8)  # the label thresholds' ambiguous band counted as perturbed
    pass_b = np.where(truth == 1)[0]
    return np.column_stack([theta, direction]), y, truth, moving, np.arange(10, 26), pass_b[pass_b > 50]


def _score(X, y, labels, moving) -> float:
    """heldout_loglik of the split ``labels``: the GP on its nominal set, leave-window-out residuals."""
    nominal = (labels == 0) & moving
    gp = GaussianProcess(lengthscale=[1.0, 1.0], sigma_y=1.0, sigma_n=0.02, optimizer=None,
                         feature_names=("theta", "sgn_theta_dot")).fit(X[nominal], y[nominal])
    mu, var = leave_window_out(gp, X, nominal, WINDOW)
    ll = np.zeros((y.size, 2))
    r, v = (y - mu)[moving], var[moving]
    ll[moving] = np.column_stack([gauss_loglik(r, v), gauss_loglik(r, v + SIGMA_D ** 2)])
    return heldout_loglik(ll, moving, PI)


def _truth_and_swap(passes, seed):
    X, y, truth, moving, a, b = _planted(passes, seed)
    swapped = truth.copy()
    swapped[a], swapped[b] = 1, 0
    return _score(X, y, truth, moving), _score(X, y, swapped, moving)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_two_passes_the_criterion_prefers_the_swap(seed):
    """The known limitation: on two passes the wrong pass is called nominal (by 26-64 nats on these seeds)."""
    truth, swapped = _truth_and_swap(2, seed)
    assert swapped > truth + 10.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_third_clean_pass_decides_for_the_truth(seed):
    """The planted case the criterion must pass: a third pass makes the truth the better split (by 42-56 nats)."""
    truth, swapped = _truth_and_swap(3, seed)
    assert truth > swapped + 10.0
