"""The planted run the chain-choice, threshold and posterior tests share: the reference load
(J 7.8e-3 kg m^2, m g r 0.72 N m, load-dependent Coulomb friction, 0.02 N m s/rad viscous)
swung at 1.2 rad through two periods of 8 s at 20 Hz, so that each state is visited twice per
direction, with 1 s pushes of 0.25 N m (a raised half-sine's square root) planted where asked."""
from __future__ import annotations

import numpy as np

__all__ = ["BUMP", "FS", "N", "NAMES", "PERIOD", "two_period_run"]

FS, N, PERIOD = 20.0, 320, 160  # Hz, samples (16 s), samples per period (8 s)
NAMES = ("theta", "theta_dot", "theta_ddot", "sgn(theta_dot)")
#: a push's 20 samples, N m
BUMP = 0.25 * np.sin(np.pi * np.arange(20) / 19) ** 0.5


def two_period_run(seed: int, pushes=()) -> tuple[np.ndarray, np.ndarray]:
    """(X, tau): features (theta rad, theta_dot rad/s and theta_ddot rad/s^2 with sensor noise,
    sgn) and the torque N m, with ``sign * BUMP`` added on each ``(indices, sign)`` of ``pushes``."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) / FS
    w = 2 * np.pi / (PERIOD / FS)
    th, thd, thdd = 1.2 * np.sin(w * t), 1.2 * w * np.cos(w * t), -1.2 * w * w * np.sin(w * t)
    tau = 7.8e-3 * thdd + 0.72 * np.sin(th) + (0.05 + 0.1 * np.abs(np.sin(th))) * np.tanh(thd / 0.05) \
        + 0.02 * thd + rng.normal(0, 0.005, N)
    for idx, sign in pushes:
        tau[idx] += sign * BUMP
    thd_m = thd + rng.normal(0, 0.01, N)
    return np.column_stack([th, thd_m, thdd + rng.normal(0, 0.05, N), np.sign(thd_m)]), tau
