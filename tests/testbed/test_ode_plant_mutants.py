"""The independent ODE plant's schedules (issue 22, tools/mutants.py on testbed/ode_plant.py).
Each test names the defects it kills."""
import numpy as np
import pytest

from testbed.ode_plant import PushSchedule


@pytest.mark.parametrize("seed", range(3))
def test_default_pushes_last_a_positive_time_and_do_not_overlap(seed):
    """Kills the default push length range (0.3, 1.5) s moved below zero at its low end (-0.7):
    every push lasts a positive time, starts after the quiet start, ends 0.5 s before the run
    does, and ends before the next begins (the gaps are drawn after each push)."""
    s = PushSchedule.random(200.0, np.random.default_rng(seed))
    onset = np.array([e.onset for e in s.episodes])
    length = np.array([e.duration for e in s.episodes])
    assert len(length) > 50 and np.all(length > 0)
    assert onset[0] >= 1.0 and onset[-1] + length[-1] <= 200.0 - 0.5
    assert np.all(onset[1:] >= onset[:-1] + length[:-1])
