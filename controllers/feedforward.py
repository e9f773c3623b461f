"""Feedforward torque models added to the impedance command (paper Sec. VI).

A feedforward is any callable object ``ff(theta, theta_dot) -> tau_ff`` with a
``name`` attribute:

* ``theta`` load angle (rad, 0 hanging down, positive counter-clockwise),
* ``theta_dot`` load velocity (rad/s),
* ``tau_ff`` load-side torque (N m, positive in the +theta direction) that the
  controller adds to its command.

Every feedforward splits into a position part and a residual,

    tau_ff(theta, theta_dot) = p(theta) + r(theta, theta_dot),

``position_part(theta) -> p`` (N m) and ``has_residual`` (False when r is
identically 0).  ``potential`` is ``None`` or a callable
``potential(theta: ndarray) -> ndarray`` (J), the potential of the position part,

    U(theta) = -integral_0^theta p(s) ds,   so  p = -dU/dtheta,  U(0) = 0,

which enters the closed-loop storage function.  The residual (the velocity- or
sgn-dependent part: friction compensation) has no potential; the work it does is
what a passivity verdict must see and what ``controllers.guard`` rations.  On this
1-DOF joint any function of theta has a potential; for several joints that is not
true in general.

Feedforwards are called at the 1 kHz control rate from a Python loop, so the
scalar paths use ``math`` and preallocated buffers rather than fresh numpy arrays.
"""
from __future__ import annotations

import inspect
import math
from typing import Any, Callable, Optional, Protocol, runtime_checkable

import numpy as np

from .errors import (ExpansionMismatchError, FeatureMismatchError, GainError,
                     UnknownFeedforwardError)
from learning.errors import ModelStructureError
from learning.potential import erf_potential, expansion_torque, validate_expansion

__all__ = [
    "ANALYTIC_MASS_ERROR",
    "Feedforward",
    "NoFeedforward",
    "AnalyticGravity",
    "ViscousOvercompensation",
    "CoulombOvercompensation",
    "GPFeedforward",
    "FEEDFORWARD_NAMES",
    "make_feedforward",
    "evaluate_feedforward",
]

FEEDFORWARD_NAMES: tuple[str, ...] = ("none", "analytic", "gp", "gp-sgn",
                                      "viscous-overcomp", "coulomb-overcomp")


@runtime_checkable
class Feedforward(Protocol):
    """Interface: ``ff(theta [rad], theta_dot [rad/s]) -> tau_ff [N m]``.

    ``position_part(theta)`` is p(theta) (N m); ``has_residual`` says whether
    tau_ff - p can be non-zero; ``potential`` is ``None`` or a callable theta (rad,
    array) -> U (J) with p = -dU/dtheta and U(0) = 0.
    """

    name: str
    has_residual: bool
    potential: Optional[Callable[[np.ndarray], np.ndarray]]

    def __call__(self, theta: float, theta_dot: float) -> float: ...

    def position_part(self, theta: float) -> float: ...


