"""Tests of ``controllers/modes.py`` written against mutants that survived (issue 22,
docs/testing.md)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from controllers.modes import StorageJumps


def test_storage_jumps_are_an_immutable_result():
    """Kills ``@dataclass(frozen=True)`` of ``StorageJumps`` turned to False (the guide: results
    are immutable, frozen dataclasses)."""
    z = np.zeros(0)
    s = StorageJumps(call=z, theta=z, old=z, new=z, jump=z)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.jump = np.ones(1)


def test_each_logged_switch_names_the_call_it_took_effect_at():
    """Kills the blend rule's switch-log index `calls - 1` made `calls` (or `- 2`): the logged
    call is the 0-based index of the call whose theta the log holds (StorageJumps.call), for the
    blend rule (a row at every posterior update) and the map rule."""
    import math

    from controllers.feedforward import AnalyticGravity
    from controllers.modes import ModeEstimator, SwitchingFeedforward
    mgr = (0.5, 0.9, 1.4)
    for rule in ("blend", "map"):
        ffs = [AnalyticGravity(m, mass_error=0.0) for m in mgr]
        sw = SwitchingFeedforward(ModeEstimator(ffs, sigma=0.08, decimation=1, min_speed=0.0), ffs, rule=rule)
        thetas = [0.8 + 0.001 * i for i in range(25)]
        for i, th in enumerate(thetas):
            if i:
                sw.observe_port(mgr[2] * math.sin(thetas[i - 1]), 0.0, 0.0)
            sw(th, 0.5)
        jumps = sw.storage_jumps()
        assert len(jumps.call) >= 1 and jumps.new[-1] == 2
        for call, th in zip(jumps.call, jumps.theta):
            assert thetas[call] == th, (rule, call)
        if rule == "blend":  # a row at every update: calls 1 .. 24
            assert list(jumps.call) == list(range(1, 25))
