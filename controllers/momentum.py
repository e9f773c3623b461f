"""Generalized-momentum disturbance observer for the 1-DOF load (an online detection baseline).

De Luca and Mattone, "Sensorless robot collision detection and hybrid force/motion
control", ICRA 2005 (and De Luca, Albu-Schaeffer, Haddadin and Hirzinger, IROS
2006).  With the load's dynamics M theta_ddot = tau_s - n(theta, theta_dot) + tau_ext
(tau_s the spring torque on the load, n gravity and friction, all N m; M in kg m^2)
and the momentum p = M theta_dot, the residual

    r(t) = K_O [ p(t) - p(0) - int_0^t (tau_s - n(theta, theta_dot) + r) ds ]

obeys dr/dt = K_O (tau_ext - r) when the model is exact: a first-order low-pass of
the external torque with bandwidth K_O (1/s), and no acceleration is needed.  Model
errors (a wrong mass, unmodelled friction) enter r one for one, which is why the
observer's model matters.  Runs at the control rate on the measured signals;
numpy only (the model is any vectorised callable).
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .errors import GainError, SignalError

__all__ = ["MomentumObserver"]


class MomentumObserver:
    """r = K_O (p - p0 - int (tau_s - n + r) dt), one step per control period.

    Parameters
    ----------
    inertia : float
        M, the load's inertia about the axis in the observer's model (kg m^2).
    model : callable (theta rad, theta_dot rad/s) -> n (N m)
        Gravity and friction in the model, vectorised over arrays.
    gain : float
        K_O (1/s), the observer's bandwidth (default 50: a 20 ms time constant).
    dt : float
        Control period (s).
    """

    def __init__(self, inertia: float, model: Callable, *, gain: float = 50.0, dt: float = 1e-3) -> None:
        for name, v in (("inertia (kg m^2)", inertia), ("gain (1/s)", gain), ("dt (s)", dt)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise GainError(f"MomentumObserver {name} must be a positive number, got {v!r}")
        if gain * dt >= 1.0:
            raise GainError(f"MomentumObserver gain x dt must be < 1 for a stable discrete update, "
                            f"got {gain} x {dt}")
        self.inertia, self.model, self.gain, self.dt = float(inertia), model, float(gain), float(dt)

    def run(self, theta, theta_dot, tau_s) -> np.ndarray:
        """Residual r (N m) at every step of the measured signals theta (rad),
        theta_dot (rad/s) and tau_s (N m), starting from r = 0."""
        th, thd, tau = (np.asarray(a, dtype=float) for a in (theta, theta_dot, tau_s))
        if not (th.ndim == 1 and th.shape == thd.shape == tau.shape):
            raise SignalError("theta, theta_dot and tau_s must be 1-D arrays of equal length")
        if not (np.all(np.isfinite(th)) and np.all(np.isfinite(thd)) and np.all(np.isfinite(tau))):
            raise SignalError("the observer's signals must be finite")
        n = np.asarray(self.model(th, thd), dtype=float)
        u = (tau - n).tolist()
        p = (self.inertia * thd).tolist()
        k, dt = self.gain, self.dt
        r = np.empty(len(u))
        integral, r_k, p0 = 0.0, 0.0, p[0] if p else 0.0
        for i in range(len(u)):
            r_k = k * (p[i] - p0 - integral)
            r[i] = r_k
            integral += dt * (u[i] + r_k)
        return r

    @staticmethod
    def window_mean_abs(r: np.ndarray, per: int) -> np.ndarray:
        """Mean |r| (N m) over consecutive windows of ``per`` steps (the 20 Hz samples'
        windows of ``testbed.downsample``)."""
        r = np.asarray(r, dtype=float)
        n = len(r) // int(per)
        return np.abs(r[: n * per]).reshape(n, per).mean(axis=1)
