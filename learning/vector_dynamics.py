"""Inverse dynamics of an n-joint rig: a learned potential plus per-joint residuals
(issue 21, items 3b and 3c).

tau(q, q_dot) = grad V(q) + r(q, q_dot): the position-only part is a
``GradientFieldGP`` (conservative by construction, its V the controller's storage), the
rest one GP per joint on (q, q_dot_a) (friction, and what is not a gradient).  The two
are fitted by backfitting (Hastie and Tibshirani 1990, "Generalized Additive Models",
section 4.4): V on tau - r, then r on tau - grad V, ``n_backfit`` times, starting from
r = 0.  The residual GPs see q too (friction that depends on the load), so the data
alone do not fix the split: the order (V first, on everything) and the priors do, and
a gradient in the data goes to V because V fits it first and r then sees only what V
left.  ``tests/learning/test_vector_dynamics.py`` measures the split on a planted plant.
"""
from __future__ import annotations

import numpy as np

from .gp.gradient_field import GradientFieldGP
from .gp.regressor import GaussianProcess

__all__ = ["VectorInverseDynamics"]


class VectorInverseDynamics:
    """GradientFieldGP for grad V plus one ``GaussianProcess`` per joint for the residual.

    n_backfit: rounds of backfitting; field and residual: keyword arguments of
    ``GradientFieldGP`` and of ``GaussianProcess``.
    """

    def __init__(self, *, n_backfit: int = 3, field: dict | None = None, residual: dict | None = None):
        if int(n_backfit) < 1:
            raise ValueError(f"n_backfit must be >= 1, got {n_backfit}")
        self.n_backfit = int(n_backfit)
        self.field = dict(field or {})
        self.residual = dict(residual or {})

    @staticmethod
    def _features(q: np.ndarray, q_dot: np.ndarray, a: int) -> np.ndarray:
        return np.column_stack([q, q_dot[:, a]])

    def fit(self, q, q_dot, tau) -> "VectorInverseDynamics":
        """Poses q rad, rates q_dot rad/s and joint torques tau N m, each (N, n); returns self."""
        q, q_dot, tau = (np.asarray(x, dtype=float) for x in (q, q_dot, tau))
        if q.ndim != 2 or q_dot.shape != q.shape or tau.shape != q.shape:
            raise ValueError(f"need q, q_dot and tau as (samples, joints) arrays of one shape, got "
                             f"{q.shape}, {q_dot.shape} and {tau.shape}")
        n = q.shape[1]
        r = np.zeros_like(tau)
        for _ in range(self.n_backfit):
            self.field_ = GradientFieldGP(**self.field).fit(q, tau - r)
            g = self.field_.gradient(q)
            self.residuals_ = [GaussianProcess(**self.residual).fit(self._features(q, q_dot, a), tau[:, a] - g[:, a])
                               for a in range(n)]
            r = self.residual_torque(q, q_dot)
        return self

    def _fitted(self):
        if not hasattr(self, "residuals_"):
            raise RuntimeError("VectorInverseDynamics is not fitted: call fit(q, q_dot, tau) first")
        return self.field_

    def position_part(self, q) -> np.ndarray:
        """grad V(q), N m, (M, n): the feedforward's conservative part."""
        return self._fitted().gradient(q)

    def potential(self, q) -> np.ndarray:
        """V(q), J, (M,), up to a constant."""
        return self._fitted().potential(q)

    def gradient(self, q) -> np.ndarray:
        """grad V(q) (the name ``controllers.PotentialFeedforward`` asks for)."""
        return self._fitted().gradient(q)

    def residual_torque(self, q, q_dot) -> np.ndarray:
        """r(q, q_dot), N m, (M, n): the per-joint GPs, no potential."""
        self._fitted()
        q, q_dot = np.atleast_2d(np.asarray(q, dtype=float)), np.atleast_2d(np.asarray(q_dot, dtype=float))
        return np.column_stack([m.predict(self._features(q, q_dot, a)) for a, m in enumerate(self.residuals_)])

    def predict(self, q, q_dot) -> np.ndarray:
        """tau(q, q_dot) = grad V(q) + r(q, q_dot), N m, (M, n)."""
        return self.position_part(np.atleast_2d(q)) + self.residual_torque(q, q_dot)