def _finite(value: Any, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise GainError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise GainError(f"{what} must be finite, got {v!r}")
    return v


class NoFeedforward:
    """tau_ff = 0 (name ``"none"``); its potential is identically zero."""

    name = "none"
    has_residual = False

    def __call__(self, theta: float, theta_dot: float) -> float:
        return 0.0

    def position_part(self, theta: float) -> float:
        return 0.0

    def potential(self, theta: np.ndarray) -> np.ndarray:
        """U(theta) = 0 J."""
        return np.zeros_like(np.asarray(theta, dtype=float))

    def __repr__(self) -> str:
        return "NoFeedforward()"


#: The hand-made model's parameter error: 10 % on the mass (a realistic data-sheet error;
#: the analytic baseline of the rendering experiments and of the momentum-analytic detector).
ANALYTIC_MASS_ERROR = 0.10

class AnalyticGravity:
    """Nominal gravity model tau_ff = (1 + mass_error) mgr sin(theta) (name ``"analytic"``).

    Gravity acts on the load as -m g r sin(theta) (theta = 0 hanging down), so
    compensation is +m g r sin(theta). ``mgr`` (N m) is the design value m g r;
    ``mass_error`` (dimensionless, default +10 %) models a realistic parameter error.
    There is deliberately no friction model: this is the "physics model from the
    data sheet" baseline the paper compares the GP against.

    potential(theta) = -(1 + mass_error) mgr (1 - cos theta)  (J).
    """

    name = "analytic"
    has_residual = False

    def __init__(self, mgr: float, mass_error: float = ANALYTIC_MASS_ERROR) -> None:
        self.mgr = _finite(mgr, "AnalyticGravity mgr (N m)")
        if self.mgr < 0.0:
            raise GainError(
                f"AnalyticGravity mgr must be >= 0 N m (m g r of the load), got {self.mgr}")
        self.mass_error = _finite(mass_error, "AnalyticGravity mass_error")
        if self.mass_error <= -1.0:
            raise GainError(
                f"AnalyticGravity mass_error must be > -1 (a fraction of the mass), "
                f"got {self.mass_error}")
        self._gain = (1.0 + self.mass_error) * self.mgr

    def __call__(self, theta: float, theta_dot: float) -> float:
        return self._gain * math.sin(theta)

    def position_part(self, theta: float) -> float:
        return self._gain * math.sin(theta)

    def potential(self, theta: np.ndarray) -> np.ndarray:
        """U(theta) = -(1+e) mgr (1 - cos theta) J, so that -dU/dtheta = tau_ff."""
        theta = np.asarray(theta, dtype=float)
        return -self._gain * (1.0 - np.cos(theta))

    def __repr__(self) -> str:
        return f"AnalyticGravity(mgr={self.mgr!r}, mass_error={self.mass_error!r})"


class ViscousOvercompensation:
    """Deliberately active feedforward tau_ff = beta_hat theta_dot (name ``"viscous-overcomp"``).

    Paper Sec. VI: a viscous-friction "compensation" beta_hat theta_dot injects power
    beta_hat theta_dot^2 >= 0; once beta_hat exceeds the true viscous coefficient
    (0.01 N m s/rad here) plus the rendered damping, energy grows without bound. It
    exists so the passivity check can be shown to catch an active controller
    (use a clearly active 0.3-0.5 N m s/rad).  All of it is residual: p = 0, U = 0.
    """

    name = "viscous-overcomp"
    has_residual = True

    def __init__(self, beta_hat: float = 0.4) -> None:
        self.beta_hat = _finite(beta_hat, "ViscousOvercompensation beta_hat (N m s/rad)")
        if self.beta_hat < 0.0:
            raise GainError(
                f"beta_hat must be >= 0 N m s/rad (a negative value is plain damping; "
                f"use B_imp for that), got {self.beta_hat}")

    def __call__(self, theta: float, theta_dot: float) -> float:
        return self.beta_hat * theta_dot

    def position_part(self, theta: float) -> float:
        return 0.0

    def potential(self, theta: np.ndarray) -> np.ndarray:
        """U(theta) = 0 J (the position part is zero)."""
        return np.zeros_like(np.asarray(theta, dtype=float))

    def __repr__(self) -> str:
        return f"ViscousOvercompensation(beta_hat={self.beta_hat!r})"


class CoulombOvercompensation:
    """Gravity plus a Coulomb friction compensation c sgn(theta_dot) (name ``"coulomb-overcomp"``).

    tau_ff = mgr sin(theta) + c sgn(theta_dot), sgn taken as 0 inside |theta_dot| <
    ``sgn_deadband`` rad/s (as ``gp-sgn``: at rest the measured velocity is noise).
    The position part is the gravity term (U = -mgr (1 - cos theta)); the residual
    c sgn(theta_dot) injects c |theta_dot| W whenever the load moves.  With c above
    the load's true dry friction (0.05-0.16 N m on the simulated rig) this is the
    classic over-compensation that makes an interaction controller self-oscillate
    (Bona and Indri 2005, "Friction compensation in robotics: an overview", IEEE
    CDC-ECC); it exists so the passivity verdict can be shown to catch it.
    """

    name = "coulomb-overcomp"
    has_residual = True

    def __init__(self, mgr: float, c: float = 0.2, sgn_deadband: float = 0.02) -> None:
        self.mgr = _finite(mgr, "CoulombOvercompensation mgr (N m)")
        self.c = _finite(c, "CoulombOvercompensation c (N m)")
        self.sgn_deadband = _finite(sgn_deadband, "sgn_deadband (rad/s)")
        if self.c < 0.0 or self.mgr < 0.0 or self.sgn_deadband < 0.0:
            raise GainError(f"CoulombOvercompensation needs mgr, c and sgn_deadband >= 0, got "
                            f"mgr={self.mgr}, c={self.c}, sgn_deadband={self.sgn_deadband}")

    def __call__(self, theta: float, theta_dot: float) -> float:
        tau = self.mgr * math.sin(theta)
        if theta_dot > self.sgn_deadband:
            return tau + self.c
        if theta_dot < -self.sgn_deadband:
            return tau - self.c
        return tau

    def position_part(self, theta: float) -> float:
        return self.mgr * math.sin(theta)

    def potential(self, theta: np.ndarray) -> np.ndarray:
        """U(theta) = -mgr (1 - cos theta) J, the gravity term's potential."""
        return -self.mgr * (1.0 - np.cos(np.asarray(theta, dtype=float)))

    def __repr__(self) -> str:
        return f"CoulombOvercompensation(mgr={self.mgr!r}, c={self.c!r}, sgn_deadband={self.sgn_deadband!r})"


class GPFeedforward:
    """Feedforward from a learned GP mean (names ``"gp"`` and ``"gp-sgn"``).

    ``predict_one(x: ndarray) -> float`` is any fast single-point predictor of the
    load torque (N m) at a feature vector x. ``n_features`` is its input dimension.

    * ``use_sgn=False`` (``"gp"``, n_features 3): evaluate at x = (theta, 0, 0), i.e.
      velocity and acceleration set to zero. Paper Sec. VI: only a feedforward that
      depends on theta alone has a potential, which the passivity proof needs.
    * ``use_sgn=True`` (``"gp-sgn"``, n_features 4): x = (theta, 0, 0, sgn(theta_dot)),
      the Coulomb-friction feature of paper Sec. VII-B. sgn is taken as 0 inside
      |theta_dot| < ``sgn_deadband`` (rad/s): at rest the measured velocity is noise,
      and a raw sign would flip the friction compensation every sample (chatter,
      and a torque that does work against the sensor noise).  Its position part is
      the deadband value (the branch average below); the rest, the learned Coulomb
      band, is a residual with no potential and no passivity guarantee.

    ``expansion`` (optional, duck-typed: ``centers`` rad, ``weights`` N m,
    ``lengthscale`` rad, ``offset`` N m) describes the position-only mean as
    offset + sum_i w_i exp(-(theta - c_i)^2 / (2 l^2)); it provides ``potential``
    (erf form, ``learning.potential``) of the position part. With ``check_expansion`` the
    constructor verifies at a few angles in +-1.5 rad that the expansion reproduces
    ``predict_one`` to ``expansion_atol`` N m, so a storage function can never be
    built from a model other than the one being run.

    ``branch_speed`` v (rad/s, default 0: the paper's literal x = (theta, 0, 0)):
    evaluate the model on the branches the identification data actually cover,
    x = (theta, +-v, 0[, +-1]), instead of at theta_dot = 0, where quasi-static sweeps
    leave no data and an SE kernel reverts towards its mean (measured on the
    simulated rig: 0.07-0.26 N m RMS from gravity at theta_dot = 0, against
    0.01-0.09 N m for the branch average).  ``gp`` returns the average of the two
    branches, still a function of theta alone, so the potential argument holds (a
    kernel sum in theta at fixed other inputs); ``gp-sgn`` returns the branch of
    sgn(theta_dot), and the average inside the deadband.

    The feature vector is a preallocated buffer reused on every call (1 kHz loop);
    ``predict_one`` must not keep a reference to it.
    """

    def __init__(self, predict_one: Callable[[np.ndarray], float], n_features: int,
                 expansion: Any = None, use_sgn: bool = False,
                 sgn_deadband: float = 0.02, check_expansion: bool = True,
                 expansion_atol: float = 1e-6, branch_speed: float = 0.0) -> None:
        if not callable(predict_one):
            raise FeatureMismatchError(
                f"predict_one must be callable x -> tau (N m), got {type(predict_one).__name__}")
        if isinstance(n_features, bool) or int(n_features) != n_features:
            raise FeatureMismatchError(f"n_features must be an integer, got {n_features!r}")
        n_features = int(n_features)
        self.use_sgn = bool(use_sgn)
        self.branch_speed = _finite(branch_speed, "branch_speed (rad/s)")
        if self.branch_speed < 0.0:
            raise GainError(f"branch_speed must be >= 0 rad/s, got {self.branch_speed}")
        expected = 4 if self.use_sgn else 3
        # a position-only feedforward may come from either model: with a sgn feature
        # its two branches carry sgn = +-1
        if not self.use_sgn and n_features == 4 and self.branch_speed > 0.0:
            expected = 4
        if n_features != expected:
            other = "gp" if n_features == 3 else ("gp-sgn" if n_features == 4 else None)
            hint = (f"use feedforward {other!r} with this model" if other
                    else "load a model trained on (theta, theta_dot, theta_ddot[, sgn])")
            raise FeatureMismatchError(
                f"the model file does not match the feedforward: "
                f"{'gp-sgn' if self.use_sgn else 'gp'} needs a model with {expected} "
                f"input features but this one has {n_features}; {hint}")
        self.name = "gp-sgn" if self.use_sgn else "gp"
        self.has_residual = self.use_sgn
        self.n_features = n_features
        self.sgn_deadband = _finite(sgn_deadband, "sgn_deadband (rad/s)")
        if self.sgn_deadband < 0.0:
            raise GainError(f"sgn_deadband must be >= 0 rad/s, got {self.sgn_deadband}")
        self._predict_one = predict_one
        # Preallocated feature buffers: the acceleration slot stays 0 forever; the
        # velocity (and sgn) slots hold the branch each buffer evaluates.
        self._x = np.zeros(n_features, dtype=float)
        self._xp = np.zeros(n_features, dtype=float)
        self._xm = np.zeros(n_features, dtype=float)
        self._xp[1], self._xm[1] = self.branch_speed, -self.branch_speed
        if n_features == 4:
            self._xp[3], self._xm[3] = 1.0, -1.0
        self.expansion = expansion
        self._expansion_params = None
        self.potential: Optional[Callable[[np.ndarray], np.ndarray]] = None
        if expansion is not None:
            try:
                self._expansion_params = validate_expansion(expansion)
            except ModelStructureError as e:  # learning's error, re-raised as the controllers' own
                raise ExpansionMismatchError(str(e)) from None
            if check_expansion:
                self._check_expansion(float(expansion_atol))
            self.potential = self._potential

    def position_part(self, theta: float) -> float:
        """p(theta) (N m): the value at theta_dot = 0 (for gp-sgn: inside the deadband)."""
        return self(theta, 0.0)

    def _check_expansion(self, atol: float) -> None:
        thetas = np.linspace(-1.5, 1.5, 7)
        from_model = np.array([self.position_part(float(th)) for th in thetas])
        from_expansion = expansion_torque(thetas, *self._expansion_params)
        err = float(np.max(np.abs(from_model - from_expansion)))
        if not err <= atol:
            raise ExpansionMismatchError(
                f"the kernel expansion does not reproduce the position part p(theta) = ff(theta, 0): "
                f"max difference {err:.3g} N m over theta in [-1.5, 1.5] rad exceeds "
                f"{atol:.3g} N m; export the expansion from the same model (and the same "
                "length scale convention exp(-d^2/(2 l^2))), or pass check_expansion=False")

    def __call__(self, theta: float, theta_dot: float) -> float:
        if self.branch_speed > 0.0:
            xp, xm = self._xp, self._xm
            xp[0] = xm[0] = theta
            if self.use_sgn and theta_dot > self.sgn_deadband:
                return float(self._predict_one(xp))
            if self.use_sgn and theta_dot < -self.sgn_deadband:
                return float(self._predict_one(xm))
            return 0.5 * (float(self._predict_one(xp)) + float(self._predict_one(xm)))
        x = self._x
        x[0] = theta
        if self.use_sgn:
            if theta_dot > self.sgn_deadband:
                x[3] = 1.0
            elif theta_dot < -self.sgn_deadband:
                x[3] = -1.0
            else:
                x[3] = 0.0
        return float(self._predict_one(x))

    def _potential(self, theta: np.ndarray) -> np.ndarray:
        """U(theta) (J) of the position-only mean: erf antiderivative, U(0) = 0."""
        return erf_potential(theta, *self._expansion_params)

    def __repr__(self) -> str:
        return (f"GPFeedforward(n_features={self.n_features}, use_sgn={self.use_sgn}, "
                f"branch_speed={self.branch_speed}, expansion={'yes' if self.expansion is not None else 'no'})")


# name -> (class, arguments implied by the name)
_FACTORIES: dict[str, tuple[type, dict[str, Any]]] = {
    "none": (NoFeedforward, {}),
    "analytic": (AnalyticGravity, {}),
    "gp": (GPFeedforward, {"use_sgn": False}),
    "gp-sgn": (GPFeedforward, {"use_sgn": True}),
    "viscous-overcomp": (ViscousOvercompensation, {}),
    "coulomb-overcomp": (CoulombOvercompensation, {}),
}


def make_feedforward(name: str, **kwargs: Any) -> Feedforward:
    """Build the feedforward called ``name`` (one of ``FEEDFORWARD_NAMES``).

    kwargs go to the constructor: ``analytic`` needs ``mgr`` (N m) and takes
    ``mass_error``; ``gp``/``gp-sgn`` need ``predict_one`` and ``n_features`` and take
    ``expansion``, ``sgn_deadband``, ``check_expansion``, ``expansion_atol``;
    ``viscous-overcomp`` takes ``beta_hat`` (N m s/rad); ``coulomb-overcomp`` needs
    ``mgr`` (N m) and takes ``c`` (N m) and ``sgn_deadband``. ``use_sgn`` is implied by
    the name and may not be passed.
    """
    if name not in _FACTORIES:
        raise UnknownFeedforwardError(
            f"unknown feedforward {name!r}; valid names are {', '.join(FEEDFORWARD_NAMES)}")
    cls, implied = _FACTORIES[name]
    if "use_sgn" in kwargs:
        raise UnknownFeedforwardError(
            "do not pass use_sgn to make_feedforward: choose the name 'gp' or 'gp-sgn'")
    # Bind first so that a wrong argument name gets a clear message, while errors
    # raised inside the constructor (e.g. by predict_one) pass through untouched.
    try:
        inspect.signature(cls).bind(**implied, **kwargs)
    except TypeError as exc:
        raise UnknownFeedforwardError(
            f"bad arguments for feedforward {name!r}: {exc}; see make_feedforward's "
            "docstring for the arguments each feedforward takes") from None
    return cls(**implied, **kwargs)


def evaluate_feedforward(ff: Feedforward, theta: np.ndarray,
                         theta_dot: np.ndarray | float = 0.0) -> np.ndarray:
    """Evaluate a scalar feedforward over arrays (rad, rad/s) -> tau_ff (N m), for analysis."""
    theta = np.asarray(theta, dtype=float)
    theta_dot = np.broadcast_to(np.asarray(theta_dot, dtype=float), theta.shape)
    out = np.empty(theta.shape, dtype=float)
    for idx in np.ndindex(theta.shape):
        out[idx] = ff(float(theta[idx]), float(theta_dot[idx]))
    return out
