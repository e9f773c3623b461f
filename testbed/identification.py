"""The paper's identification protocol, from a 1 kHz trajectory to 20 Hz samples.

Section VII of the paper and docs/design.md section 3: high-gain PD position control
following a slow reference over the whole range of motion in both directions, a
person pushing now and then.  The learner sees only what a real rig measures:
theta_dot and theta_ddot come from filtering the quantised load encoder, tau from the
noisy spring-torque sensor.  Ground truth (never shown to the learner) is the mean
|tau_ext| of the contact-site force sensor over each 20 Hz sample window.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from scipy.signal import savgol_filter

if TYPE_CHECKING:  # annotations only: testbed.logs uses this module without MuJoCo
    from .loop import Trajectory

__all__ = ["ExplorationReference", "LabelThresholds", "IdentificationSamples", "downsample", "samples_from_signals"]


@dataclass(frozen=True)
class ExplorationReference:
    """theta_ref(t) = amplitude sin(2 pi t / period): quasi-static sweeps, rad.

    With ``period = duration / passes`` every region is crossed ``2 passes`` times,
    ``passes`` in each direction.
    """

    amplitude: float = 1.3
    period: float = 8.25

    def __post_init__(self):
        if not 0 < self.amplitude <= 1.5:
            raise ValueError(f"reference amplitude must be in (0, 1.5] rad (range of motion), got {self.amplitude}")
        if not self.period > 0:
            raise ValueError(f"reference period must be positive, got {self.period} s")

    def __call__(self, t: float) -> float:
        return self.amplitude * math.sin(2.0 * math.pi * t / self.period)

    def velocity(self, t: float) -> float:
        w = 2.0 * math.pi / self.period
        return self.amplitude * w * math.cos(w * t)


@dataclass(frozen=True)
class LabelThresholds:
    """Ground-truth labelling of a 20 Hz sample by its mean |tau_ext| (N m).

    Below ``unperturbed``: 0; above ``perturbed``: 1 ("significant external force");
    in between: -1, ambiguous, reported but left out of the confusion matrix.
    """

    unperturbed: float = 0.02
    perturbed: float = 0.05

    def __post_init__(self):
        if not 0 <= self.unperturbed <= self.perturbed:
            raise ValueError("label thresholds need 0 <= unperturbed <= perturbed (N m), "
                             f"got {self.unperturbed}, {self.perturbed}")

    def label(self, tau_ext_abs_mean: np.ndarray) -> np.ndarray:
        x = np.asarray(tau_ext_abs_mean)
        return np.where(x < self.unperturbed, 0, np.where(x > self.perturbed, 1, -1)).astype(float)


@dataclass(frozen=True)
class IdentificationSamples:
    """20 Hz samples: the arrays of the dataset contract (docs/design.md section 5), SI units.

    From an n-joint rig every per-joint array has shape (N, n) and ``label`` stays (N,):
    one label per sample, shared by the joints (the largest joint's mean |tau_ext|).
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    tau: np.ndarray
    tau_ext: np.ndarray | None  # signed mean over each sample window, N m (None: no force sensor)
    label: np.ndarray | None
    tau_ext_abs: np.ndarray | None  # mean |tau_ext| over each window (what labels follow), N m
    meta: dict = field(default_factory=dict)
    mode: np.ndarray | None = None  # payload mode, -1 where the filter spans a change; None: no payloads

    def arrays(self) -> dict[str, np.ndarray]:
        """The contract's arrays (``tau_ext`` and ``label`` only when there is a force sensor)."""
        names = ("t", "theta", "theta_dot", "theta_ddot", "tau", "tau_ext", "label", "mode")
        return {k: getattr(self, k) for k in names if getattr(self, k) is not None}


def downsample(traj: Trajectory, *, rate_hz: float = 20.0, filter_window: float = 0.101,
               thresholds: LabelThresholds = LabelThresholds(), payloads: bool = False) -> IdentificationSamples:
    """Filter the measured signals and sample them at ``rate_hz``.

    theta_dot and theta_ddot: Savitzky-Golay derivatives (cubic, ``filter_window`` s)
    of the quantised load encoder; tau: the same smoother on the torque sensor, so all
    channels see the same delay (none: the filter is centred, identification is
    offline).  Each sample sits at the centre of its window; ``tau_ext`` is the
    window's mean tau_ext and ``tau_ext_abs`` its mean |tau_ext| (N m), from which
    ``label`` follows with ``thresholds``.  With payload changes in the run
    (``traj.mode`` not constant, or ``payloads=True``), ``mode`` is each sample's
    payload mode, -1 where the filter's window spans a change (the sample mixes two
    modes' dynamics).
    """
    samples = samples_from_signals(traj.t, traj.theta_meas, traj.tau_meas, traj.tau_ext, traj.dt, rate_hz=rate_hz,
                                   filter_window=filter_window, thresholds=thresholds)
    if not (payloads or _switches(traj.mode)):
        return samples
    per = int(round(1.0 / (rate_hz * traj.dt)))
    idx = np.arange(len(samples.t)) * per + per // 2
    w = int(round(filter_window / traj.dt)) | 1
    return replace(samples, mode=_sample_modes(traj.mode, idx, w // 2))


def samples_from_signals(t: np.ndarray, theta_meas: np.ndarray, tau_meas: np.ndarray, tau_ext: np.ndarray | None,
                         dt: float, *, rate_hz: float = 20.0, filter_window: float = 0.101,
                         thresholds: LabelThresholds = LabelThresholds()) -> IdentificationSamples:
    """:func:`downsample` on plain arrays sampled every ``dt`` s (the rig's log, or a
    real rig's log resampled onto such a grid: ``testbed.logs``).  Without ``tau_ext``
    (no force sensor) the samples have no ``tau_ext`` and no ``label``.  Arrays of shape
    (N, n) (an n-joint rig) are filtered per column; each sample's label follows the
    largest of its joints' mean |tau_ext|."""
    per = int(round(1.0 / (rate_hz * dt)))
    if per < 1 or abs(per * dt * rate_hz - 1.0) > 1e-9:
        raise ValueError(f"rate {rate_hz} Hz is not an integer division of the {1 / dt:.0f} Hz control rate")
    n_win = len(t) // per
    if n_win < 2:
        raise ValueError(f"trajectory of {len(t) * dt:.2f} s gives fewer than 2 samples at {rate_hz} Hz")
    w = int(round(filter_window / dt)) | 1
    # along time (axis 0): a 1-D log as before, an (N, n) log per joint
    th = savgol_filter(theta_meas, w, 3, deriv=0, axis=0)
    thd = savgol_filter(theta_meas, w, 3, deriv=1, delta=dt, axis=0)
    thdd = savgol_filter(theta_meas, w, 3, deriv=2, delta=dt, axis=0)
    tau = savgol_filter(tau_meas, w, 3, deriv=0, axis=0)
    idx = np.arange(n_win) * per + per // 2
    meta = dict(rate_hz=rate_hz, filter="savgol cubic", filter_window_s=w * dt,
                label_thresholds_Nm=dict(unperturbed=thresholds.unperturbed, perturbed=thresholds.perturbed),
                tau_ext="signed mean of tau_ext over each sample window (N m); labels follow the mean |tau_ext|")
    ext = dict(tau_ext=None, label=None, tau_ext_abs=None)
    if tau_ext is not None:
        tau_ext = np.asarray(tau_ext)
        windows = tau_ext[: n_win * per].reshape(n_win, per, *tau_ext.shape[1:])
        ext_abs = np.abs(windows).mean(axis=1)
        shared = ext_abs if ext_abs.ndim == 1 else ext_abs.max(axis=1)  # one label for all joints
        ext = dict(tau_ext=windows.mean(axis=1), label=thresholds.label(shared), tau_ext_abs=ext_abs)
    else:
        meta.pop("label_thresholds_Nm")
        meta["tau_ext"] = "none: the log has no force sensor"
    return IdentificationSamples(t=np.asarray(t)[idx].copy(), theta=th[idx], theta_dot=thd[idx], theta_ddot=thdd[idx],
                                 tau=tau[idx], meta=meta, **ext)


def _switches(mode: np.ndarray | None) -> bool:
    return mode is not None and len(mode) > 0 and bool(np.any(mode != mode[0]))


def _sample_modes(mode: np.ndarray, idx: np.ndarray, half: int) -> np.ndarray:
    """The mode at each sample centre, -1 where it changes within +-``half`` steps."""
    changes = np.concatenate([[0], np.cumsum(np.diff(mode) != 0)])  # change count up to each step
    lo, hi = np.clip(idx - half, 0, len(mode) - 1), np.clip(idx + half, 0, len(mode) - 1)
    return np.where(changes[lo] == changes[hi], mode[idx], -1).astype(np.int64)
