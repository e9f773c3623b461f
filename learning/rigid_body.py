"""The 1-DOF load's rigid-body model, linear in its parameters (docs/learning.md, K modes).

    tau = beta' phi(theta, theta_dot, theta_ddot),
    phi = [1, sin theta, theta_dot, s, theta_ddot, |sin theta| s],  s = tanh(theta_dot / V_SMOOTH)

(N m; rad, rad/s, rad/s^2): offset, gravity m g r, viscous friction, Coulomb friction
(smoothed sign), inertia and the load-dependent Coulomb level of docs/design.md section
2.  ``learning.sem.physical_modes`` fits one beta per payload mode; a ``RigidBodyModel``
evaluates one at the control rate (theta_ddot = 0, the quasi-static part), as the
mode estimator's per-mode model: models that share this structure err alike, so
their errors cancel in the estimator's likelihood ratios where per-mode GPs, each
wrong in its own places, made false switches (docs/modes.md).
"""
from __future__ import annotations

import math

import numpy as np

from .errors import FeatureMismatchError

__all__ = ["V_SMOOTH", "N_BASIS", "rigid_body_basis", "RigidBodyModel"]

#: rad/s: the velocity scale of the smoothed sign (half the rig's 0.1 rad/s Stribeck velocity).
V_SMOOTH = 0.05
N_BASIS = 6


def rigid_body_basis(theta, theta_dot, theta_ddot) -> np.ndarray:
    """phi (n, 6) of the module doc for arrays of theta (rad), theta_dot (rad/s), theta_ddot (rad/s^2)."""
    th, thd, thdd = (np.asarray(a, dtype=float) for a in (theta, theta_dot, theta_ddot))
    s = np.tanh(thd / V_SMOOTH)
    return np.column_stack([np.ones(th.shape[0]), np.sin(th), thd, s, thdd, np.abs(np.sin(th)) * s])


class RigidBodyModel:
    """m(theta, theta_dot) = beta' phi(theta, theta_dot, 0) (N m): one mode's quasi-static
    rigid-body torque; ``coef`` the 6 betas (N m per basis unit)."""

    def __init__(self, coef, name: str = "rigid-body") -> None:
        c = [float(x) for x in np.asarray(coef, dtype=float).ravel()]
        if len(c) != N_BASIS or not all(math.isfinite(x) for x in c):
            raise FeatureMismatchError(f"a rigid-body model needs {N_BASIS} finite coefficients, got {len(c)}")
        self.coef = tuple(c)
        self.name = name
        self.has_residual = True

    def __call__(self, theta: float, theta_dot: float) -> float:
        b0, b1, b2, b3, _, b5 = self.coef
        sn = math.sin(theta)
        s = math.tanh(theta_dot / V_SMOOTH)
        return b0 + b1 * sn + b2 * theta_dot + b3 * s + b5 * abs(sn) * s

    def position_part(self, theta: float) -> float:
        return self.coef[0] + self.coef[1] * math.sin(theta)

    def __repr__(self) -> str:
        return f"RigidBodyModel(coef={self.coef})"
