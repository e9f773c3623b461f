"""Fixtures for the learning tests: a synthetic two-mode dataset that mimics the rig.

``make_two_mode_dataset`` imitates the identification protocol of docs/design.md section 3
at 20 Hz: theta a slow sinusoid over +-1.3 rad (``n_periods`` full periods, so each
region is passed 2 * n_periods times), analytic theta_dot and theta_ddot, and

    tau = J theta_ddot + m g r sin(theta) + f_c(theta) sgn(theta_dot)
          + 0.01 theta_dot + noise(0.005) - d(t)                        [N m]

theta_dot and theta_ddot as seen by the learner carry white noise
(``theta_dot_noise`` rad/s, ``theta_ddot_noise`` rad/s^2); with J = 7.8e-3 kg m^2, m g r = 0.73 * 9.81 * 0.10 N m,
f_c = 0.05 + 0.15 |m g r sin theta| N m and d(t) the external torque: episodes
0.3-1.5 s long with raised-cosine rise and fall (a quarter of the episode each),
amplitude 0.1-0.8 N m with random sign, covering 25-35 % of the time.
Ground-truth labels: 0 where |d| < UNPERTURBED_BELOW, 1 where |d| > PERTURBED_ABOVE,
-1 (ambiguous) in between.
"""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from learning import Dataset

#: the reference load (docs/design.md section 2): inertia kg m^2 and m g r = 0.73 kg x 9.81 x 0.10 m, N m
J = 7.8e-3
MGR = 0.73 * 9.81 * 0.10
UNPERTURBED_BELOW = 0.01  # N m
PERTURBED_ABOVE = 0.05  # N m
FS = 20.0


def _episodes(rng, T, coverage_range=(0.25, 0.35)):
    if coverage_range[1] <= 0:
        return []
    for _ in range(1000):
        eps = []
        t = rng.uniform(0.5, 2.0)
        while True:
            dur = rng.uniform(0.3, 1.5)
            if t + dur > T - 0.3:
                break
            eps.append((t, dur, rng.uniform(0.1, 0.8) * rng.choice([-1.0, 1.0])))
            t += dur + rng.uniform(0.8, 3.2)
        cov = sum(e[1] for e in eps) / T
        if coverage_range[0] <= cov <= coverage_range[1]:
            return eps
    raise RuntimeError("could not place perturbation episodes")


def disturbance(t, episodes):
    """External torque d(t) (N m) from a list of (onset s, duration s, amplitude N m)."""
    d = np.zeros_like(t)
    for t0, dur, amp in episodes:
        r = dur / 4.0
        s = t - t0
        w = np.zeros_like(t)
        rise = (s >= 0) & (s < r)
        w[rise] = 0.5 * (1 - np.cos(np.pi * s[rise] / r))
        w[(s >= r) & (s <= dur - r)] = 1.0
        fall = (s > dur - r) & (s <= dur)
        w[fall] = 0.5 * (1 - np.cos(np.pi * (dur - s[fall]) / r))
        d += amp * w
    return d


def make_two_mode_dataset(seed=0, n=360, n_periods=1.0, noise=0.005, amplitude=1.3,
                          theta_dot_noise=0.01, theta_ddot_noise=0.05,
                          coverage=(0.25, 0.35)):
    """Synthetic rig-like two-mode dataset (see module docstring)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    T = n / FS
    w = 2 * np.pi * n_periods / T
    phase = rng.uniform(0, 2 * np.pi)
    theta = amplitude * np.sin(w * t + phase)
    theta_dot = amplitude * w * np.cos(w * t + phase)
    theta_ddot = -amplitude * w * w * np.sin(w * t + phase)
    fc = 0.05 + 0.15 * np.abs(MGR * np.sin(theta))
    d = disturbance(t, _episodes(rng, T, coverage))
    tau = (J * theta_ddot + MGR * np.sin(theta) + fc * np.sign(theta_dot)
           + 0.01 * theta_dot + noise * rng.standard_normal(n) - d)
    label = np.full(n, -1)
    label[np.abs(d) < UNPERTURBED_BELOW] = 0
    label[np.abs(d) > PERTURBED_ABOVE] = 1
    # the learner sees filtered (noisy) derivatives, as a real rig would
    theta_dot_meas = theta_dot + theta_dot_noise * rng.standard_normal(n)
    theta_ddot_meas = theta_ddot + theta_ddot_noise * rng.standard_normal(n)
    return Dataset(t=t, theta=theta, theta_dot=theta_dot_meas, theta_ddot=theta_ddot_meas,
                   tau=tau, tau_ext=d, label=label,
                   meta={"source": "tests/learning/conftest.py", "seed": int(seed)})


@pytest.fixture(scope="session")
def two_mode_dataset():
    return make_two_mode_dataset(seed=0)


@pytest.fixture(scope="session")
def smooth_regression_data():
    """Small smooth 3-D regression problem for exact-GP checks."""
    rng = np.random.default_rng(42)
    X = rng.uniform(-1, 1, size=(40, 3)) * np.array([1.3, 0.5, 0.2])
    y = np.sin(2 * X[:, 0]) + 0.3 * X[:, 1] + 0.05 * rng.standard_normal(40)
    return X, y


@pytest.fixture(scope="session")
def make_dataset():
    """The generator itself, for tests needing fresh held-out datasets."""
    return make_two_mode_dataset


def _exact_marginals(ll: np.ndarray, pi: float):
    """Label marginals and log normaliser of a K-state sticky chain by enumerating every
    sequence (small n only): uniform start, stay with probability pi, else switch to one
    of the K - 1 others; ``ll`` (n, K) per-sample log-likelihoods."""
    n, K = ll.shape
    logA = np.full((K, K), np.log((1 - pi) / (K - 1)))
    np.fill_diagonal(logA, np.log(pi))
    seqs = np.array(list(itertools.product(range(K), repeat=n)))
    lj = -np.log(K) + ll[np.arange(n), seqs].sum(axis=1) + logA[seqs[:, :-1], seqs[:, 1:]].sum(axis=1)
    logZ = np.logaddexp.reduce(lj)
    p = np.exp(lj - logZ)
    marg = np.zeros((n, K))
    for k in range(K):
        marg[:, k] = ((seqs == k) * p[:, None]).sum(axis=0)
    return marg, logZ


@pytest.fixture
def exact_marginals():
    """The enumeration of every label sequence (``_exact_marginals``), for the samplers' tests."""
    return _exact_marginals
