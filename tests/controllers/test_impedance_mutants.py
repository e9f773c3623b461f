"""Tests of ``controllers/impedance.py`` written against mutants that survived (issue 22,
docs/testing.md)."""
from __future__ import annotations

import pytest

from controllers import GainError, ImpedanceController


def test_a_small_positive_spring_and_torque_limit_are_valid_and_zero_is_not():
    """Kills ``v <= 0.0`` to ``v <= 1.0`` in ``_gain``: a gain that must be > 0 may be 0.5."""
    ctl = ImpedanceController(0.2, 0.1, k_spring=0.5, tau_max=0.5)  # K_imp below the spring
    assert ctl.k_spring == 0.5 and ctl.tau_max == 0.5
    for kw in (dict(k_spring=0.0), dict(tau_max=0.0)):
        with pytest.raises(GainError, match="must be > 0"):
            ImpedanceController(3.5, 0.1, **kw)


def test_no_feedforward_torque_is_reported_before_the_first_step():
    """Kills the initial ``last_tau_ff`` changed: before any step nothing was applied (0 N m)."""
    assert ImpedanceController(3.5, 0.1).last_tau_ff == 0.0
