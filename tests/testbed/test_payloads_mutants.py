"""Payload schedules and the rack against their documented contract (issue 22, tools/mutants.py
on testbed/payloads.py).  Each test names the defects it kills."""
import numpy as np
import pytest

from testbed.payloads import PayloadSchedule


@pytest.mark.parametrize("seed", range(12))
def test_random_schedules_come_in_shuffled_rounds_of_every_mode(seed):
    """Kills the swap that keeps a round from repeating the last mode broken (round_[0] made
    round_[-1] on its right: a round with one mode twice and one missing): the modes
    (initial, *modes) are consecutive permutations of all K, never the same twice in a row, and
    the switch times are at least min_dwell apart, margin from the ends."""
    K, switches, duration = 3, 8, 40.0
    s = PayloadSchedule.random((0.0, 0.3, 0.6), switches, duration, np.random.default_rng(seed),
                               min_dwell=3.0, margin=1.0)
    order = (s.initial, *s.modes)
    assert len(order) == switches + 1
    for j in range(0, len(order) - K + 1, K):
        assert sorted(order[j:j + K]) == list(range(K)), order
    assert all(a != b for a, b in zip(order, order[1:])), order
    t = np.array(s.times)
    assert t[0] >= 1.0 and t[-1] <= duration - 1.0 and np.all(np.diff(t) >= 3.0 - 1e-12)


def test_switches_that_just_fit_are_placed_and_those_that_do_not_are_refused():
    """Kills the fit check `span <= 0` made `<= 1` or `<= -1`: two switches 3 s apart with 1 s
    margins fit into 5.5 s (span 0.5 s) and not into 5 s (span 0)."""
    rng = np.random.default_rng(0)
    s = PayloadSchedule.random((0.0, 0.3), 2, 5.5, rng, min_dwell=3.0, margin=1.0)
    assert len(s.times) == 2 and s.times[0] >= 1.0 and s.times[1] <= 4.5
    with pytest.raises(Exception, match="do not fit in 5.0 s"):
        PayloadSchedule.random((0.0, 0.3), 2, 5.0, rng, min_dwell=3.0, margin=1.0)
