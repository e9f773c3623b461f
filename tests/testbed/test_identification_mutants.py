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


# ------------------------------------------------ tool survivors (tools/mutants.py)
from types import SimpleNamespace  # noqa: E402

from testbed.identification import ExplorationReference, downsample  # noqa: E402


def test_exploration_reference_is_the_stated_sinusoid_and_its_derivative():
    """Kills slips in ``ExplorationReference`` (2 pi t / period, the amplitude, the velocity's
    factor w and cos): theta_ref(period / 4) = amplitude, theta_ref(0) = 0, and the velocity is
    the closed-form derivative amplitude w cos(w t), checked also by a central difference."""
    r = ExplorationReference(amplitude=1.2, period=8.0)
    assert r(2.0) == pytest.approx(1.2) and r(0.0) == pytest.approx(0.0, abs=1e-15)
    assert r(1.0) == pytest.approx(1.2 * np.sin(np.pi / 4))
    w = 2 * np.pi / 8.0
    for t in (0.0, 0.7, 3.1):
        assert r.velocity(t) == pytest.approx(1.2 * w * np.cos(w * t))
        assert r.velocity(t) == pytest.approx((r(t + 1e-6) - r(t - 1e-6)) / 2e-6, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("amplitude, period, ok", [(1.5, 1.0, True), (1e-3, 1.0, True), (1.5001, 1.0, False),
                                                   (0.0, 1.0, False), (-0.5, 1.0, False), (1.0, 0.0, False),
                                                   (1.0, -1.0, False)])
def test_exploration_reference_range_is_the_range_of_motion(amplitude, period, ok):
    """Kills the bounds of the amplitude check ((0, 1.5] rad, docstring) and period > 0."""
    if ok:
        ExplorationReference(amplitude=amplitude, period=period)
    else:
        with pytest.raises(ValueError):
            ExplorationReference(amplitude=amplitude, period=period)


def test_label_thresholds_are_strict_at_both_ends():
    """Kills ``<`` to ``<=`` and ``>`` to ``>=`` in ``LabelThresholds.label``: below
    ``unperturbed`` 0, above ``perturbed`` 1, and the thresholds themselves (in between) -1;
    and the check 0 <= unperturbed <= perturbed (equal thresholds and 0 allowed)."""
    th = LabelThresholds(unperturbed=0.02, perturbed=0.05)
    x = np.array([0.0, 0.0199, 0.02, 0.03, 0.05, 0.0501, 1.0])
    assert th.label(x).tolist() == [0, 0, -1, -1, -1, 1, 1]
    LabelThresholds(unperturbed=0.0, perturbed=0.0)
    LabelThresholds(unperturbed=0.03, perturbed=0.03)
    for u, p in ((-0.01, 0.05), (0.06, 0.05)):
        with pytest.raises(ValueError):
            LabelThresholds(unperturbed=u, perturbed=p)


def test_a_cubic_in_time_is_reproduced_with_its_derivatives_at_the_window_centres():
    """Kills slips in ``samples_from_signals``' filter and sampling (the savgol order, deriv and
    delta, the window, the sample index k per + per // 2): a cubic Savitzky-Golay filter
    reproduces a cubic exactly, so theta, theta_dot, theta_ddot and tau at each 20 Hz sample
    equal the closed-form values at the sample's time, the centre of its 50-step window."""
    t = DT * np.arange(1000)
    theta = 0.3 + 0.5 * t - 0.8 * t ** 2 + 0.6 * t ** 3
    tau = -0.2 + 0.1 * t + 0.4 * t ** 3
    s = samples_from_signals(t, theta, tau, None, DT)
    assert len(s.t) == 20
    np.testing.assert_allclose(s.t, DT * (50 * np.arange(20) + 25))
    ts = s.t
    np.testing.assert_allclose(s.theta, 0.3 + 0.5 * ts - 0.8 * ts ** 2 + 0.6 * ts ** 3, atol=1e-9)
    np.testing.assert_allclose(s.theta_dot, 0.5 - 1.6 * ts + 1.8 * ts ** 2, atol=1e-7)
    np.testing.assert_allclose(s.theta_ddot, -1.6 + 3.6 * ts, atol=1e-5)
    np.testing.assert_allclose(s.tau, -0.2 + 0.1 * ts + 0.4 * ts ** 3, atol=1e-9)
    assert s.meta["filter_window_s"] == pytest.approx(0.101)  # 101 steps: the odd window of 0.101 s
    assert s.tau_ext is None and s.label is None and s.tau_ext_abs is None
    assert "label_thresholds_Nm" not in s.meta


def test_rate_and_length_checks():
    """Kills the rate check (an integer number of control steps per sample) and the
    length check (at least 2 samples: 2 x 50 steps pass, 99 do not)."""
    t = DT * np.arange(100)
    assert len(samples_from_signals(t, np.zeros(100), np.zeros(100), None, DT, filter_window=0.011).t) == 2
    with pytest.raises(ValueError, match="fewer than 2"):
        samples_from_signals(t[:99], np.zeros(99), np.zeros(99), None, DT, filter_window=0.011)
    with pytest.raises(ValueError, match="integer division of the 1000 Hz control rate"):
        samples_from_signals(t, np.zeros(100), np.zeros(100), None, DT, rate_hz=30.0, filter_window=0.011)
    with pytest.raises(ValueError, match="integer division"):
        samples_from_signals(t, np.zeros(100), np.zeros(100), None, DT, rate_hz=2000.0, filter_window=0.011)


def test_sample_modes_flag_exactly_the_samples_whose_window_spans_a_change():
    """Kills slips in ``_sample_modes`` and ``downsample``'s payload branch (half window, the
    change count, the clip at the ends): against a loop over every sample centre; the
    101-step window spans a change iff the mode differs anywhere within +-50 steps."""
    n = 1000
    mode = np.zeros(n, dtype=np.int64)
    mode[230:] = 1
    mode[610:] = 2
    mode[975:] = 0
    t = DT * np.arange(n)
    traj = SimpleNamespace(t=t, theta_meas=0.1 * np.sin(t), tau_meas=np.zeros(n), tau_ext=np.zeros(n), dt=DT,
                           mode=mode)
    s = downsample(traj)
    idx = 50 * np.arange(20) + 25
    want = [int(mode[i]) if len(set(mode[max(i - 50, 0):min(i + 50, n - 1) + 1])) == 1 else -1 for i in idx]
    assert s.mode.tolist() == want
    assert -1 in want and 1 in want and 2 in want
    constant = SimpleNamespace(**{**vars(traj), "mode": np.zeros(n, dtype=np.int64)})
    assert downsample(constant).mode is None  # no change, no payloads asked: no mode channel
    assert downsample(constant, payloads=True).mode.tolist() == [0] * 20


def test_the_default_reference_is_the_documented_sweep():
    """Kills the defaults of ``ExplorationReference`` (docs/design.md section 3: theta_ref =
    1.3 sin(2 pi t / 8.25 s))."""
    r = ExplorationReference()
    assert r(8.25 / 4) == pytest.approx(1.3) and r(8.25 / 2) == pytest.approx(0.0, abs=1e-12)


def test_the_filter_window_is_the_odd_step_count_of_filter_window():
    """Kills ``| 1`` to ``| 0`` / ``| 2`` in both window computations: 0.1 s at 1 kHz is 100
    steps, made odd: 101 (0.101 s in the meta); and the payload modes' half window is then
    50 steps, so a change 51 steps after a sample centre does not flag it (with 103 it would)."""
    t = DT * np.arange(1000)
    s = samples_from_signals(t, np.zeros(1000), np.zeros(1000), None, DT, filter_window=0.1)
    assert s.meta["filter_window_s"] == pytest.approx(0.101)
    mode = np.zeros(1000, dtype=np.int64)
    mode[326:] = 1  # 51 steps after the centre 275
    traj = SimpleNamespace(t=t, theta_meas=np.zeros(1000), tau_meas=np.zeros(1000), tau_ext=np.zeros(1000), dt=DT,
                           mode=mode)
    m = downsample(traj).mode
    assert m[5] == 0 and m[6] == -1  # centres 275 and 325


def test_one_sample_per_control_step_is_a_valid_rate_and_settings_are_keyword_only():
    """Kills ``per < 1`` to ``per < 2`` (a sample every control step, rate 1/dt, is an integer
    division) and the keyword-only ``*`` turned into ``/`` (rate_hz passed by position)."""
    t = DT * np.arange(30)
    s = samples_from_signals(t, np.zeros(30), np.zeros(30), None, DT, rate_hz=1000.0, filter_window=0.011)
    assert len(s.t) == 30
    with pytest.raises(TypeError):
        samples_from_signals(t, np.zeros(30), np.zeros(30), None, DT, 1000.0)


def test_the_identification_module_imports_without_mujoco():
    """Kills ``if TYPE_CHECKING`` negated: ``testbed.identification`` (used by ``testbed.logs``
    on a real rig's log) must not import the simulation loop, hence not MuJoCo (module doc)."""
    import subprocess
    import sys
    code = "import sys, testbed.identification; sys.exit('mujoco' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_the_filter_is_a_cubic_least_squares_fit_over_each_window():
    """Kills the polynomial order 3 changed to 4 where that is observable (smoothing and the
    second derivative): on a quartic signal each sample's theta, theta_dot, theta_ddot and tau
    equal those of numpy's cubic least-squares fit over the 101 steps around its centre
    (the Savitzky-Golay filter is that fit, docs/design.md section 3)."""
    t = DT * np.arange(1000)
    x = (t - 0.4) ** 4
    s = samples_from_signals(t, x, 2 * x, None, DT)
    for k, c in enumerate(50 * np.arange(1, 19) + 25):  # windows inside the record
        tt = t[c - 50:c + 51] - t[c]
        p = np.polyfit(tt, x[c - 50:c + 51], 3)
        assert s.theta[k + 1] == pytest.approx(p[3], abs=1e-12)
        assert s.tau[k + 1] == pytest.approx(2 * p[3], abs=1e-12)
        assert s.theta_dot[k + 1] == pytest.approx(p[2], abs=1e-9)
        assert s.theta_ddot[k + 1] == pytest.approx(2 * p[1], abs=1e-6)


def test_a_change_at_the_last_step_flags_the_last_sample():
    """Kills the end clip ``len(mode) - 1`` of ``_sample_modes`` changed to - 2: the last centre
    (975) sees the record's last step (999) within its +-50 window."""
    n = 1000
    mode = np.zeros(n, dtype=np.int64)
    mode[999] = 1
    t = DT * np.arange(n)
    traj = SimpleNamespace(t=t, theta_meas=np.zeros(n), tau_meas=np.zeros(n), tau_ext=np.zeros(n), dt=DT, mode=mode)
    assert downsample(traj).mode.tolist() == [0] * 19 + [-1]
