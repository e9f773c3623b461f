"""TabulatedFeedforward against the exact feedforward it tabulates (issue 22, tools/mutants.py
on controllers/tabulated.py): planted predictors with a closed-form answer.  Each test names
the defects it kills."""
from __future__ import annotations

import math

import pytest

from controllers import ExpansionMismatchError, GPFeedforward, TabulatedFeedforward


def _counting(f):
    """A predictor that counts its calls (the exact path's cost) and evaluates f(x)."""
    calls = [0]

    def predict(x):
        calls[0] += 1
        return f(x)
    return predict, calls


def test_inside_the_range_every_interval_is_read_from_the_table():
    """Kills the table's range test `0 <= i` made `1 <= i` in __call__ and split: the first
    interval fell back to the exact feedforward (same value to 1e-9 N m, but an n-sized kernel
    evaluation on the 1 kHz path the class exists to avoid; "outside theta_range it falls back")."""
    predict, calls = _counting(lambda x: math.sin(x[0]) + 0.3 * x[3])
    tab = TabulatedFeedforward(GPFeedforward(predict, 4, use_sgn=True), theta_range=(-1.0, 1.0), step=1e-2,
                               atol=1e-6)
    calls[0] = 0
    for theta in (-1.0, -0.995, -0.5, 0.0, 0.7, 0.999):
        for v in (-1.0, 0.0, 1.0):
            assert tab(theta, v) == pytest.approx(math.sin(theta) + 0.3 * (v > 0) - 0.3 * (v < 0), abs=1e-6)
            p, r = tab.split(theta, v)
            assert p == pytest.approx(math.sin(theta), abs=1e-6)
            assert r == pytest.approx(0.3 * (v > 0) - 0.3 * (v < 0), abs=1e-6)
    assert calls[0] == 0
    tab(1.5, 0.0)  # outside: the exact one
    assert calls[0] > 0


def test_split_position_part_is_the_deadband_table_in_every_class():
    """Kills a coefficient row of split's position part p read from the wrong row (c[2] made
    c[1] or c[3]): with f = theta^3 - theta + 0.2 sgn, p is theta^3 - theta whatever the
    velocity's class, and p + r is the class's value."""
    tab = TabulatedFeedforward(GPFeedforward(lambda x: x[0] ** 3 - x[0] + 0.2 * x[3], 4, use_sgn=True),
                               theta_range=(-1.0, 1.0), step=1e-2, atol=1e-6)
    for theta in (-0.83, -0.2, 0.05, 0.61):
        for v, s in ((0.0, 0.0), (2.0, 1.0), (-2.0, -1.0)):
            p, r = tab.split(theta, v)
            assert p == pytest.approx(theta ** 3 - theta, abs=1e-9)
            assert p + r == pytest.approx(theta ** 3 - theta + 0.2 * s, abs=1e-9)


def test_the_default_tolerance_refuses_a_table_a_millinewton_metre_off():
    """Kills the default atol 1e-9 N m loosened (to 1 N m): a predictor that wiggles at the
    grid's own period (0.01 N m at 1000 rad^-1, a 1 mrad grid) cannot be tabulated and is refused."""
    ff = GPFeedforward(lambda x: 0.01 * math.sin(1000.0 * math.pi * x[0]), 3)
    with pytest.raises(ExpansionMismatchError, match="misses the exact feedforward"):
        TabulatedFeedforward(ff, theta_range=(-0.1, 0.1))
