"""A runtime passivity guard for feedforwards with a residual: an energy tank.

A feedforward splits into a position part p(theta), which has a potential and is
passive in the loop (paper Sec. VI), and a residual r(theta, theta_dot), the
friction compensation (or any user field's part without a potential), which
injects r theta_dot W (``controllers.feedforward``).  The guard passes p through
and lets the residual spend only energy a tank holds (Ferraguti, Secchi and
Fantuzzi 2013, "A tank-based approach to impedance control with variable
stiffness", ICRA; Dietrich and Ott 2019, IEEE T-RO, for the impedance-control form):

    tau_ff = p(theta) + alpha r(theta, theta_dot),     alpha in [0, 1],
    T_k = min(T_max, T_{k-1} + Delta C_k - g_{k-1} Delta s_k),    g = alpha r - damper,

with T_0 = ``initial`` (J, the stated budget), Delta s_k the step's distance
(encoder, mean of the end velocities) and alpha chosen so that ``horizon`` steps
of the predicted spend never exceed T.  The credit rests on what the load side
dissipated, measured at run time from the load's energy balance as a time-domain
passivity observer measures its port (Ryu and Hannaford 2002, IEEE T-RA 18(1)):

    (1)  P_k = P_{k-1} + (tau_des + tau_ext)_{k-1} Delta s_k - [H_k - H_{k-1}],
         H = 1/2 J v^2 + mgr (1 - cos theta),    v_k = (theta_k - theta_{k-1}) / dt,

tau_des the command applied over the step, tau_ext the contact-site sensor, J and
mgr the load's nominal values.  With tau_s the torque the loop delivered, P is the
load's dissipation less the torque loop's lag work (tau_s - tau_des) Delta s: the
spring sensor cancels, and a lag is a debt against later credit, not a withdrawal,
so T >= 0 at any gains (docs/passivity.md, "Horizon and tolerance").

(2)  Robust credit.  The contact sensor reads (1 + g) tau_ext + b with |g| <=
``gain_error`` and |b| <= ``bias`` N m, constant over a run.  Over any interval its
port work is then off by at most gw |Delta W| + gb |Delta theta| (W the measured
port work, gw = gain_error / (1 - gain_error), gb = bias / (1 - gain_error)), so
the least the load can have dissipated over (t1, t] is

    L(t1, t) = min over s1, s2 in {-1, +1} of A_s(t) - A_s(t1),
    A_s = P - s1 gw W - s2 gb (theta - theta_start),

and the cumulative credit C is the largest that keeps C(t) - C(t1) <= eta L(t1, t)
for every t1 < t: C(t) = max(C(t-1), min_s [eta A_s(t) + M_s]), with M_s the
running minimum of C - eta A_s (four numbers, O(1) per step).  With exact
sensors (gw = gb = 0) this is the running maximum of eta P.  A credit is given
once, so over any interval the tank gets at most eta x (the true dissipation less
lag) up to the last credit, and with S the load's energy plus the controller's
potentials,

    S + T rises over any interval by at most the port work less B_imp int theta_dot^2
    (the damping the law renders on the filtered velocity) and the lag debt not yet
    repaid, which the unguarded impedance law has too:

passive with storage S + T, the promised damping untouched, and a ring-down
decays, since at least (1 - eta) of the plant's own dissipation is never handed
back.  Nothing about the plant's friction is assumed.  What it rests on, stated:
the contact-site sensor within its bound, the command reaching the torque loop,
and the nominal J and mgr (an error in them is an error in a state function,
bounded, not a drift).  With eta = 0 the residual spends only the initial budget:
passive with any passive plant.

The guarded feedforward is itself a feedforward (``name`` NAME+tank, the wrapped
``potential``, no residual left unguarded) with ``observe_port(tau_s, tau_ext,
tau_des)``, which ``testbed.run`` calls before each control step.  ``history()``
returns the tank level and the scale alpha per call, for the verdict (S + T) and
the recording.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import GainError
from .feedforward import _finite
from .field import FieldFeedforward

__all__ = ["GUARD_NAMES", "GAIN_ERROR", "BIAS", "EnergyTank", "TankHistory"]

#: Guards the scenarios offer (``--guard``).
GUARD_NAMES = ("none", "tank")
#: The contact sensor's stated error bound: reading = (1 + g) tau_ext + b with |g| <=
#: GAIN_ERROR and |b| <= BIAS (N m), g and b constant over a run (a calibration error).
GAIN_ERROR, BIAS = 0.1, 0.02


@dataclass(frozen=True)
class TankHistory:
    """Per control step: tank level (J) after the step's update, scale alpha (1),
    and the guard's non-conservative torque alpha r - beta theta_dot (N m)."""

    tank: np.ndarray
    scale: np.ndarray
    residual: np.ndarray


