"""Tests of ``controllers/field.py`` written against mutants that survived (issue 22,
docs/testing.md): planted potentials and delay lines."""
from __future__ import annotations

import numpy as np
import pytest

from controllers import DelayedField, FieldFeedforward, GainError


def test_a_potential_wrong_only_near_the_end_of_the_range_is_refused():
    """Kills the check's range shrunk (``np.linspace(-1.5, 1.5, 13)``: the error says "over
    +-1.5 rad"): U = theta^2 belongs to p = -2 theta, except above 1 rad where a planted
    (theta - 1)^3 term makes -dU/dtheta differ by up to 0.75 N m; it must be refused."""
    def U(th):
        th = np.asarray(th, float)
        return th ** 2 + np.where(th > 1.0, (th - 1.0) ** 3, 0.0)
    FieldFeedforward(lambda th, v: -2.0 * th, position_part=lambda th: -2.0 * th,
                     potential=lambda th: np.asarray(th, float) ** 2)  # the control: accepted
    with pytest.raises(GainError, match="does not belong to the position part"):
        FieldFeedforward(lambda th, v: -2.0 * th, position_part=lambda th: -2.0 * th, potential=U)


def test_a_delay_of_zero_is_the_field_now():
    """Kills ``delay < 0`` to ``<= 0`` in ``DelayedField`` ("need delay >= 0 s"): delay 0 is
    allowed and returns the field of the current angle."""
    d = DelayedField(lambda th: -2.0 * th, delay=0.0, dt=1e-3)
    assert d.steps == 0
    assert [d(x, 0.0) for x in (0.1, 0.2, 0.3)] == pytest.approx([-0.2, -0.4, -0.6])
    with pytest.raises(GainError, match="delay >= 0"):
        DelayedField(lambda th: th, delay=-1e-3, dt=1e-3)
