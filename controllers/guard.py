"""A runtime passivity guard for feedforwards with a residual: an energy tank.

A feedforward splits into a position part p(theta), which has a potential and is
passive in the loop (paper Sec. VI), and a residual r(theta, theta_dot), the
friction compensation, which injects r theta_dot W and has no potential
(``controllers.feedforward``).  The guard passes p through and lets the residual
spend only energy a tank holds (Ferraguti, Secchi and Fantuzzi 2013, "A tank-based
approach to impedance control with variable stiffness", ICRA; Dietrich and Ott
2019, "Hierarchical impedance-based tracking control of kinematically redundant
robots", IEEE T-RO, for the impedance-control form):

    tau_ff = p(theta) + alpha r(theta, theta_dot),     alpha in [0, 1],
    T_k = min(T_max, T_{k-1} + eta D_k^+ - D_k^- - alpha_{k-1} r_{k-1} (theta_k - theta_{k-1})),

with T_0 = ``initial`` (J, the stated budget) and alpha chosen so that the step's
predicted spend alpha r theta_dot dt never exceeds T.  D_k is the energy the load
side dissipated over the last step, measured at run time from the load's energy
balance, as a time-domain passivity observer measures its port (Ryu and Hannaford
2002, IEEE T-RA 18(1)):

    D_k = (tau_s + tau_ext)_{k-1} (v_{k-1} + v_k) dt / 2 - [H_k - H_{k-1}],
    H = 1/2 J v^2 + mgr (1 - cos theta),    v_k = (theta_k - theta_{k-1}) / dt,

tau_s the measured spring torque, tau_ext the contact-site sensor over the step,
J and mgr the load's nominal inertia and gravity moment.  The tank is credited with only a
share ``efficiency`` = eta < 1 of a positive D (and debited all of a negative one),
so with S the load's energy plus the controller's potentials,

    d(S + T)/dt <= tau_ext theta_dot - B_imp theta_dot^2 - (1 - eta) (plant dissipation):

passive with storage S + T by construction, the promised damping B_imp untouched,
and a ring-down decays, since at least (1 - eta) of the plant's own dissipation is
never handed back.  Nothing about the plant's friction is assumed; what the tank
credits is what the sensors saw it dissipate.  What it rests on, stated: the
contact-site torque sensor (a port sensor, as in any time-domain passivity
scheme), the nominal J and mgr (an error in them is an error in a state function,
bounded, not a drift), and the torque loop delivering tau_des (its lag is what the
verdict's tolerance absorbs).  With eta = 0 the residual spends only the initial
budget: passive with any passive plant.

The guarded feedforward is itself a feedforward (``name`` NAME+tank, the wrapped
``potential``, no residual left unguarded) with ``observe_port(tau_s, tau_ext)``,
which ``testbed.run`` calls before each control step.  ``history()`` returns the
tank level and the scale alpha per call, for the verdict (S + T) and the recording.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import GainError
from .feedforward import _finite

__all__ = ["GUARD_NAMES", "EnergyTank", "TankHistory"]

#: Guards the scenarios offer (``--guard``).
GUARD_NAMES = ("none", "tank")


@dataclass(frozen=True)
class TankHistory:
    """Per control step: tank level (J) after the step's update, scale alpha (1),
    and the guard's non-conservative torque alpha r - beta theta_dot (N m)."""

    tank: np.ndarray
    scale: np.ndarray
    residual: np.ndarray


