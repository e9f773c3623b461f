"""Metrics of the rendering and passivity experiments, from logged arrays.

Plain numpy on the trajectories a scenario recorded; the results are immutable.
Sign convention: tau_ext is the torque the environment (probe, mallet) applies to
the load, so rendering a stiffness K about theta_0 ideally gives
tau_ext = K (theta - theta_0) at rest, and zero impedance gives tau_ext = 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .passivity import IntervalVerdict, PassivityVerdict, interval_check, step_energy, step_power, storage_check

__all__ = ["RenderedStiffness", "rms_over", "rendered_stiffness", "PortEnergy", "port_energy_check"]


def rms_over(x: np.ndarray, mask: np.ndarray) -> float:
    """RMS of x over the samples where mask is true (N m for torques)."""
    x, mask = np.asarray(x, float), np.asarray(mask, bool)
    if x.shape != mask.shape or not mask.any():
        raise ValueError("rms_over needs a same-shape mask with at least one true sample")
    return float(np.sqrt(np.mean(x[mask] ** 2)))


@dataclass(frozen=True)
class RenderedStiffness:
    """Stiffness rendered at the contact port (N m/rad) and its error.

    slope : mean of the two branch slopes; slope_up / slope_down : least-squares
    slopes of tau_ext vs theta while theta increases / decreases; offset_up /
    offset_down : their intercepts at theta_0 (N m; half their difference is the
    friction band); rms_line_error : RMS of tau_ext - K (theta - theta_0) over all
    samples used (N m); error : slope - K (N m/rad).
    """

    slope: float
    slope_up: float
    slope_down: float
    offset_up: float
    offset_down: float
    rms_line_error: float
    error: float
    K_ideal: float


def rendered_stiffness(theta: np.ndarray, tau_ext: np.ndarray, theta_dot: np.ndarray, *,
                       K_ideal: float, theta_0: float = 0.0, min_speed: float = 0.02,
                       use: np.ndarray | None = None) -> RenderedStiffness:
    """Fit the loading/unloading branches apart and average (docs/design.md section 3).

    One fit through all samples is biased by the stick segments at reversals, so
    samples slower than ``min_speed`` rad/s are left out and each direction of
    motion is fitted on its own.
    """
    theta, tau_ext, theta_dot = (np.asarray(a, float) for a in (theta, tau_ext, theta_dot))
    use = np.ones(theta.shape, bool) if use is None else np.asarray(use, bool)
    x = theta - theta_0
    fits = []
    for branch in (use & (theta_dot > min_speed), use & (theta_dot < -min_speed)):
        if branch.sum() < 10 or np.ptp(x[branch]) < 0.1:
            raise ValueError("too few moving samples on a branch to fit the rendered stiffness")
        slope, offset = np.polyfit(x[branch], tau_ext[branch], 1)
        fits.append((float(slope), float(offset)))
    (su, ou), (sd, od) = fits
    slope = 0.5 * (su + sd)
    line = rms_over(tau_ext - K_ideal * x, use)
    return RenderedStiffness(slope, su, sd, ou, od, line, slope - K_ideal, float(K_ideal))


@dataclass(frozen=True)
class PortEnergy:
    """Port power and energy of one run, with the storage-based passivity verdict.

    power : W, P = tau_ext theta_dot, power into the actuator at the load port
    (:func:`step_power`); energy : J, E(t) = integral of P (:func:`step_energy`); storage : J, S(t) (physical energy plus the
    controller's potentials); margin : J, E(t) - (S(t) - S(0)), what was dissipated;
    actuator_power : W, tau theta_dot, the paper's power into the load from the
    actuator (Fig. 10); verdict : :class:`PassivityVerdict` (from t = 0, and the
    textbook form); interval : the dissipation inequality over every interval;
    strict : the output-strict form with the damping the impedance law promises
    (:func:`controllers.interval_check`).
    """

    power: np.ndarray
    energy: np.ndarray
    storage: np.ndarray
    margin: np.ndarray
    actuator_power: np.ndarray
    actuator_energy: np.ndarray
    verdict: PassivityVerdict
    interval: IntervalVerdict
    strict: IntervalVerdict


def port_energy_check(t, tau_ext, theta_dot, physical_energy, controller_potential, tau_spring,
                      *, tol: float, storage_lower_bound: float | None = None, damping: float = 0.0,
                      extra_storage=None, damping_work=None, start_ok=None) -> PortEnergy:
    """Storage-based passivity checks of one run.

    The energy stored can only grow by what the port supplied: E(t2) - E(t1) >=
    S(t2) - S(t1) - tol over every interval (``interval``), and by ``damping``
    (N m s/rad, the damping the law promises) times integral theta_dot^2 less
    (``strict``); ``verdict`` keeps the t = 0 form and the textbook bound.
    ``controller_potential`` is the controller's potential U(theta) along the run
    (J), or None when it has none: then S is the physical energy alone, and energy
    the controller injects shows up as a negative margin.  ``extra_storage`` (J per
    sample) adds a controller state's energy, e.g. an energy tank's level.
    ``storage_lower_bound`` (J) is a bound of S over the state space for the
    textbook form E(t) >= -(S(0) - bound).  ``damping_work`` (J per N m s/rad) replaces
    integral theta_dot^2 in ``strict`` (:func:`controllers.lagged_damping_work`);
    ``start_ok`` limits where the intervals of both begin (:func:`controllers.settled`).
    """
    t = np.asarray(t, float)
    P = step_power(tau_ext, theta_dot)
    E = step_energy(t, P)
    S = np.asarray(physical_energy, float).copy()
    if controller_potential is not None:
        S = S + np.asarray(controller_potential, float)
    if extra_storage is not None:
        S = S + np.asarray(extra_storage, float)
    margin = E - (S - S[0])
    Pa = step_power(tau_spring, theta_dot)
    verdict = storage_check(t, E, S, tol, storage_lower_bound=storage_lower_bound)
    interval = interval_check(t, E, S, tol, start_ok=start_ok)
    strict = interval_check(t, E, S, tol, damping=damping, theta_dot=theta_dot, damping_work=damping_work,
                            start_ok=start_ok)
    return PortEnergy(P, E, S, margin, Pa, step_energy(t, Pa), verdict, interval, strict)
