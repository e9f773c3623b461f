"""The GP mean as a 1-D kernel expansion in theta, for the controllers (paper Sec. VI).

Along x = (theta, others fixed) the posterior mean of an SE-ARD GP is

    mean(theta) = offset + sum_i w_i exp(-(theta - c_i)^2 / (2 l^2))      [N m]

with centres c_i (rad), weights w_i (N m), one length scale l (rad) and an offset
(N m). ``PositionExpansion`` holds those four; its evaluation is the controllers'
``learning.potential.expansion_torque`` (numpy only), so the formula the
feedforward and the storage potential rest on exists once. The functions read a fitted
GP through the attributes of ``FittedGP`` (a protocol), so this module does not import the
GP class, and ``controllers`` may import it (numpy only).

1-DOF: on a single joint every function of theta is conservative, so the erf
potential of ``learning.potential`` exists; this does not carry over to several
joints.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .potential import expansion_torque

__all__ = ["FittedGP", "PositionExpansion", "position_expansion", "branch_average_expansion",
           "branch_speed"]


class FittedGP(Protocol):
    """What the expansions read of a fitted SE-ARD GP (``learning.gp.regressor.GaussianProcess``):
    training inputs (physical units), their scaling, the ARD length scales (scaled units),
    the signal scale, the dual weights and the output scaling."""

    n_features_in_: int
    X_train_: np.ndarray
    x_mean_: np.ndarray
    x_scale_: np.ndarray
    lengthscale_: np.ndarray
    sigma_y_: float
    alpha_: np.ndarray
    y_mean_: float
    y_scale_: float


@dataclass(frozen=True)
class PositionExpansion:
    """The GP mean along x = (theta, 0, 0[, 0]) as a 1-D kernel expansion.

    ``mean(theta) = offset + sum_i weights[i] exp(-(theta - centers[i])^2 /
    (2 lengthscale^2))`` exactly, with ``centers`` (rad, shape (n,)), ``weights``
    (N m, shape (n,)), ``lengthscale`` (rad) and ``offset`` (N m). Used for the
    erf storage potential of paper Sec. VI (1-DOF: any function of theta is
    conservative; this does not carry over to several joints).
    """

    centers: np.ndarray
    weights: np.ndarray
    lengthscale: float
    offset: float

    def __call__(self, theta: np.ndarray | float) -> np.ndarray:
        """Evaluate the expansion at ``theta`` (rad), returning N m."""
        return expansion_torque(theta, self.centers, self.weights, self.lengthscale, self.offset)


def position_expansion(gp: FittedGP, position_index: int = 0, at=None) -> PositionExpansion:
    """The mean of fitted ``gp`` at x = (theta, others) as a 1-D SE expansion in theta.

    ``at`` gives the other features' values in physical units (a full-length
    vector whose position entry is ignored); default all 0, i.e. x = (theta, 0,
    ..., 0).  Their kernel factors and the input/output scaling are folded into
    the weights: with z_0 = (at - x_mean)/x_scale, weights_i = y_scale sigma_y^2
    alpha_i prod_{j != p} exp(-(z_ij - z_0j)^2 / (2 l_j^2)), centers = training
    theta, lengthscale = l_p x_scale_p (rad), offset = y_mean (N m).
    """
    d = gp.n_features_in_
    p = int(position_index)
    at = np.zeros(d) if at is None else np.asarray(at, dtype=float)
    if at.shape != (d,):
        raise ValueError(f"'at' needs {d} feature values, got shape {at.shape}")
    Xs = (gp.X_train_ - gp.x_mean_) / gp.x_scale_
    z0 = (at - gp.x_mean_) / gp.x_scale_
    logf = np.zeros(Xs.shape[0])
    for j in (j for j in range(d) if j != p):
        logf -= 0.5 * ((Xs[:, j] - z0[j]) / gp.lengthscale_[j]) ** 2
    weights = gp.y_scale_ * gp.sigma_y_ ** 2 * gp.alpha_ * np.exp(logf)
    return PositionExpansion(
        centers=gp.X_train_[:, p].copy(),
        weights=weights,
        lengthscale=float(gp.lengthscale_[p] * gp.x_scale_[p]),
        offset=float(gp.y_mean_),
    )


def branch_average_expansion(gp: FittedGP, speed: float) -> PositionExpansion:
    """Mean of the two motion branches, 1/2 [f(theta, +v, 0[, +1]) + f(theta, -v, 0[, -1])].

    Features must be (theta, theta_dot, theta_ddot[, sgn(theta_dot)]); ``speed`` v
    in rad/s.  A function of theta alone (the feedforward ``gp`` of
    ``controllers``): the two expansions of ``position_expansion`` side by side
    with half weights.
    """
    if gp.n_features_in_ not in (3, 4):
        raise ValueError("branch_average_expansion needs features (theta, theta_dot, theta_ddot[, sgn])")
    tail = [1.0] if gp.n_features_in_ == 4 else []
    ep = position_expansion(gp, at=[0.0, speed, 0.0] + tail)
    em = position_expansion(gp, at=[0.0, -speed, 0.0] + [-t for t in tail])
    return PositionExpansion(centers=np.concatenate([ep.centers, em.centers]),
                             weights=0.5 * np.concatenate([ep.weights, em.weights]),
                             lengthscale=ep.lengthscale, offset=ep.offset)


def branch_speed(gp: FittedGP) -> float:
    """Median |theta_dot| of the training inputs (rad/s): where the data's branches lie."""
    return float(np.median(np.abs(gp.X_train_[:, 1])))
