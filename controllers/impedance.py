"""Load-side impedance controller and the PD position controller used for identification.

Both are callables ``ctrl(t [s], theta [rad], theta_dot [rad/s]) -> tau_des [N m]``:
the desired load-side (spring) torque handed to the SEA's inner torque loop, positive
in the +theta direction. They run at 1 kHz in a Python loop, so the scalar path uses
floats and ``math`` only.
"""
from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np
from scipy.integrate import cumulative_trapezoid

from .errors import GainError
from .feedforward import Feedforward, NoFeedforward, _finite

__all__ = ["ImpedanceController", "PDPositionController"]


def _gain(value: float, what: str, *, positive: bool = False) -> float:
    v = _finite(value, what)
    if positive and v <= 0.0:
        raise GainError(f"{what} must be > 0, got {v}")
    if v < 0.0:
        raise GainError(
            f"{what} must be >= 0, got {v}: a negative gain renders an active "
            "(energy-producing) element; use a non-negative value")
    return v


class _Saturating:
    """The command's symmetric limit +-tau_max (N m), counted in ``n_saturated``."""

    tau_max: float
    n_saturated: int

    def _saturate(self, tau: float) -> float:
        if tau > self.tau_max:
            self.n_saturated += 1
            return self.tau_max
        if tau < -self.tau_max:
            self.n_saturated += 1
            return -self.tau_max
        return tau


class ImpedanceController(_Saturating):
    """tau_des = K_imp (theta_0 - theta) - B_imp theta_dot + tau_ff(theta, theta_dot).

    Paper Sec. VI: tau = tau_ff(theta) + tau_imp(theta, theta_dot). Units: K_imp
    N m/rad, B_imp N m s/rad, theta_0 rad, tau_max N m (symmetric saturation of the
    command), k_spring N m/rad (the series spring, used only to reject K_imp that a
    series-elastic actuator cannot render passively).

    The virtual spring stores ``potential(theta) = K_imp/2 (theta - theta_0)^2`` (J);
    ``total_potential`` adds the feedforward's potential when it has one. These are
    the controller parts of the storage function of Sec. VI and hold while the
    command is not saturated (``n_saturated`` counts saturated calls).
    """

    def __init__(self, K_imp: float, B_imp: float, theta_0: float = 0.0,
                 feedforward: Optional[Feedforward] = None, k_spring: float = 30.0,
                 tau_max: float = 5.0) -> None:
        self.K_imp = _gain(K_imp, "K_imp (N m/rad)")
        self.B_imp = _gain(B_imp, "B_imp (N m s/rad)")
        self.k_spring = _gain(k_spring, "k_spring (N m/rad)", positive=True)
        self.tau_max = _gain(tau_max, "tau_max (N m)", positive=True)
        try:
            self.theta_0 = float(theta_0)
        except (TypeError, ValueError):
            raise GainError(f"theta_0 must be an angle in rad, got {theta_0!r}") from None
        if not math.isfinite(self.theta_0):
            raise GainError(f"theta_0 must be finite, got {self.theta_0!r}")
        if self.K_imp >= self.k_spring:
            # Vallery et al. 2008 (IEEE Robot. Autom. Mag., "Compliant actuation of
            # rehabilitation robots"): under a passive torque loop a SEA renders a
            # pure stiffness passively only up to the stiffness of its spring.
            raise GainError(
                f"K_imp = {self.K_imp} N m/rad is not below the series spring stiffness "
                f"k_s = {self.k_spring} N m/rad: a series-elastic actuator cannot "
                "passively render a stiffness above its spring; lower K_imp")
        if feedforward is None:
            feedforward = NoFeedforward()
        if not callable(feedforward) or not hasattr(feedforward, "name"):
            raise GainError(
                "feedforward must be a callable ff(theta, theta_dot) -> N m with a "
                "`name` attribute (see controllers.feedforward)")
        self.feedforward = feedforward
        # a guard sizes its horizon for the law's gains (controllers.guard)
        bind = getattr(feedforward, "bind_impedance", None)
        if bind is not None:
            bind(self.K_imp, self.B_imp)
        # a guard that watches the port (controllers.guard) gets the loop's measurements
        observe = getattr(feedforward, "observe_port", None)
        if observe is not None:
            self.observe_port = observe
        self.n_saturated = 0
        self.last_tau_ff = 0.0

    @property
    def name(self) -> str:
        """Name of the feedforward in use (``FEEDFORWARD_NAMES``)."""
        return self.feedforward.name

    def __call__(self, t: float, theta: float, theta_dot: float) -> float:
        """Desired load-side torque (N m) at time t (s), angle theta (rad), rate theta_dot (rad/s)."""
        tau_ff = self.feedforward(theta, theta_dot)
        self.last_tau_ff = tau_ff
        return self._saturate(self.K_imp * (self.theta_0 - theta) - self.B_imp * theta_dot + tau_ff)

    def potential(self, theta: np.ndarray) -> np.ndarray:
        """Virtual-spring energy K_imp/2 (theta - theta_0)^2 (J); theta in rad, any shape."""
        d = np.asarray(theta, dtype=float) - self.theta_0
        return 0.5 * self.K_imp * d * d

    def total_potential(self, theta: np.ndarray) -> Optional[np.ndarray]:
        """Controller potential (J): virtual spring plus the potential of the
        feedforward's position part.

        ``None`` when the feedforward provides no potential (a GP feedforward built
        without its kernel expansion, a user's callable).  The feedforward's residual
        (``has_residual``) has no potential whatever: its work is not stored here.
        """
        ff_potential = getattr(self.feedforward, "potential", None)
        if ff_potential is None:
            return None
        return self.potential(theta) + np.asarray(ff_potential(theta), dtype=float)

    def saturation_correction(self, theta: np.ndarray, n: int = 4001) -> np.ndarray:
        """What saturation changes in the controller's potential (J), along ``theta`` (rad).

        The position part of the command, f(theta) = K_imp (theta_0 - theta) + p(theta)
        (p the feedforward's position part when it has a potential, else 0), is clipped
        to +-tau_max; the clipped law sat(f) is still conservative, with potential
        -integral_theta_0^theta sat(f).  Returned: -integral_theta_0^theta (sat(f) - f),
        to add to ``total_potential`` (or ``potential``); 0 wherever |f| stays below
        tau_max between theta_0 and theta.  The rest of the command, d = -B_imp
        theta_dot + residual, adds sat(f + d) - sat(f), whose work is not stored: for the
        damper it has d's sign, so it dissipates, and what a residual makes shows.
        Trapezoid rule on ``n`` points over the run's range (error ~1e-7 J).
        """
        theta = np.asarray(theta, dtype=float)
        lo, hi = min(float(theta.min()), self.theta_0), max(float(theta.max()), self.theta_0)
        grid = np.linspace(lo, hi, n) if hi > lo else np.array([lo, lo + 1e-9])
        has_potential = getattr(self.feedforward, "potential", None) is not None
        p = np.array([self.feedforward.position_part(float(x)) for x in grid]) if has_potential else 0.0
        f = self.K_imp * (self.theta_0 - grid) + p
        excess = np.clip(f, -self.tau_max, self.tau_max) - f
        if not excess.any():
            return np.zeros_like(theta)
        c = -cumulative_trapezoid(excess, grid, initial=0.0)
        return np.interp(theta, grid, c) - np.interp(self.theta_0, grid, c)

    def __repr__(self) -> str:
        return (f"ImpedanceController(K_imp={self.K_imp}, B_imp={self.B_imp}, "
                f"theta_0={self.theta_0}, feedforward={self.feedforward!r}, "
                f"k_spring={self.k_spring}, tau_max={self.tau_max})")


