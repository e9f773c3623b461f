"""Impedance control of an n-joint rig: in joint space and at the tip (issue 21, item 4).

Both are callables ``ctrl(t s, theta (n,) rad, theta_dot (n,) rad/s) -> tau_des (n,) N m``
(testbed's n-joint Controller), with a vector feedforward ``ff(theta, theta_dot) -> (n,)``
(for the learned potential: ``PotentialFeedforward``).  Each keeps the potential it
stores, so that the storage of the passivity check is that of the 1-DOF case:

* joint space: tau = K (theta_0 - theta) - B theta_dot + tau_ff, potential
  1/2 (theta - theta_0)' K (theta - theta_0);
* Cartesian (Hogan 1985, "Impedance control", part I): tau = J' (K (x_0 - x) - B x_dot)
  + tau_ff with x the tip of a ``PlanarChain`` and x_dot = J theta_dot, potential
  1/2 (x - x_0)' K (x - x_0): the spring part is minus its gradient in theta exactly.

K must be symmetric positive semi-definite (a symmetric K is what makes the spring
conservative) and B positive semi-definite in its symmetric part; the command is clipped
to +-tau_max per joint and the clips are counted in ``n_saturated``.
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from .errors import GainError
from .planar_chain import PlanarChain

__all__ = ["JointImpedance", "CartesianImpedance", "PotentialFeedforward"]


def _matrix(M, n: int, what: str, *, symmetric: bool) -> np.ndarray:
    M = np.asarray(M, dtype=float)
    if M.shape != (n, n) or not np.isfinite(M).all():
        raise GainError(f"{what} must be a finite {n} x {n} matrix, got shape {M.shape}")
    if symmetric and not np.allclose(M, M.T, rtol=0, atol=1e-12 * max(1.0, np.abs(M).max())):
        raise GainError(f"{what} must be symmetric (an asymmetric stiffness makes energy around a loop)")
    if np.linalg.eigvalsh(0.5 * (M + M.T)).min() < -1e-12 * max(1.0, np.abs(M).max()):
        raise GainError(f"{what} must be positive semi-definite: a negative direction renders an active element")
    return M


class PotentialFeedforward:
    """tau_ff(theta) = grad V(theta) (N m, (n,)) from a fitted potential model with
    ``gradient(q (M, n)) -> (M, n)`` and ``potential(q (M, n)) -> (M,)`` (a
    ``learning.GradientFieldGP``, duck-typed: the controllers do not import the GP)."""

    name = "gradient-field"
    has_residual = False

    def __init__(self, model):
        if not (callable(getattr(model, "gradient", None)) and callable(getattr(model, "potential", None))):
            raise GainError("the potential feedforward needs a model with gradient(q) and potential(q), "
                            "e.g. a fitted learning.GradientFieldGP")
        self.model = model

    def __call__(self, theta, theta_dot) -> np.ndarray:
        return self.model.gradient(np.asarray(theta, dtype=float)[None, :])[0]

    def potential(self, theta) -> np.ndarray:
        """U(theta) = -V(theta), J, for poses theta (M, n) rad: what the feedforward's field
        stores (tau_ff = -grad U), booked as the 1-DOF feedforwards book theirs
        (``AnalyticGravity``: -mgr (1 - cos theta)); on the rig it cancels the gravity
        potential V that the plant stores."""
        return -self.model.potential(np.atleast_2d(np.asarray(theta, dtype=float)))


class _VectorLaw:
    n: int
    tau_max: float

    def _init(self, feedforward, tau_max, n):
        self.n = n
        self.tau_max = float(tau_max)
        if not (np.isfinite(self.tau_max) and self.tau_max > 0):
            raise GainError(f"tau_max (N m) must be > 0, got {tau_max}")
        self.feedforward: Optional[Callable] = feedforward
        # a tank that watches the port (controllers.vector_credit) gets the loop's measurements
        observe = getattr(feedforward, "observe_port", None)
        if observe is not None:
            self.observe_port = observe
        self.n_saturated = 0

    def _finish(self, tau: np.ndarray, theta, theta_dot) -> np.ndarray:
        if self.feedforward is not None:
            tau = tau + np.asarray(self.feedforward(theta, theta_dot), dtype=float)
        clipped = np.clip(tau, -self.tau_max, self.tau_max)
        self.n_saturated += int(np.any(clipped != tau))
        return clipped

    def _state(self, theta, theta_dot):
        theta, theta_dot = np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float)
        if theta.shape != (self.n,) or theta_dot.shape != (self.n,):
            raise GainError(f"need theta and theta_dot of shape ({self.n},), got {theta.shape} and {theta_dot.shape}")
        return theta, theta_dot

    def total_potential(self, theta) -> Optional[np.ndarray]:
        """Spring plus the feedforward's potential (J) for poses theta (M, n); None when the
        feedforward has no potential."""
        if self.feedforward is None:
            return self.potential(theta)
        ff = getattr(self.feedforward, "potential", None)
        return None if ff is None else self.potential(theta) + np.asarray(ff(theta), dtype=float)


class JointImpedance(_VectorLaw):
    """tau = K (theta_0 - theta) - B theta_dot + tau_ff: K N m/rad and B N m s/rad (n x n),
    theta_0 rad (n,), tau_max N m per joint."""

    def __init__(self, K, B, theta_0, feedforward=None, tau_max: float = 5.0):
        theta_0 = np.asarray(theta_0, dtype=float)
        if theta_0.ndim != 1 or not np.isfinite(theta_0).all():
            raise GainError(f"theta_0 must be a finite vector of joint angles (rad), got {theta_0!r}")
        n = len(theta_0)
        self.K = _matrix(K, n, "K (N m/rad)", symmetric=True)
        self.B = _matrix(B, n, "B (N m s/rad)", symmetric=False)
        self.theta_0 = theta_0
        self._init(feedforward, tau_max, n)

    def __call__(self, t: float, theta, theta_dot) -> np.ndarray:
        theta, theta_dot = self._state(theta, theta_dot)
        return self._finish(self.K @ (self.theta_0 - theta) - self.B @ theta_dot, theta, theta_dot)

    def potential(self, theta) -> np.ndarray:
        """1/2 (theta - theta_0)' K (theta - theta_0), J, for poses theta (M, n) rad."""
        d = np.atleast_2d(np.asarray(theta, dtype=float)) - self.theta_0
        return 0.5 * np.einsum("mi,ij,mj->m", d, self.K, d)


