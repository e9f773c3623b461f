"""Storage potential of a position-only GP feedforward (docs/design.md section 4).

The feedforward torque of a GP evaluated at x = (theta, 0, 0) is, once the training
set is fixed, a kernel expansion in theta alone (paper Sec. VI, eq. (27)):

    tau_ff(theta) = offset + sum_i w_i exp(-(theta - c_i)^2 / (2 l^2))      [N m]

with centres c_i (rad), weights w_i (N m) and one length scale l (rad). Its potential
U(theta) = -integral_0^theta tau_ff, so that tau_ff = -dU/dtheta, uses

    integral exp(-(s - c)^2 / (2 l^2)) ds = l sqrt(pi/2) erf((s - c) / (sqrt(2) l)),

giving

    U(theta) = -[offset theta
                 + sum_i w_i l sqrt(pi/2) (erf((theta - c_i)/(sqrt2 l))
                                           - erf((0 - c_i)/(sqrt2 l)))],  U(0) = 0.

The paper's printed E(x) (Sec. VI) is *not* an antiderivative of the kernel: it puts
the squared distance inside erf, so each term is even about its centre and its
derivative vanishes at the centre, exactly where the kernel peaks. It is kept here
only as ``paper_potential_as_printed`` so a test can show that.

Boundedness: each erf term lies in (-1, 1), so the sum is bounded by
sum_i |w_i| l sqrt(2 pi) for every theta. The offset term is linear in theta and so
unbounded on the real line, but bounded on the joint's finite range
(|theta| <= theta_max): U >= -(|offset| theta_max + sum_i |w_i| l sqrt(2 pi)). That
is all the passivity argument needs (a storage function bounded below on the
reachable state set).

1-DOF assumption: on a single joint every function of theta is a conservative field,
so a potential always exists. For several joints a per-joint GP of theta is not in
general a gradient field (its Jacobian need not be symmetric), and this construction
does not carry over.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.special import erf

from .errors import ExpansionMismatchError

__all__ = [
    "erf_potential",
    "expansion_potential",
    "expansion_torque",
    "potential_lower_bound",
    "validate_expansion",
    "paper_potential_as_printed",
]

_SQRT2 = math.sqrt(2.0)
_SQRT_PI_OVER_2 = math.sqrt(math.pi / 2.0)


def validate_expansion(expansion: Any) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Read and check a duck-typed kernel expansion.

    ``expansion`` must have ``centers`` (rad, shape (n,)), ``weights`` (N m, (n,)),
    ``lengthscale`` (rad, > 0) and ``offset`` (N m). Returns
    ``(centers, weights, lengthscale, offset)`` as float arrays / floats.
    """
    missing = [a for a in ("centers", "weights", "lengthscale", "offset")
               if not hasattr(expansion, a)]
    if missing:
        raise ExpansionMismatchError(
            f"the kernel expansion lacks attribute(s) {missing}; pass an object with "
            "centers (rad), weights (N m), lengthscale (rad) and offset (N m)")
    centers = np.asarray(expansion.centers, dtype=float).ravel()
    weights = np.asarray(expansion.weights, dtype=float).ravel()
    lengthscale = float(expansion.lengthscale)
    offset = float(expansion.offset)
    if centers.shape != weights.shape:
        raise ExpansionMismatchError(
            f"the kernel expansion has {centers.size} centers but {weights.size} "
            "weights; they must have the same length")
    if not (np.all(np.isfinite(centers)) and np.all(np.isfinite(weights))
            and math.isfinite(offset)):
        raise ExpansionMismatchError(
            "the kernel expansion contains NaN or inf; refit or reload the model")
    if not (math.isfinite(lengthscale) and lengthscale > 0.0):
        raise ExpansionMismatchError(
            f"the kernel expansion's lengthscale must be a positive number of rad, "
            f"got {lengthscale!r}")
    return centers, weights, lengthscale, offset


def expansion_torque(theta: np.ndarray, centers: np.ndarray, weights: np.ndarray,
                     lengthscale: float, offset: float) -> np.ndarray:
    """Position-only mean tau_ff(theta) = offset + sum_i w_i exp(-(theta-c_i)^2/(2 l^2)).

    theta in rad (any shape); returns N m with the shape of theta. The one
    implementation of this formula: ``learning.PositionExpansion`` evaluates with it
    (numpy only, so ``controllers`` needs nothing from ``learning``).
    """
    theta = np.asarray(theta, dtype=float)
    d = (theta[..., None] - centers) / lengthscale
    return offset + np.exp(-0.5 * d * d) @ weights


def erf_potential(theta: np.ndarray, centers: np.ndarray, weights: np.ndarray,
                  lengthscale: float, offset: float) -> np.ndarray:
    """Potential U(theta) (J) of the expansion, with U(0) = 0 and dU/dtheta = -tau_ff.

    Uses the erf antiderivative of the unnormalised Gaussian (module docstring;
    docs/design.md section 4), not the paper's printed E(x). theta in rad, any shape.
    """
    theta = np.asarray(theta, dtype=float)
    scale = _SQRT2 * lengthscale
    # Subtract the value at theta = 0 so that U(0) = 0 (U = -integral_0^theta tau_ff).
    erf_at_zero = erf((0.0 - centers) / scale)
    terms = erf((theta[..., None] - centers) / scale) - erf_at_zero
    integral = offset * theta + (lengthscale * _SQRT_PI_OVER_2) * (terms @ weights)
    return -integral


def expansion_potential(theta: np.ndarray, expansion: Any) -> np.ndarray:
    """``erf_potential`` for a duck-typed expansion object (see ``validate_expansion``)."""
    return erf_potential(theta, *validate_expansion(expansion))


def potential_lower_bound(expansion: Any, theta_max: float) -> float:
    """A lower bound (J) of U(theta) over |theta| <= theta_max (rad).

    U >= -(|offset| theta_max + sum_i |w_i| l sqrt(2 pi)): each erf difference is at
    most 2 in magnitude, times l sqrt(pi/2). Finite for any finite range, which is
    the boundedness the passivity argument of paper Sec. VI needs.
    """
    centers, weights, lengthscale, offset = validate_expansion(expansion)
    if not (math.isfinite(theta_max) and theta_max >= 0.0):
        raise ExpansionMismatchError(
            f"theta_max must be a finite non-negative angle in rad, got {theta_max!r}")
    return -(abs(offset) * theta_max
             + float(np.sum(np.abs(weights))) * lengthscale * 2.0 * _SQRT_PI_OVER_2)


def paper_potential_as_printed(theta: np.ndarray, centers: np.ndarray,
                               weights: np.ndarray, lengthscale: float,
                               sigma_y: float) -> np.ndarray:
    """The paper's Sec. VI storage term E(theta) K y, exactly as printed (it is wrong).

    E_i(x) = sqrt(2 pi) sigma_y^-1 l^2 erf(-(x - x_i)^2 / (l^2 sqrt 2)); the paper
    claims dE/dx = K_t with K_t,i = sigma_y exp(-(x - x_i)^2 / l^2). It is not: E_i
    is even about x_i, so its derivative is odd and vanishes at x = x_i where the
    kernel peaks. Kept only so that tests can demonstrate this; ``weights`` plays the
    role of the paper's K_D^-1 y (generous reading; the paper prints K_D y).
    """
    theta = np.asarray(theta, dtype=float)
    d2 = (theta[..., None] - centers) ** 2
    e = math.sqrt(2.0 * math.pi) / sigma_y * lengthscale ** 2 * erf(
        -d2 / (lengthscale ** 2 * _SQRT2))
    return e @ weights
