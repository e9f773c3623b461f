"""Port power of an n-joint rig, for the passivity verdicts (issue 21, item 4).

The verdicts (``controllers.passivity``) take a port energy E(t) and a storage S(t); for
n joints the port is tau_ext . theta_dot in joint space or the tip's force . velocity, the
same power when the force enters as tau_ext = J' f (J' f . theta_dot = f . J theta_dot); a
moment at the tip is left out of the tip form (the planar chain's J is the position's).
Each joint's torque is held over its step, as in ``step_power``.
"""
from __future__ import annotations

import numpy as np

from .errors import SignalError
from .passivity import step_power

__all__ = ["joint_step_power", "tip_step_power"]


def _pair(a, b, what_a: str, what_b: str):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.ndim != 2 or a.shape != b.shape:
        raise SignalError(f"{what_a} and {what_b} must be (samples, joints) arrays of one shape, "
                          f"got {a.shape} and {b.shape}")
    return a, b


def joint_step_power(tau_ext, theta_dot) -> np.ndarray:
    """W per sample: sum over joints of ``step_power(tau_ext[:, a], theta_dot[:, a])``;
    tau_ext N m and theta_dot rad/s as (samples, joints)."""
    tau_ext, theta_dot = _pair(tau_ext, theta_dot, "tau_ext (N m)", "theta_dot (rad/s)")
    return sum(step_power(tau_ext[:, a], theta_dot[:, a]) for a in range(tau_ext.shape[1]))


def tip_step_power(force, velocity) -> np.ndarray:
    """W per sample: the tip's force (N, (samples, 2)) held over each step times its
    velocity (m/s, (samples, 2)), as ``step_power`` per axis."""
    force, velocity = _pair(force, velocity, "force (N)", "velocity (m/s)")
    return sum(step_power(force[:, c], velocity[:, c]) for c in range(force.shape[1]))