class PDPositionController(_Saturating):
    """High-gain PD on the load angle for identification (paper Sec. VII).

    tau_des = Kp (theta_ref(t) - theta) + Kd (theta_dot_ref(t) - theta_dot), saturated
    at +-tau_max. Kp N m/rad, Kd N m s/rad, theta_ref: t (s) -> rad, theta_dot_ref:
    t (s) -> rad/s. When ``theta_dot_ref`` is None it is the central difference of
    theta_ref over 1e-4 s, so the D term damps the tracking error rather than the
    motion itself (which would lag a moving reference by Kd/Kp seconds).
    There is no feedforward: the identification data must show the raw load torque.
    """

    _DT_DIFF = 1e-4  # s; central-difference step for theta_dot_ref

    def __init__(self, Kp: float, Kd: float, theta_ref: Callable[[float], float],
                 theta_dot_ref: Optional[Callable[[float], float]] = None,
                 tau_max: float = 5.0) -> None:
        self.Kp = _gain(Kp, "Kp (N m/rad)", positive=True)
        self.Kd = _gain(Kd, "Kd (N m s/rad)")
        self.tau_max = _gain(tau_max, "tau_max (N m)", positive=True)
        if not callable(theta_ref):
            raise GainError("theta_ref must be a callable t (s) -> theta (rad)")
        if theta_dot_ref is not None and not callable(theta_dot_ref):
            raise GainError("theta_dot_ref must be None or a callable t (s) -> rad/s")
        self.theta_ref = theta_ref
        self.theta_dot_ref = theta_dot_ref
        self.n_saturated = 0

    def __call__(self, t: float, theta: float, theta_dot: float) -> float:
        """Desired load-side torque (N m) at time t (s), angle theta (rad), rate theta_dot (rad/s)."""
        ref = self.theta_ref(t)
        if self.theta_dot_ref is None:
            h = self._DT_DIFF
            ref_dot = (self.theta_ref(t + h) - self.theta_ref(t - h)) / (2.0 * h)
        else:
            ref_dot = self.theta_dot_ref(t)
        return self._saturate(self.Kp * (ref - theta) + self.Kd * (ref_dot - theta_dot))

    def __repr__(self) -> str:
        return f"PDPositionController(Kp={self.Kp}, Kd={self.Kd}, tau_max={self.tau_max})"
