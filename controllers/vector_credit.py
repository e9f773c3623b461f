"""The n-joint energy tank with a dissipation credit (issue 21, item 4; docs/arm.md section 14).

``VectorEnergyTank`` spends only its initial budget; the 1-DOF ``controllers.guard.
EnergyTank`` also credits what the load side dissipated, measured at run time from the
load's energy balance (Ryu and Hannaford 2002, the time-domain passivity observer; eq. (1)
of controllers.guard).  Its n-joint form, for an exact contact sensor:

    (1)  P_k = P_{k-1} + (tau_des + tau_ext)_{k-1} . Delta theta_k - [H_k - H_{k-1}],
         Delta theta_k = (theta_dot_{k-1} + theta_dot_k) dt / 2   (step_power's rule),

with tau_des the command applied over the step, tau_ext the contact-site sensor's (n,)
reading (both from ``observe_port``, which ``testbed.run`` calls through the impedance
law) and H the load's energy, ``energy(theta, theta_dot)`` J (kinetic 1/2 theta_dot' M
theta_dot plus gravity's potential: the storage the verdict books; on the arm
``testbed.ChainEnergy``).  With an ideal torque source P is the load's own dissipation
(friction, joint damping) since the start.  Each step the tank gets eta (P - P_max) when P
passes its running maximum P_max: a credit given once, at most eta of what was dissipated
(eta = ``efficiency`` < 1, so (1 - eta) of the plant's dissipation is never handed back).
The sensor-error bound of the 1-DOF credit (its eq. (2)) is not carried over.
"""
from __future__ import annotations

import numpy as np

from .errors import GainError
from .vector_tank import VectorEnergyTank

__all__ = ["VectorCreditTank"]


class VectorCreditTank(VectorEnergyTank):
    """``VectorEnergyTank`` (position, residual, dt, capacity, max_damping) whose level also
    gains eta x the load's measured dissipation, eq. (1).  ``energy(theta (n,), theta_dot
    (n,)) -> float`` J: the load's kinetic + gravity energy; ``efficiency`` eta in [0, 1)."""

    def __init__(self, position, residual, *, dt: float, energy, efficiency: float = 0.9, **kwargs):
        super().__init__(position, residual, dt=dt, **kwargs)
        if not callable(energy):
            raise GainError("energy must be a callable (theta, theta_dot) -> J, the load's kinetic + gravity energy")
        if not (np.isfinite(efficiency) and 0.0 <= efficiency < 1.0):
            raise GainError(f"efficiency must be in [0, 1): crediting all the dissipation leaves nothing to make a "
                            f"ring-down decay; got {efficiency}")
        self.energy, self.efficiency = energy, float(efficiency)
        self._obs = None  # (tau_ext, tau_des) for the coming step
        self._prev = None  # (theta_dot, H) of the last call
        self.P = self.P_max = 0.0
        self._log_P: list[float] = []

    def observe_port(self, tau_meas, tau_ext, tau_des) -> None:
        """The loop's measurements before a call (N m, (n,)): the contact sensor's tau_ext
        over the last step and the command tau_des applied over it (tau_meas unused)."""
        self._obs = (np.asarray(tau_ext, dtype=float), np.asarray(tau_des, dtype=float))

    def __call__(self, theta, theta_dot) -> np.ndarray:
        v = np.asarray(theta_dot, dtype=float)
        H = float(self.energy(np.asarray(theta, dtype=float), v))
        if self._prev is not None and self._obs is not None:
            v_prev, H_prev = self._prev
            tau_ext, tau_des = self._obs
            self.P += float((tau_des + tau_ext) @ (0.5 * (v_prev + v))) * self.dt - (H - H_prev)  # eq. (1)
            if self.P > self.P_max:
                self.tank = min(self.tank + self.efficiency * (self.P - self.P_max), self.capacity)
                self.P_max = self.P
        self._prev = (v, H)
        self._log_P.append(self.P)
        return super().__call__(theta, theta_dot)

    def dissipation(self) -> np.ndarray:
        """P (J) per call so far, eq. (1): the load's measured dissipation since the start."""
        out = np.array(self._log_P, dtype=float)
        out.setflags(write=False)
        return out