class EnergyTank:
    """Energy-tank guard around a feedforward with a residual (module docstring).

    Parameters (units): ``feedforward`` with ``position_part`` and ``has_residual``
    (or a bare callable field, then all residual: ``controllers.field``);
    ``dt`` control period (s); ``load_inertia`` J (kg m^2) and ``mgr`` (N m), the
    load's nominal values; ``capacity`` T_max (J); ``initial`` T_0 (J, default the
    capacity); ``efficiency`` eta in [0, 1); ``reserve`` (J): below it alpha falls
    linearly to 0, so the residual fades rather than switching off.  ``plant``: an
    optional callable () -> (J kg m^2, m g r N m), the load's values now (a payload's
    estimate, ``scenarios.payload_switch``); when they change, the last step's storage
    is re-expressed with the new values, so that a payload change is booked as neither
    dissipation nor injection.  ``gain_error`` (1) and ``bias`` (N m): the contact
    sensor's stated error bound (eq. (2); 0 and 0 for an exact sensor).  ``horizon``
    (steps) follows the impedance gains (``bind_impedance``); ``debt`` (J) is what the
    credit waits to see repaid.
    """

    #: The torque loop's settling time (s): a command cut now still acts for about
    #: this long (docs/design.md, the SEA torque loop).
    LOOP_SETTLE = 0.008
    #: Where the guard's numbers were set (docs/passivity.md, "Tuned on"): the horizon
    #: rule's factor 2 on viscous-overcomp+tank at K_imp 0 / 3.5 / 8.5, B_imp 0.1 / 1.0,
    #: strike sequences of passivity seed 0, the wall and 6 ring-downs; the sensor bound
    #: is the issue's (not tuned); checked on other protocols (probe, 5 walls, gp-sgn).
    #: Design values the horizon assumes until ``bind_impedance`` tells the gains:
    #: the paper's K_imp (N m/rad).
    K_NOMINAL = 3.5

    def __init__(self, feedforward, *, dt: float, load_inertia: float, mgr: float,
                 capacity: float = 0.02, initial: float | None = None, efficiency: float = 0.9,
                 reserve: float = 0.005, max_damping: float = 0.1, plant=None,
                 gain_error: float = GAIN_ERROR, bias: float = BIAS) -> None:
        if callable(feedforward) and not hasattr(feedforward, "position_part"):
            # a user's field: all of it is residual, rationed by the tank (controllers.field)
            feedforward = FieldFeedforward(feedforward, name=getattr(feedforward, "name", "field"))
        if not (callable(feedforward) and hasattr(feedforward, "position_part")
                and hasattr(feedforward, "has_residual")):
            raise GainError("the tank guard wraps a callable field (theta, theta_dot) -> N m or a feedforward with "
                            "position_part() and has_residual (see controllers.feedforward, controllers.field)")
        if not feedforward.has_residual:
            raise GainError(f"feedforward {feedforward.name!r} is position-only: it has a potential and "
                            "nothing for a tank to guard; guard a feedforward with a residual "
                            "(gp-sgn, coulomb-overcomp, viscous-overcomp, a FieldFeedforward)")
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
        self.gain_error = _finite(gain_error, "gain_error (1)")
        self.bias = _finite(bias, "bias (N m)")
        if not (0.0 <= self.gain_error < 1.0 and self.bias >= 0.0):
            raise GainError(f"the contact sensor's error bound needs 0 <= gain_error < 1 and bias >= 0 N m, "
                            f"got gain_error={self.gain_error}, bias={self.bias}")
        # |measured - true| port work over any interval <= gw |measured work| + gb |distance| (eq. (2))
        self._gw = self.gain_error / (1.0 - self.gain_error)
        self._gb = self.bias / (1.0 - self.gain_error)
        self._robust = self._gw > 0.0 or self._gb > 0.0
        self._egw, self._egb = self.efficiency * self._gw, self.efficiency * self._gb  # eq. (2)'s eta gw, eta gb
        self.bind_impedance(self.K_NOMINAL, 0.0)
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
        self._obs = (0.0, 0.0, 0.0)            # (tau_s, tau_ext, tau_des) from observe_port
        self._theta_start = 0.0                # rad, the first sample's angle
        self._P = 0.0                          # J, measured dissipation less lag since the start
        self._W = 0.0                          # J, port work the contact sensor measured
        self._C = 0.0                          # J, credit offered to the tank so far
        self._P_max = 0.0                      # J, the running maximum of P
        self._M = (0.0, 0.0, 0.0, 0.0)         # J, running minima of C - eta A_sigma
        self._guard_torque = 0.0               # alpha r + passivity damping applied last step (N m)
        self._log_T: list[float] = []
        self._log_a: list[float] = []
        self._log_r: list[float] = []

    @classmethod
    def horizon_steps(cls, K_imp: float, dt: float, load_inertia: float, mgr: float) -> int:
        """Steps of spend the tank must hold (docs/passivity.md, "Horizon and tolerance"):
        N = ceil(2 t_s (1 + omega_n t_s) / dt), t_s = ``LOOP_SETTLE``, omega_n =
        sqrt((K_imp + mgr) / J) the load's mode under the law: a cut command acts for
        t_s, over which the residual's power grows by about omega_n t_s; twice that."""
        omega = math.sqrt(max(K_imp + mgr, 0.0) / load_inertia)
        t_s = cls.LOOP_SETTLE
        return max(1, math.ceil(2.0 * t_s * (1.0 + omega * t_s) / dt - 1e-9))

    def bind_impedance(self, K_imp: float, B_imp: float) -> None:
        """The impedance law's gains (N m/rad, N m s/rad), from ``ImpedanceController``:
        set the horizon for them.  The tank's floor needs no tolerance that grows with
        them: the loop's lag is a debt against credit (eq. (1)), never a withdrawal."""
        self.K_imp, self.B_imp = _finite(K_imp, "K_imp (N m/rad)"), _finite(B_imp, "B_imp (N m s/rad)")
        self.horizon = self.horizon_steps(self.K_imp, self.dt, self.load_inertia, self.mgr)

    @property
    def debt(self) -> float:
        """J by which P (eq. (1)) lies below its running maximum: the torque loop's lag work
        (the law's and the guard's own cut commands) and estimate errors not yet repaid
        by dissipation; the tank is credited nothing until they are."""
        return self._P_max - self._P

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
        J, mgr = self._load_values() if self._plant is not None else (self.load_inertia, self.mgr)
        if self._theta is None:
            v = theta_dot
            H = 0.5 * J * v * v + mgr * (1.0 - math.cos(theta))
            self._theta_start = theta
        else:
            # velocity at this sample from the encoder difference (a filtered estimate
            # lags an impact and would book its kinetic energy as dissipation); work over
            # the last step with its torques held and the mean of the end velocities
            v = (theta - self._theta) / dt
            H = 0.5 * J * v * v + mgr * (1.0 - math.cos(theta))
            ds = 0.5 * (self._v + v) * dt
            # what the load dissipated less what the torque loop's lag put in, from the
            # command and the contact sensor (module docstring, eq. (1)); the spring
            # sensor cancels, and a lag is carried as a debt like any estimate's error
            P = self._P = self._P + (tau_des + tau_ext) * ds - (H - self._H)
            if self._robust:
                W = self._W = self._W + tau_ext * ds
                if P > self._P_max:
                    self._P_max = P
                T += self._credit(P, W, theta)
            elif P > self._P_max:
                # exact sensor: the credit is eta x the running maximum of P (eq. (2))
                T += self.efficiency * (P - self._P_max)
                self._P_max = P
            # the guard's own spend: the residual it let through and the damper
            T -= self._guard_torque * ds
            if T > self.capacity:
                T = self.capacity
        self._theta, self._v, self._H = theta, v, H
        p, r = self._split(theta, theta_dot)
        # alpha: J this step's residual would inject; the encoder's step velocity v leads the
        # filtered theta_dot through an impact, so take whichever predicts more; and the
        # torque loop takes ``horizon`` steps to deliver a command, so budget that many
        spend = r * (theta_dot if r * theta_dot > r * v else v) * dt * self.horizon
        a = 1.0
        if spend > 0.0:
            if T < self.reserve:
                a = T / self.reserve if T > 0.0 else 0.0
            if a * spend > T:
                a = T / spend if T > 0.0 else 0.0
        g = a * r
        if T < 0.0:
            # Ryu-Hannaford passivity controller: a damper that drains the deficit
            # (a spend mispredicted within a step)
            w = theta_dot * theta_dot * dt
            beta = self.max_damping if self.max_damping * w <= -T else -T / w
            g -= beta * theta_dot
        self.tank = T
        self._guard_torque = g
        self._log_T.append(T)
        self._log_a.append(a)
        self._log_r.append(g)
        return p + g

    def _credit(self, P: float, W: float, theta: float) -> float:
        """J the tank may be credited this step: the robust running bound (eq. (2)),
        the largest credit C with C(t) - C(t1) <= eta x (the least the load can have
        dissipated over (t1, t] under the sensor-error bound) for every earlier t1;
        P, W (J) the running dissipation estimate and measured port work, theta (rad)."""
        a = self.efficiency * P
        b = self._egw * W
        c = self._egb * (theta - self._theta_start)
        # eta A_sigma = a -+ b -+ c; the cap is min over sigma of eta A_sigma + M_sigma
        apb, amb = a + b, a - b
        m0, m1, m2, m3 = self._M
        cap = amb - c + m0
        x = amb + c + m1
        if x < cap:
            cap = x
        x = apb - c + m2
        if x < cap:
            cap = x
        x = apb + c + m3
        if x < cap:
            cap = x
        C = self._C
        if cap > C:
            credit = cap - C
            C = self._C = cap
        else:
            credit = 0.0
        # the running minima of C(t1) - eta A_sigma(t1) over the four sign choices
        x = C - amb
        m0 = y if (y := x + c) < m0 else m0
        m1 = y if (y := x - c) < m1 else m1
        x = C - apb
        m2 = y if (y := x + c) < m2 else m2
        m3 = y if (y := x - c) < m3 else m3
        self._M = (m0, m1, m2, m3)
        return credit

    def history(self) -> TankHistory:
        """Tank level (J), scale and applied residual (N m) per call so far, read-only arrays."""
        arrays = [np.array(x, dtype=float) for x in (self._log_T, self._log_a, self._log_r)]
        for a in arrays:
            a.setflags(write=False)
        return TankHistory(*arrays)

    def __repr__(self) -> str:
        return (f"EnergyTank({self.feedforward!r}, capacity={self.capacity} J, initial={self.initial} J, "
                f"efficiency={self.efficiency})")
