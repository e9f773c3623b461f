"""Your own feedforward from Python: any field, a stateful or delayed one included.

The protocol every feedforward follows (``controllers.feedforward``) is a callable
``ff(theta [rad], theta_dot [rad/s]) -> tau_ff [N m]`` with ``name``,
``position_part(theta) -> p [N m]``, ``has_residual`` and ``potential`` (None or
theta -> U [J], p = -dU/dtheta, U(0) = 0).  ``FieldFeedforward`` puts a lab's own
field into that form:

* ``field(theta, theta_dot) -> N m`` is called exactly once per control step, in
  time order (by ``ImpedanceController`` or by ``EnergyTank``), so it may keep state:
  a delay line, a filter, a model fitted elsewhere;
* ``position_part`` (optional, theta -> N m) with its ``potential`` is what the field
  claims to be conservative.  It enters the storage function; everything else,
  field - p, is the residual, which has no potential: the passivity verdict sees its
  work as injection and ``EnergyTank`` rations it.  Without a position part the
  whole field is residual (p = 0, U = 0): the most a guard can be asked to pay for.

The claimed potential is checked: -dU/dtheta must equal p at 13 angles in +-1.5 rad
(central differences, ``potential_atol`` N m), so a storage function is never built
from a potential that is not the position part's.

``DelayedField`` is the example of a field with state: f(theta(t - delay)), a
restoring field delayed by a sensor or a bus.  A delay makes a conservative field
active (it pushes back a little later than it was pushed: energy out > in), which a
free ring-down from a low speed can miss; the residual is then the delay error
f(theta(t - delay)) - f(theta(t)) when f's undelayed form is declared as p.
"""
from __future__ import annotations

from collections import deque
from typing import Callable, Optional

import numpy as np

from .errors import GainError
from .feedforward import _finite

__all__ = ["FieldFeedforward", "DelayedField"]


class FieldFeedforward:
    """A user field as a feedforward with a declared position part (module docstring).

    ``field``: callable (theta rad, theta_dot rad/s) -> N m, called once per control
    step; ``name``: str; ``position_part``: None (p = 0) or callable theta (rad) -> N m;
    ``potential``: callable theta (rad, array) -> J with p = -dU/dtheta and U(0) = 0,
    required with ``position_part``.
    """

    has_residual = True

    def __init__(self, field: Callable[[float, float], float], *, name: str = "field",
                 position_part: Optional[Callable[[float], float]] = None,
                 potential: Optional[Callable[[np.ndarray], np.ndarray]] = None,
                 potential_atol: float = 1e-6) -> None:
        if not callable(field):
            raise GainError(f"field must be a callable (theta rad, theta_dot rad/s) -> N m, got {type(field).__name__}")
        if not isinstance(name, str) or not name:
            raise GainError(f"name must be a non-empty string, got {name!r}")
        if (position_part is None) != (potential is None):
            raise GainError("give position_part and its potential together (p = -dU/dtheta, U(0) = 0 J), "
                            "or neither: then the whole field is residual")
        if position_part is not None and not (callable(position_part) and callable(potential)):
            raise GainError("position_part must be a callable theta (rad) -> N m and potential theta -> J")
        self.field, self.name = field, name
        self._p = position_part
        self.potential = potential if potential is not None else _zero_potential
        if position_part is not None:
            _check_potential(position_part, potential, _finite(potential_atol, "potential_atol (N m)"))

    def __call__(self, theta: float, theta_dot: float) -> float:
        return float(self.field(theta, theta_dot))

    def position_part(self, theta: float) -> float:
        return 0.0 if self._p is None else float(self._p(theta))

    @property
    def books_storage(self) -> bool:
        """True when the field books the energy its own state holds (``storage_history``)."""
        return callable(getattr(self.field, "storage_history", None)) and getattr(self.field, "lipschitz", 1) is not None

    @property
    def negative_damping(self) -> float:
        """N m s/rad the field's booked storage costs the loop's damping (its ``negative_damping``; 0 if none)."""
        return float(getattr(self.field, "negative_damping", 0.0)) if self.books_storage else 0.0

    def storage_history(self) -> np.ndarray:
        """J per call: the energy the field's state holds (its ``storage_history``); GainError if it books none."""
        if self.books_storage:
            return self.field.storage_history()
        raise GainError(f"field {self.name!r} books no storage of its own; give it a storage_history() "
                        "(e.g. DelayedField(..., lipschitz=L))")

    def __repr__(self) -> str:
        return f"FieldFeedforward({self.field!r}, name={self.name!r}, position part {'declared' if self._p else 'none'})"


def _zero_potential(theta: np.ndarray) -> np.ndarray:
    """U = 0 J (no position part declared)."""
    return np.zeros_like(np.asarray(theta, dtype=float))


