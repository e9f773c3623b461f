"""The analytic gravity feedforward of a planar chain: the hand-made model of the arm.

With phi_j = theta_1 + .. + theta_j the absolute angle of link j from hanging and G_j the
link moments (N m; testbed.chain, read from the model by the scenario), gravity's torque
on joint k is -sum_{j>=k} G_j sin phi_j, so the holding torque

    tau_ff,k(theta) = s sum_{j>=k} G_j sin phi_j        [N m]

with s = ``mass_scale``: s = 1 the exact model, s = 1.1 or 0.9 every mass 10 % off (the
G_j are linear in the masses), the arm's form of the 1-DOF ``AnalyticGravity`` baseline.
Its potential U(theta) = -s sum_j G_j (1 - cos phi_j) (J), with tau_ff = -grad U.
"""
from __future__ import annotations

import numpy as np

from .errors import GainError

__all__ = ["ChainGravity"]


class ChainGravity:
    """tau_ff(theta, theta_dot) of the module docstring, (n,) N m; ``moments`` G_j N m."""

    name = "analytic"
    has_residual = False

    def __init__(self, moments, mass_scale: float = 1.0):
        G = np.asarray(moments, dtype=float)
        if G.ndim != 1 or len(G) < 1 or not np.isfinite(G).all():
            raise GainError(f"moments must be a finite vector of link moments G_j (N m), got {moments!r}")
        if not (np.isfinite(mass_scale) and mass_scale > 0):
            raise GainError(f"mass_scale must be > 0 (1.1: every mass 10 % heavy), got {mass_scale!r}")
        self.moments, self.mass_scale = G, float(mass_scale)
        self._G = self.mass_scale * G

    def __call__(self, theta, theta_dot=None) -> np.ndarray:
        phi = np.cumsum(np.asarray(theta, dtype=float))
        if phi.shape != self._G.shape:
            raise GainError(f"need {len(self._G)} joint angles (rad), got shape {phi.shape}")
        return np.cumsum((self._G * np.sin(phi))[::-1])[::-1]

    def potential(self, theta) -> np.ndarray:
        """U(theta) = -s sum_j G_j (1 - cos phi_j), J, for poses theta (M, n) rad."""
        phi = np.cumsum(np.atleast_2d(np.asarray(theta, dtype=float)), axis=1)
        return -np.sum(self._G * (1.0 - np.cos(phi)), axis=1)

    def __repr__(self) -> str:
        return f"ChainGravity(moments={self.moments.tolist()}, mass_scale={self.mass_scale})"