class CartesianImpedance(_VectorLaw):
    """tau = J' (K (x_0 - x) - B J theta_dot) + tau_ff at the tip of ``chain``: K N/m and
    B N s/m (2 x 2), x_0 (x, z) m, tau_max N m per joint."""

    def __init__(self, chain: PlanarChain, K, B, x_0, feedforward=None, tau_max: float = 5.0):
        if not isinstance(chain, PlanarChain):
            raise GainError("chain must be a controllers.PlanarChain (the tip's kinematics)")
        x_0 = np.asarray(x_0, dtype=float)
        if x_0.shape != (2,) or not np.isfinite(x_0).all():
            raise GainError(f"x_0 must be a finite (x, z) point in m, got {x_0!r}")
        self.chain = chain
        self.K = _matrix(K, 2, "K (N/m)", symmetric=True)
        self.B = _matrix(B, 2, "B (N s/m)", symmetric=False)
        self.x_0 = x_0
        self._init(feedforward, tau_max, chain.n_joints)

    def __call__(self, t: float, theta, theta_dot) -> np.ndarray:
        theta, theta_dot = self._state(theta, theta_dot)
        J = self.chain.jacobian(theta)
        f = self.K @ (self.x_0 - self.chain.tip(theta)) - self.B @ (J @ theta_dot)
        return self._finish(J.T @ f, theta, theta_dot)

    def potential(self, theta) -> np.ndarray:
        """1/2 (x - x_0)' K (x - x_0), J, for poses theta (M, n) rad."""
        d = np.array([self.chain.tip(q) for q in np.atleast_2d(np.asarray(theta, dtype=float))]) - self.x_0
        return 0.5 * np.einsum("mi,ij,mj->m", d, self.K, d)
