"""Fixtures for the controllers tests: a random kernel expansion and its predictor,
and a MuJoCo-free 1-DOF load simulator for closed-loop passivity checks."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from scenarios.protocols.impedance import DESIGN_MGR

MGR = DESIGN_MGR           # N m, m g r of the reference load (docs/design.md section 2)
J_LOAD = 7.8e-3            # kg m^2
B_LOAD = 0.01              # N m s/rad, load viscous friction


@dataclass(frozen=True)
class Expansion:
    """Duck-typed kernel expansion: offset + sum w_i exp(-(theta-c_i)^2/(2 l^2))."""

    centers: np.ndarray
    weights: np.ndarray
    lengthscale: float
    offset: float


def expansion_predictor(exp: Expansion, n_features: int, seen: list | None = None):
    """A predict_one(x) evaluating the expansion at x[0] directly (scalar math).

    It asserts the velocity/acceleration slots are zero (the position-only contract)
    and, when given, appends x[3] to ``seen`` so sgn handling can be inspected.
    """
    c = [float(v) for v in exp.centers]
    w = [float(v) for v in exp.weights]
    inv2l2 = 1.0 / (2.0 * exp.lengthscale ** 2)

    def predict_one(x: np.ndarray) -> float:
        assert x.shape == (n_features,)
        assert x[1] == 0.0 and x[2] == 0.0
        if seen is not None:
            seen.append(float(x[3]))
        th = float(x[0])
        return exp.offset + sum(wi * math.exp(-(th - ci) ** 2 * inv2l2)
                                for ci, wi in zip(c, w))

    return predict_one


@pytest.fixture
def expansion() -> Expansion:
    rng = np.random.default_rng(7)
    n = 25
    return Expansion(centers=rng.uniform(-1.6, 1.6, n), weights=rng.normal(0.0, 0.4, n),
                     lengthscale=0.42, offset=0.12)


@dataclass(frozen=True)
class Run:
    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    tau_ext: np.ndarray


def push(t: float, amplitude: float = 0.5, t_on: float = 0.1, width: float = 0.2) -> float:
    """Smooth external push (N m): a raised-cosine pulse."""
    if t_on <= t <= t_on + width:
        return amplitude * 0.5 * (1.0 - math.cos(2.0 * math.pi * (t - t_on) / width))
    return 0.0


def simulate_load(controller, t_end: float = 3.0, dt: float = 2e-4,
                  theta_init: float = 0.0) -> Run:
    """RK4 of J theta'' = tau_des - mgr sin(theta) - b theta' + tau_ext.

    An ideal torque source (no spring or torque loop), controller evaluated inside
    every RK stage so the only discretisation error is the integrator's; the push
    tau_ext is held over each step (as the rig's environment is), so its work is what
    ``controllers.step_power`` integrates.
    """
    n = int(round(t_end / dt)) + 1
    t = np.arange(n) * dt
    th = np.empty(n)
    om = np.empty(n)
    te = np.array([push(ti) for ti in t])
    th[0], om[0] = theta_init, 0.0

    def acc(ti, x, v, held):
        return (controller(ti, x, v) - MGR * math.sin(x) - B_LOAD * v + held) / J_LOAD

    x, v = theta_init, 0.0
    for k in range(n - 1):
        ti, held = t[k], te[k]
        a1 = acc(ti, x, v, held)
        x2, v2 = x + 0.5 * dt * v, v + 0.5 * dt * a1
        a2 = acc(ti + 0.5 * dt, x2, v2, held)
        x3, v3 = x + 0.5 * dt * v2, v + 0.5 * dt * a2
        a3 = acc(ti + 0.5 * dt, x3, v3, held)
        x4, v4 = x + dt * v3, v + dt * a3
        a4 = acc(ti + dt, x4, v4, held)
        x += dt / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
        v += dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        th[k + 1], om[k + 1] = x, v
    return Run(t=t, theta=th, theta_dot=om, tau_ext=te)