class EnergyTank:
    """Energy-tank guard around a feedforward with a residual (module docstring).

    Parameters (units): ``feedforward`` with ``position_part`` and ``has_residual``;
    ``dt`` control period (s); ``load_inertia`` J (kg m^2) and ``mgr`` (N m), the
    load's nominal values; ``capacity`` T_max (J); ``initial`` T_0 (J, default the
    capacity); ``efficiency`` eta in [0, 1); ``reserve`` (J): below it alpha falls
    linearly to 0, so the residual fades rather than switching off.  ``plant``: an
    optional callable () -> (J kg m^2, m g r N m), the load's values now (a payload's
    estimate, ``scenarios.payload_switch``); when they change, the last step's storage
    is re-expressed with the new values, so that a payload change is booked as neither
    dissipation nor injection.
    """

    #: Steps of residual spending the tank must hold before it lets a step's worth
    #: through: the SEA torque loop settles in about 8 ms, so a command cut now still
    #: acts for several steps (measured on viscous-overcomp+tank: with 1 step an impact
    #: overdrew the tank by 0.16 J, with 10 by 0.0075 J, with 20 by 0.0064 J).
    HORIZON = 20

    def __init__(self, feedforward, *, dt: float, load_inertia: float, mgr: float,
                 capacity: float = 0.02, initial: float | None = None, efficiency: float = 0.9,
                 reserve: float = 0.005, max_damping: float = 0.1, plant=None) -> None:
        if not (callable(feedforward) and hasattr(feedforward, "position_part")
                and hasattr(feedforward, "has_residual")):
            raise GainError("the tank guard wraps a feedforward with position_part() and has_residual "
                            "(see controllers.feedforward)")
        if not feedforward.has_residual:
            raise GainError(f"feedforward {feedforward.name!r} is position-only: it has a potential and "
                            "nothing for a tank to guard; guard a feedforward with a residual "
                            "(gp-sgn, coulomb-overcomp, viscous-overcomp)")
        self.feedforward = feedforward
        self._inner_observe = getattr(feedforward, "observe_port", None)
        split = getattr(feedforward, "split", None)
        self._split = split if split is not None else self._generic_split
        self.name = f"{feedforward.name}+tank"
        self.has_residual = False  # what is left of the residual is paid for from the tank
        self.potential = getattr(feedforward, "potential", None)
        self.dt = _finite(dt, "dt (s)")
        self.load_inertia = _finite(load_inertia, "load_inertia (kg m^2)")
        self.mgr = _finite(mgr, "mgr (N m)")
        self.capacity = _finite(capacity, "tank capacity (J)")
        self.initial = self.capacity if initial is None else _finite(initial, "initial tank level (J)")
        self.efficiency = _finite(efficiency, "tank efficiency")
        self.reserve = _finite(reserve, "tank reserve (J)")
        self.max_damping = _finite(max_damping, "max_damping (N m s/rad)")
        if self.max_damping < 0:
            raise GainError(f"max_damping must be >= 0 N m s/rad, got {self.max_damping}")
        if self.dt <= 0 or self.load_inertia <= 0 or self.mgr < 0:
            raise GainError("the tank needs dt > 0 s, load_inertia > 0 kg m^2 and mgr >= 0 N m")
        if not 0.0 <= self.initial <= self.capacity or self.capacity <= 0:
            raise GainError(f"the tank needs 0 <= initial <= capacity and capacity > 0 J, got "
                            f"initial={self.initial}, capacity={self.capacity}")
        if not 0.0 <= self.efficiency < 1.0:
            raise GainError(f"tank efficiency must be in [0, 1): crediting all the measured dissipation "
                            f"leaves nothing to make a ring-down decay; got {self.efficiency}")
        if not 0.0 < self.reserve <= self.capacity:
            raise GainError(f"tank reserve must be in (0, capacity], got {self.reserve}")
        if plant is not None and not callable(plant):
            raise GainError("plant must be a callable () -> (J kg m^2, m g r N m), or None for the fixed values")
        self._plant = plant
        self.reset()

    def reset(self) -> None:
        """Tank at the initial budget, no history."""
        self.tank = self.initial
        self._theta = None
        self._v = 0.0
        self._H = 0.0
        self._tau_s = 0.0                      # spring torque at the last call (N m)
        self._obs = (0.0, 0.0, 0.0)            # (tau_s, tau_ext, tau_des) from observe_port
        self._pending = 0.0                    # measured dissipation not yet credited (J; < 0: a debt)
        self._guard_torque = 0.0               # alpha r + passivity damping applied last step (N m)
        self._log_T: list[float] = []
        self._log_a: list[float] = []
        self._log_r: list[float] = []

    def observe_port(self, tau_spring: float, tau_ext: float, tau_des: float) -> None:
        """Measurements for the coming step (N m): spring torque now, the contact-site
        torque over the last step, and the command the last step applied.  Passed on to
        a wrapped feedforward that watches the port too (a ``SwitchingFeedforward``'s
        mode estimator)."""
        self._obs = (tau_spring, tau_ext, tau_des)
        if self._inner_observe is not None:
            self._inner_observe(tau_spring, tau_ext, tau_des)

    def position_part(self, theta: float) -> float:
        return self.feedforward.position_part(theta)

    def _generic_split(self, theta: float, theta_dot: float) -> tuple[float, float]:
        p = self.feedforward.position_part(theta)
        return p, self.feedforward(theta, theta_dot) - p

    def _load_values(self) -> tuple[float, float]:
        """(J, m g r) now: the fixed values, or the plant's, with the last storage
        re-expressed when they changed."""
        if self._plant is None:
            return self.load_inertia, self.mgr
        J, mgr = self._plant()
        if (J, mgr) != (self.load_inertia, self.mgr):
            self.load_inertia, self.mgr = J, mgr
            if self._theta is not None:
                self._H = 0.5 * J * self._v * self._v + mgr * (1.0 - math.cos(self._theta))
        return J, mgr

    def __call__(self, theta: float, theta_dot: float) -> float:
        tau_s, tau_ext, tau_des = self._obs
        T = self.tank
        dt = self.dt
        J, mgr = self._load_values()
        if self._theta is None:
            v = theta_dot
            H = 0.5 * J * v * v + mgr * (1.0 - math.cos(theta))
        else:
            # velocity at this sample from the encoder difference (a filtered estimate
            # lags an impact and would book its kinetic energy as dissipation); work over
            # the last step with its torques held and the mean of the end velocities
            v = (theta - self._theta) / dt
            H = 0.5 * J * v * v + mgr * (1.0 - math.cos(theta))
            ds = 0.5 * (self._v + v) * dt
            # energy the load side dissipated over the last step (work in, less stored);
            # errors of the estimate (nominal J and mgr, encoder steps) are a state
            # function and telescope: a negative estimate is carried as a debt
            pending = self._pending + (self._tau_s + tau_ext) * ds - (H - self._H)
            if pending > 0.0:
                T += self.efficiency * pending
                pending = 0.0
            self._pending = pending
            # the actuator's work beyond the conservative, damped part of the command:
            # the guarded residual, the passivity damping, and the torque loop's lag
            T -= (self._tau_s - tau_des + self._guard_torque) * ds
            if T > self.capacity:
                T = self.capacity
        self._theta, self._v, self._H, self._tau_s = theta, v, H, tau_s
        p, r = self._split(theta, theta_dot)
        # J this step's residual would inject; the encoder's step velocity v leads the
        # filtered theta_dot through an impact, so take whichever predicts more
        # filtered theta_dot through an impact, so take whichever predicts more; and the
        # torque loop takes HORIZON steps to deliver a command, so budget that many
        spend = r * (theta_dot if r * theta_dot > r * v else v) * dt * self.HORIZON
        a = 1.0
        if spend > 0.0:
            if T < self.reserve:
                a = T / self.reserve if T > 0.0 else 0.0
            if a * spend > T:
                a = T / spend if T > 0.0 else 0.0
        g = a * r
        if T < 0.0:
            # Ryu-Hannaford passivity controller: a damper that drains the deficit
            # (what the torque loop's lag put in while the tank was empty)
            w = theta_dot * theta_dot * dt
            beta = self.max_damping if self.max_damping * w <= -T else -T / w
            g -= beta * theta_dot
        self.tank = T
        self._guard_torque = g
        self._log_T.append(T)
        self._log_a.append(a)
        self._log_r.append(g)
        return p + g

    def history(self) -> TankHistory:
        """Tank level (J), scale and applied residual (N m) per call so far, read-only arrays."""
        arrays = [np.array(x, dtype=float) for x in (self._log_T, self._log_a, self._log_r)]
        for a in arrays:
            a.setflags(write=False)
        return TankHistory(*arrays)

    def __repr__(self) -> str:
        return (f"EnergyTank({self.feedforward!r}, capacity={self.capacity} J, initial={self.initial} J, "
                f"efficiency={self.efficiency})")
