"""An energy tank for an n-joint feedforward's residual (issue 21, item 4).

The n-joint form of ``controllers.guard.EnergyTank``'s rule, without its dissipation
credit: the feedforward's position part has a potential and is stored by the verdict;
its residual r(theta, theta_dot) (N m, (n,)) has none, so each step it draws on a tank
of at most ``capacity`` J (Franken et al. 2011, "Bilateral telemanipulation with time
delays: a two-layer approach combining passivity and transparency", IEEE T-RO 27(4)):
the residual's work over the last step, booked with ``step_power``'s rule (the torque
held, the velocity's mean, the velocity the tank is given), is taken out of the tank,
what it gives back is kept up to ``capacity``, and the next residual is scaled by a in
[0, 1] so that its predicted work, a r . theta_dot dt, does not exceed what is left.  A
tank that a misprediction has taken below 0 is drained by a damper (Ryu and Hannaford's
passivity controller, as in EnergyTank).  Storage for the verdict: the loop's storage
plus ``history().tank``.  It books the residual it asked for, not what a saturated
command delivered.

The scale respects the torque loop, which delivers a command only after it settles
(``EnergyTank.LOOP_SETTLE``, t_s 8 ms; docs/arm.md section 12):

* a fade with the level: a <= T / ``reserve`` on either sign of the predicted work.  A
  scale that is 0 while the residual would spend and 1 while it would pay back is a relay
  on the sign of r . theta_dot: with the tank empty and the load oscillating it switches
  the residual on and off at the control rate, faster than the loop can follow, and the
  loop's tracking error then does the work the tank refused.  Capped by the level, a
  changes only as T does (by at most |g . theta_dot| dt a step).
* a ``horizon`` of N steps of predicted work, N = ``EnergyTank.horizon_steps`` for the
  law's fastest mode: a cut command still acts for about t_s, so the tank budgets that
  long; the predicted power is the larger of r . theta_dot and r . (the encoder's step
  velocity), which leads a filtered theta_dot through an impact.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import GainError

__all__ = ["VectorEnergyTank", "VectorTankHistory"]


@dataclass(frozen=True)
class VectorTankHistory:
    """Per call: tank level before the call (J), the residual's scale a (-) and the applied
    residual torque g (N m, (calls, n))."""

    tank: np.ndarray
    scale: np.ndarray
    applied: np.ndarray


class VectorEnergyTank:
    """tau_ff = position(theta, theta_dot) + a r(theta, theta_dot) (N m, (n,)).

    position: a feedforward with ``potential(theta (M, n)) -> (M,)`` J; residual: a callable
    of (theta, theta_dot) -> (n,) N m with no potential; dt s the control period; capacity J
    the tank's initial budget and its ceiling (what the residual gives back beyond it is
    not kept, as in EnergyTank); max_damping N m s/rad the drain's ceiling; reserve J the
    level below which the scale fades to 0 (EnergyTank's); horizon the steps of predicted
    work the tank must hold (1: the step's own; ``EnergyTank.horizon_steps`` for the loop's
    settling, module docstring).
    """

    name = "tank"
    has_residual = True

    def __init__(self, position, residual, *, dt: float, capacity: float = 0.05, max_damping: float = 1.0,
                 reserve: float = 0.005, horizon: int = 1):
        if getattr(position, "potential", None) is None:
            raise GainError("the tank's position part needs a potential (J); pass the residual separately")
        for what, v in (("dt (s)", dt), ("capacity (J)", capacity), ("max_damping (N m s/rad)", max_damping),
                        ("reserve (J)", reserve)):
            if not (np.isfinite(v) and v > 0):
                raise GainError(f"{what} must be > 0, got {v}")
        if reserve > capacity:
            raise GainError(f"reserve must be <= capacity ({capacity} J), got {reserve}")
        if int(horizon) != horizon or horizon < 1:
            raise GainError(f"horizon must be a whole number of steps >= 1, got {horizon}")
        self.reserve, self.horizon = float(reserve), int(horizon)
        self._theta = None
        self.position, self.residual = position, residual
        self.dt, self.max_damping = float(dt), float(max_damping)
        self.capacity = self.tank = float(capacity)
        self._last = None
        self._log_T, self._log_a, self._log_g = [], [], []

    def __call__(self, theta, theta_dot) -> np.ndarray:
        v = np.asarray(theta_dot, dtype=float)
        if self._last is not None:
            g, v_prev = self._last
            self.tank = min(self.tank - float(g @ (0.5 * (v_prev + v))) * self.dt, self.capacity)  # step_power's rule
        T = self.tank
        q = np.asarray(theta, dtype=float)
        v_enc = v if self._theta is None else (q - self._theta) / self.dt
        self._theta = q
        r = np.asarray(self.residual(theta, theta_dot), dtype=float)
        spend = max(float(r @ v), float(r @ v_enc)) * self.dt * self.horizon
        a = min(1.0, max(T, 0.0) / self.reserve)  # the fade, on either sign: no relay (module docstring)
        if spend > 0.0 and a * spend > T:
            a = max(T, 0.0) / spend
        g = a * r
        if T < 0.0:
            w = float(v @ v) * self.dt
            g = g - (self.max_damping if self.max_damping * w <= -T else -T / w) * v
        self._last = (g, v)
        self._log_T.append(T)
        self._log_a.append(a)
        self._log_g.append(g)
        return np.asarray(self.position(theta, theta_dot), dtype=float) + g

    def potential(self, theta) -> np.ndarray:
        """The position part's potential, J, for poses theta (M, n) rad."""
        return self.position.potential(theta)

    def history(self) -> VectorTankHistory:
        """Tank level (J), scale and applied residual (N m) per call so far, read-only arrays."""
        arrays = [np.array(x, dtype=float) for x in (self._log_T, self._log_a, self._log_g)]
        for x in arrays:
            x.setflags(write=False)
        return VectorTankHistory(*arrays)
