"""Ground truth of the 20 Hz samples is the window mean of |tau_ext|, not |window mean|
(issue 22: abs(mean) survived, no test planted a push that changes sign in a window)."""
from __future__ import annotations

import numpy as np
import pytest

from testbed.identification import LabelThresholds, samples_from_signals

DT = 1e-3


def test_a_push_that_changes_sign_within_a_window_is_labelled_by_its_mean_magnitude():
    """tau_ext = 0.2 sin(2 pi t / 50 ms) in every 50 ms window of seconds 1-2: its window
    mean is 0 but its mean |tau_ext| is 2 x 0.2 / pi = 0.127 N m, above the 0.05 N m
    'perturbed' threshold; the other windows hold nothing."""
    t = DT * np.arange(3000)
    on = (t >= 1.0) & (t < 2.0)
    tau_ext = np.where(on, 0.2 * np.sin(2 * np.pi * (t - 1.0) / 0.05), 0.0)
    theta = 0.5 * np.sin(2 * np.pi * t / 3.0)
    s = samples_from_signals(t, theta, np.zeros_like(t), tau_ext, DT)
    pushed = (s.t >= 1.0) & (s.t < 2.0)
    assert pushed.sum() == 20
    np.testing.assert_allclose(s.tau_ext_abs[pushed], 2 * 0.2 / np.pi, rtol=2e-3)
    np.testing.assert_allclose(s.tau_ext[pushed], 0.0, atol=1e-12)  # the signed mean is the mean
    assert np.all(s.label[pushed] == 1), f"labels of the sign-changing push: {s.label[pushed]}"
    assert np.all(s.tau_ext_abs[~pushed] == 0.0) and np.all(s.label[~pushed] == 0)


def test_a_half_window_push_each_way_is_ambiguous_at_its_mean_magnitude():
    """+0.07 N m for half of each window and -0.07 N m for the other half: mean |tau_ext|
    0.07 (> 0.05: perturbed), signed mean 0; with thresholds (0.02, 0.1) it is ambiguous (-1)."""
    t = DT * np.arange(2000)
    tau_ext = np.where((np.arange(2000) % 50) < 25, 0.07, -0.07)
    theta = 0.5 * np.sin(2 * np.pi * t / 2.0)
    s = samples_from_signals(t, theta, np.zeros_like(t), tau_ext, DT)
    np.testing.assert_allclose(s.tau_ext_abs, 0.07, rtol=1e-12)
    assert np.all(s.label == 1)
    s2 = samples_from_signals(t, theta, np.zeros_like(t), tau_ext, DT, thresholds=LabelThresholds(0.02, 0.1))
    assert np.all(s2.label == -1) and s2.tau_ext_abs == pytest.approx(np.full(40, 0.07))
