"""Rendering at the tip of a planar chain, from a run's signals (docs/arm.md section 9).

* ``tip_forces``: the outside's force on the tip, f = J(theta)^-T tau_ext (N, (M, 2)),
  from the per-joint external torques tau_ext = J' f (the contact-site sensor's reading
  on the rig) and the chain's Jacobian (m/rad); a pose near a singularity is refused.
* ``rendered_tip_stiffness``: the 2 x 2 matrix K_r that the tip renders, from
  quasi-static samples f = K_r (x - x_0) + f_0,b by linear least squares (numpy lstsq,
  K_r and an offset per branch at once), with the eigenvalues and the principal
  orientation of its symmetric part.
* ``principal_axes``: eigenvalues (ascending, N/m) of a symmetric 2 x 2 matrix and the
  angle (degrees in (-90, 90]) of the stiffest direction from +x towards +z.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import SignalError
from .planar_chain import PlanarChain

__all__ = ["tip_forces", "principal_axes", "RenderedTipStiffness", "rendered_tip_stiffness", "angle_difference"]


def tip_forces(chain: PlanarChain, theta, tau_ext, *, min_det: float = 1e-4) -> np.ndarray:
    """f = J(theta)^-T tau_ext per sample: theta, tau_ext (M, 2) rad, N m -> (M, 2) N."""
    theta, tau_ext = np.atleast_2d(np.asarray(theta, float)), np.atleast_2d(np.asarray(tau_ext, float))
    if chain.n_joints != 2 or theta.shape != tau_ext.shape or theta.shape[1] != 2:
        raise SignalError(f"tip_forces takes a two-joint chain and (M, 2) angles and torques, got a "
                          f"{chain.n_joints}-joint chain and shapes {theta.shape}, {tau_ext.shape}")
    J = np.array([chain.jacobian(q) for q in theta])  # (M, 2, 2)
    det = np.linalg.det(J)
    if np.min(np.abs(det)) < min_det:
        raise SignalError(f"a pose within |det J| = {np.min(np.abs(det)):.1e} m^2 of a singularity (elbow "
                          f"straight): the tip force is not determined there; keep the elbow bent")
    return np.linalg.solve(np.transpose(J, (0, 2, 1)), tau_ext[:, :, None])[:, :, 0]


def principal_axes(K) -> tuple[np.ndarray, float]:
    """(eigenvalues ascending, angle in degrees of the largest one's direction, (-90, 90])
    of the symmetric part of a 2 x 2 matrix."""
    K = np.asarray(K, dtype=float)
    if K.shape != (2, 2):
        raise SignalError(f"principal_axes takes a 2 x 2 matrix, got shape {K.shape}")
    w, v = np.linalg.eigh(0.5 * (K + K.T))
    angle = math.degrees(math.atan2(v[1, 1], v[0, 1]))
    return w, float(angle - 180.0 if angle > 90.0 else angle + 180.0 if angle <= -90.0 else angle)


def angle_difference(a: float, b: float) -> float:
    """a - b for axis orientations in degrees (modulo 180), in (-90, 90]."""
    d = (a - b) % 180.0
    return d - 180.0 if d > 90.0 else d


@dataclass(frozen=True)
class RenderedTipStiffness:
    """K : fitted 2 x 2 (N/m, not symmetrised); offsets : f_0 per branch (N, (B, 2));
    eigenvalues : of K's symmetric part, ascending (N/m); angle : its stiffest direction
    (degrees); asymmetry : |K_12 - K_21| / 2 (N/m); rms_residual : of f - K (x - x_0) -
    f_0 (N); n_samples : samples fitted."""

    K: np.ndarray
    offsets: np.ndarray
    eigenvalues: np.ndarray
    angle: float
    asymmetry: float
    rms_residual: float
    n_samples: int


def rendered_tip_stiffness(x, f, x_0, use=None, branches=None) -> RenderedTipStiffness:
    """Fit f = K (x - x_0) + f_0,b over the samples ``use`` (default all): x (M, 2) m the
    tip, f (M, 2) N the outside's force on it, x_0 (2,) m the rest point; ``branches`` (M,)
    integer labels, one offset f_0,b per label (default: one for all).  With a label per
    line and direction of motion, each branch's dry friction goes into its own offset and
    K is shared: the 2-D form of the 1-DOF fit's loading and unloading branches
    (``rendered_stiffness``).  The samples must span both directions of the plane."""
    x, f = np.asarray(x, float), np.asarray(f, float)
    use = np.ones(len(x), bool) if use is None else np.asarray(use, bool)
    labels = np.zeros(len(x), int) if branches is None else np.asarray(branches)
    dx = x[use] - np.asarray(x_0, float)
    if len(dx) < 6 or np.linalg.matrix_rank(dx - dx.mean(axis=0), tol=1e-6) < 2:
        raise SignalError("too few samples, or displacements along one line only: probe the tip in at least "
                          "two directions about x_0")
    names = np.unique(labels[use])
    A = np.column_stack([dx] + [(labels[use] == b).astype(float) for b in names])  # f' = [dx', e_b'] [K'; f_0']
    coef, *_ = np.linalg.lstsq(A, f[use], rcond=None)
    K, offsets = coef[:2].T.copy(), coef[2:].copy()
    w, angle = principal_axes(K)
    residual = f[use] - A @ coef
    for a in (K, offsets, w):
        a.flags.writeable = False
    return RenderedTipStiffness(K, offsets, w, angle, 0.5 * abs(K[0, 1] - K[1, 0]),
                                float(np.sqrt(np.mean(np.sum(residual ** 2, axis=1)))), int(len(dx)))
