"""The verdict's closed probe cycles (issue 19; docs/passivity.md, "Closed cycles from rest").

A probe pinned to the contact site drives the load from rest at +A around 3 closed
cycles +A -> -A -> +A at a cruise speed, resting 0.3 s at every turn.  Each rest is a
state where the interval checks may begin (``controllers.settled``), and the end of a
cycle is the state it started from, so the storage's change over a cycle is what the
controller holds (a tank, a delay line) and the dissipation inequality asks only that
the cycles take energy.  This is the experiment that sees negative damping below the
load's mode, which the free load never shows: a loop that makes energy at speed and
loses it again to friction at low speed passes, one that makes it faster than
friction takes it fails.

``scenarios.protocols.passivity.probe_runs`` runs them.  The amplitudes and speeds are the verdict's own, not the grid test's physics check's
(tests/scenarios/test_passivity_grid.py).
"""
from __future__ import annotations

import testbed  # a lazy package: MuJoCo is imported when the first rig is built

__all__ = ["PROBE_CYCLES", "probe_schedule"]

#: (amplitude rad, cruise speed rad/s): slow, middle and fast, the fast one at the
#: ring-downs' 10 rad/s.
PROBE_CYCLES = ((0.2, 2.0), (0.5, 6.0), (0.8, 10.0))


def probe_schedule(rig, amplitude: float, speed: float):
    """``testbed.ProbeDrive``: 0 -> +A, then 3 cycles +A -> -A -> +A at ``speed``, 0.3 s at rest at each turn."""
    A = float(amplitude)
    return testbed.ProbeDrive.sweep((0.0, A, -A, A, -A, A, -A, A), float(speed), rig.dt, ramp=min(0.2, 0.5 * A / speed))

