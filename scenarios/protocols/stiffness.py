"""The pure stiffness's single run (``scenarios.stiffness``; paper Fig. 9): the probe moves the
load slowly to +-AMPLITUDE about theta_0 and back under K_imp, B_imp.

The deferred import (numpy in simulate_stiffness): `sea run` builds the experiment's Config,
which reads these constants, to refuse bad input (--b-imp -5) before numpy (docs/cli.md,
"Fast answers")."""
from __future__ import annotations

from typing import TYPE_CHECKING

import testbed  # a lazy package: MuJoCo is imported when first used

if TYPE_CHECKING:
    from testbed import Rig

from .impedance import B_IMP, K_IMP, ProbeCyclesConfig, impedance

__all__ = ["K_IMP", "B_IMP", "AMPLITUDE", "SPEED", "RANGE", "UNITS", "simulate_stiffness"]

AMPLITUDE = 0.6  # rad about theta_0
SPEED = 0.2  # rad/s: slow, so inertia and damping stay small against K (theta - theta_0)
RANGE = 1.5  # rad: the range of motion the sweep must stay inside
UNITS = dict(stiffness="N m/rad", torque="N m", angle="rad")


CYCLES = ProbeCyclesConfig.CYCLES


def simulate_stiffness(rig: Rig, ff, *, K_imp=K_IMP, B_imp=B_IMP, theta_0=0.0, cycles=CYCLES, seed=0):
    """One run; returns (trajectory, samples used for the fit, controller)."""
    import numpy as np

    lo, hi = theta_0 - AMPLITUDE, theta_0 + AMPLITUDE
    ctrl = impedance(rig, K_imp, B_imp, theta_0, ff)  # refuses K_imp >= k_s before anything runs
    probe = testbed.ProbeDrive.sweep((theta_0, hi) + (lo, hi) * cycles + (theta_0,), SPEED, rig.dt, ramp=0.3)
    traj = testbed.run(rig, ctrl, len(probe.theta) * rig.dt, seed=seed, theta_init=theta_0, probe=probe)
    use = np.ones(len(traj), bool)
    use[: int(round(1.0 / rig.dt))] = False  # first second: the coupling settles
    return traj, use, ctrl
