"""The nominal model's explicit mean and the standstill rule (paper eq. (22) and its
departures, docs/design.md section 4): tau = h(x)' beta + GP, h the load's rigid-body and
friction basis, and the samples at standstill that carry no label information."""
from __future__ import annotations

import numpy as np
from ..rigid_body import rigid_body_basis

__all__ = ["MEANS", "STRIBECK_SPEED", "FEATURE_ORDER", "STANDSTILL_SPEED", "mean_basis", "explicit_mean",
           "standstill_mask"]

#: Explicit means of DisturbanceSEM's nominal GP (``mean``): none (paper eq. (22)) or the
#: rigid-body-and-friction basis ``mean_basis``.
MEANS = (None, "rigid-body")
#: rad/s: the Stribeck velocity of the explicit mean's friction terms (the rig's, docs/design.md 2).
STRIBECK_SPEED = 0.1
#: The inputs the explicit mean reads, by feature name.
FEATURE_ORDER = ("theta", "theta_dot", "theta_ddot")
#: rad/s: below this |theta_dot| a 20 Hz sample counts as standstill (the load stuck in
#: its friction band; the stuck samples of the simulated rig read |theta_dot| < 0.001,
#: moving ones near a reversal 0.03 and up; with the explicit mean 0.05 measured best,
#: ``learning.separation.EXPLICIT_MEAN_OPTIONS``; docs/sweeps.md "The hard regime").
STANDSTILL_SPEED = 0.017


def mean_basis(theta, theta_dot, theta_ddot) -> np.ndarray:
    """(n, 8) basis of the explicit mean ``mean="rigid-body"``: the load's rigid-body
    model ``learning.rigid_body.rigid_body_basis`` [1, sin theta, theta_dot, s, theta_ddot,
    |sin theta| s] (s the smoothed sign) and its Stribeck terms s e, |sin theta| s e,
    e = exp(-(theta_dot / STRIBECK_SPEED)^2): the dry-friction law of docs/design.md
    section 2, static level above the Coulomb level near zero speed. Inputs rad,
    rad/s, rad/s^2."""
    H = rigid_body_basis(theta, theta_dot, theta_ddot)
    e = np.exp(-(np.asarray(theta_dot, dtype=float) / STRIBECK_SPEED) ** 2)
    return np.column_stack([H, H[:, 3] * e, H[:, 5] * e])


def explicit_mean(H, y, train):
    """h(x_t)' beta (N m) with beta the least-squares fit of y on the basis H over
    ``train``: the explicit basis functions of R&W Sec. 2.7 with a vague prior on beta
    (its posterior mean; the O(p/n) variance term is left out). 0 for H None."""
    if H is None:
        return np.zeros(len(y))
    beta = np.linalg.lstsq(H[train], y[train], rcond=None)[0]
    return H @ beta


def standstill_mask(theta_dot: np.ndarray, speed: float | None) -> np.ndarray:
    """True where the load moves: |theta_dot| >= ``speed`` (rad/s); all True for None."""
    v = np.asarray(theta_dot, dtype=float)
    return np.ones(v.shape[0], bool) if speed is None else np.abs(v) >= float(speed)
