"""Tests of ``controllers/feedforward.py`` written against mutants that survived (issue 22,
docs/testing.md): planted predictors with a closed-form answer."""
from __future__ import annotations

import math

import pytest

from controllers import ExpansionMismatchError, GPFeedforward

from .conftest import Expansion, expansion_predictor


def test_gp_with_a_branch_speed_is_the_average_of_the_two_branches():
    """Kills the minus branch's velocity slot written to the wrong feature: with
    f(x) = theta + 2 theta_dot + theta_dot^2, the average of x = (theta, +v, 0) and
    (theta, -v, 0) is theta + v^2 (the odd term cancels; the class docstring)."""
    v = 0.3
    ff = GPFeedforward(lambda x: x[0] + 2.0 * x[1] + x[1] ** 2, 3, branch_speed=v)
    for theta in (-0.7, 0.0, 1.1):
        assert ff(theta, 0.5) == pytest.approx(theta + v * v, abs=1e-12)
        assert ff.position_part(theta) == pytest.approx(theta + v * v, abs=1e-12)


def test_an_expansion_wrong_only_near_zero_is_refused(expansion):
    """Kills the check's angles collapsed (``np.linspace(-1.5, 1.5, 7)``: "a few angles in
    +-1.5 rad"): a predictor that differs from the expansion by a narrow 0.1 N m bump at
    theta = 0 (nothing at +-1.5 rad) is refused."""
    base = expansion_predictor(expansion, 3)

    def bumped(x):
        return base(x) + 0.1 * math.exp(-(x[0] / 0.05) ** 2)
    GPFeedforward(base, 3, expansion=expansion)  # the control
    with pytest.raises(ExpansionMismatchError, match="does not reproduce"):
        GPFeedforward(bumped, 3, expansion=expansion)
    assert isinstance(expansion, Expansion)


def test_evaluate_feedforward_defaults_to_rest_and_broadcasts_a_speed():
    """Kills evaluate_feedforward's default theta_dot 0 (the feedforward at rest, "for
    analysis") changed to +-1 rad/s: beta theta_dot is 0 at rest and beta v at a given v."""
    import numpy as np

    from controllers.feedforward import ViscousOvercompensation, evaluate_feedforward
    ff = ViscousOvercompensation(0.4)
    theta = np.array([[-0.5, 0.0], [0.3, 1.2]])
    np.testing.assert_array_equal(evaluate_feedforward(ff, theta), np.zeros((2, 2)))
    np.testing.assert_allclose(evaluate_feedforward(ff, theta, -2.0), np.full((2, 2), -0.8), rtol=1e-15)