def _check_potential(p, U, atol: float) -> None:
    th = np.linspace(-1.5, 1.5, 13)
    h = 1e-5
    dU = (np.asarray(U(th + h), float) - np.asarray(U(th - h), float)) / (2 * h)
    err = float(np.max(np.abs(-dU - np.array([p(float(x)) for x in th]))))
    U0 = float(np.asarray(U(np.array([0.0])), float)[0])
    if not (err <= atol + 1e-6 and abs(U0) <= 1e-9):
        raise GainError(f"the potential does not belong to the position part: max |dU/dtheta + p| = {err:.3g} N m "
                        f"over +-1.5 rad, U(0) = {U0:.3g} J; give U with p = -dU/dtheta and U(0) = 0")


class DelayedField:
    """tau(t) = f(theta(t - delay)) (N m), a field of the angle seen ``delay`` s late.

    Call once per control step of ``dt`` s (a ``FieldFeedforward``'s field): the
    delay line holds round(delay / dt) samples and starts full of the first angle.

    ``lipschitz`` (N m/rad, optional): a bound L on |f'|.  With it the field books the
    energy its delay line holds (``held_energy``, a Lyapunov-Krasovskii functional):
    with the undelayed f declared as the position part, the residual
    r_n = f(theta_{n-N}) - f(theta_n) does work over the next step of at most

        r_n Delta_{n+1} <= L N Delta_{n+1}^2 - (W_{n+1} - W_n),
        W_n = L/2 sum_{m=1..N} m Delta_{n-N+m}^2,                          (LK)

    Delta the per-step angle differences in the line (|r_n| <= L |sum Delta|, then
    Young's inequality term by term), N = round(delay / dt).  So with W in the storage
    the delay costs at most a negative damping L delay (N m s/rad) on the load,
    which the loop and the plant must cover (the low-frequency limit of the delay's
    negative damping 2 L sin(omega delay) / omega).  ``storage_history()`` returns W
    (J) after each call, for the verdict's storage (``scenarios.passivity``).
    """

    def __init__(self, f: Callable[[float], float], delay: float, dt: float,
                 lipschitz: Optional[float] = None) -> None:
        if not callable(f):
            raise GainError("f must be a callable theta (rad) -> N m")
        self.f = f
        self.delay, self.dt = _finite(delay, "delay (s)"), _finite(dt, "dt (s)")
        if self.delay < 0 or self.dt <= 0:
            raise GainError(f"need delay >= 0 s and dt > 0 s, got delay={self.delay}, dt={self.dt}")
        self.lipschitz = None if lipschitz is None else _finite(lipschitz, "lipschitz (N m/rad)")
        if self.lipschitz is not None and self.lipschitz < 0:
            raise GainError(f"lipschitz is a bound on |df/dtheta| and must be >= 0 N m/rad, got {self.lipschitz}")
        self.steps = int(round(self.delay / self.dt))
        self._line: deque = deque(maxlen=self.steps + 1)
        self._sq: deque = deque(maxlen=max(self.steps, 1))  # Delta^2 of the line's steps, oldest first
        self._Q = 0.0  # sum of self._sq
        self._W = 0.0  # J, (LK) over the line
        self._log: list[float] = []

    def __call__(self, theta: float, theta_dot: float) -> float:
        line = self._line
        if not line:
            line.extend([theta] * (self.steps + 1))
            self._sq.extend([0.0] * self._sq.maxlen)
        elif self.lipschitz is not None and self.steps > 0:
            d2 = (theta - line[-1]) ** 2
            # (LK) shifted by one step: every weight drops by one, the new step enters at N
            self._W += 0.5 * self.lipschitz * (self.steps * d2 - self._Q)
            self._Q += d2 - self._sq[0]
            self._sq.append(d2)
        line.append(theta)
        if self.lipschitz is not None:
            self._log.append(max(self._W, 0.0))  # >= 0 up to rounding
        return float(self.f(line[0]))

    @property
    def negative_damping(self) -> float:
        """N m s/rad: L delay, what booking the line costs the loop's damping (0 without ``lipschitz``)."""
        return 0.0 if self.lipschitz is None else self.lipschitz * self.steps * self.dt

    @property
    def held_energy(self) -> float:
        """J: (LK), the energy the delay line holds now (0 without ``lipschitz``)."""
        return max(self._W, 0.0)

    def storage_history(self) -> np.ndarray:
        """(LK) after each call (J), read-only; empty without ``lipschitz``."""
        a = np.array(self._log, dtype=float)
        a.setflags(write=False)
        return a

    def __repr__(self) -> str:
        return f"DelayedField({self.f!r}, delay={self.delay} s, {self.steps} steps)"
