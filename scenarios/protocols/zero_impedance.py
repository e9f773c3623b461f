"""Zero impedance's single run (``scenarios.zero_impedance``; docs/design.md section 3): the probe
drives the load back and forth at constant speed over the range with K_imp = B_imp = 0,
and the interaction torque over the constant-velocity stretches is the metric."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

import controllers  # lazy packages: scipy and MuJoCo are imported when first used
import testbed

if TYPE_CHECKING:
    from testbed import Rig

from .impedance import ProbeCyclesConfig, impedance

__all__ = ["SPEED", "RANGE", "SETTLE", "UNITS", "simulate_zero_impedance", "zero_impedance_metrics"]

SPEED = 0.5  # rad/s, docs/design.md section 3 (+-0.5 rad/s)
RANGE = 1.2  # rad: sweeps over +-1.2, inside the +-1.5 range of motion
SETTLE = 0.3  # s after reaching cruise left out of the metric (the probe coupling's transient)
UNITS = dict(torque="N m", angle="rad")


CYCLES = ProbeCyclesConfig.CYCLES


def simulate_zero_impedance(rig: Rig, ff, *, speed: float = SPEED, cycles: int = CYCLES, seed: int = 0):
    """One run; returns (trajectory, metric mask, controller)."""
    waypoints = (-RANGE,) + (RANGE, -RANGE) * cycles
    probe = testbed.ProbeDrive.sweep(waypoints, speed, rig.dt)
    ctrl = impedance(rig, 0.0, 0.0, 0.0, ff)
    traj = testbed.run(rig, ctrl, len(probe.theta) * rig.dt, seed=seed, theta_init=-RANGE, probe=probe)
    # constant-velocity stretches, less a settling time after each reaches cruise
    cruise = probe.cruise[: len(traj)]
    start = np.flatnonzero(np.diff(cruise.astype(int)) == 1) + 1
    mask = cruise.copy()
    for s in start:
        mask[s: s + int(round(SETTLE / rig.dt))] = False
    return traj, mask, ctrl


def zero_impedance_metrics(traj, mask) -> dict:
    up, down = mask & (traj.theta_dot > 0), mask & (traj.theta_dot < 0)
    return dict(rms_interaction_torque=controllers.rms_over(traj.tau_ext, mask),
                rms_moving_up=controllers.rms_over(traj.tau_ext, up),
                rms_moving_down=controllers.rms_over(traj.tau_ext, down),
                max_abs_interaction_torque=float(np.max(np.abs(traj.tau_ext[mask]))),
                warnings=traj.meta["warnings"])
