"""The passivity checks at their boundaries and on planted ring-downs (issue 22: `make
mutants` left 26 of 50 mutants of controllers/passivity.py alive, ring_down_check had no
unit test).  Planted cases in closed form: a lossless system is passive at tol = 0, an
ideal damper that dissipates less than promised is not output-strict, a free
oscillator with promised damping that does not decay is active."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from controllers.errors import SignalError
from controllers.passivity import interval_check, ring_down_check, step_power, storage_check


def test_step_power_holds_the_torque_over_the_step_and_repeats_the_last_velocity():
    """torque_i (v_i + v_i+1) / 2; the last sample has no next velocity and uses its own."""
    np.testing.assert_array_equal(step_power(np.array([1.0, 2.0, 3.0]), np.array([0.0, 1.0, 4.0])),
                                  [0.5, 5.0, 12.0])


def test_a_lossless_system_is_passive_at_zero_tolerance():
    """E(t) = S(t) - S(0) exactly (dyadic numbers): margin 0 everywhere, passive with tol = 0,
    and with the storage's own minimum as its lower bound (a tight bound is a bound)."""
    t = np.arange(5.0)
    S = np.array([0.0, 1.0, 0.5, 2.0, 0.25])
    v = storage_check(t, S - S[0], S, tol=0.0, storage_lower_bound=0.0)
    assert v.passive and v.min_margin == 0.0 and v.textbook_passive and v.textbook_min_margin == 0.0
    assert storage_check(t, S - S[0], S, tol=0.0, storage_lower_bound=float(S.min())).passive
    assert storage_check(t, S - S[0], S + 1.0, tol=0.0, storage_lower_bound=1.0).passive  # bound = min
    with pytest.raises(SignalError, match="not a lower bound"):
        storage_check(t, S - S[0], S, tol=0.0, storage_lower_bound=0.125)
    w = interval_check(t, S - S[0], S, 0.0)
    assert w.passive and w.max_violation == 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        w.passive = False


@pytest.mark.parametrize("kwargs", [dict(tol=-0.5), dict(tol=np.inf), dict(damping=-0.5), dict(damping=np.inf)])
def test_interval_check_refuses_a_bad_tolerance_or_damping(kwargs):
    t = np.arange(4.0)
    args = dict(tol=0.0, damping=0.0) | kwargs
    with pytest.raises(SignalError):
        interval_check(t, np.zeros(4), np.zeros(4), args.pop("tol"), theta_dot=np.ones(4), **args)


def test_an_ideal_damper_is_output_strict_only_up_to_its_coefficient():
    """At 1 rad/s a damper b takes E(t) = b t (J) from the port, S constant.  Promised
    damping 0.5 N m s/rad: b = 0.5 passes, b = 0.25 falls short by 0.25 J/s x 10 s."""
    t = np.linspace(0.0, 10.0, 1001)
    v = np.ones_like(t)
    assert interval_check(t, 0.5 * t, np.zeros_like(t), 1e-9, damping=0.5, theta_dot=v).passive
    short = interval_check(t, 0.25 * t, np.zeros_like(t), 1e-9, damping=0.5, theta_dot=v)
    assert not short.passive and short.max_violation == pytest.approx(2.5, rel=1e-9)
    with pytest.raises(SignalError, match="needs theta_dot"):
        interval_check(t, 0.5 * t, np.zeros_like(t), 1e-9, damping=0.5)


def _oscillator(decay: float, dt=1e-3, T=10.0):
    """theta'' + 2 a theta' + (w^2 + a^2) theta = 0 (J = 1, w = 2 pi, a = decay), solved by
    theta = exp(-a t) cos(w t); the port is closed (E = 0); S = theta'^2 / 2 + (w^2 + a^2) theta^2 / 2,
    dS/dt = -2 a theta'^2: a law with damping 2 a."""
    t = np.arange(0.0, T + dt / 2, dt)
    w, a = 2 * np.pi, decay
    th = np.exp(-a * t) * np.cos(w * t)
    thd = -np.exp(-a * t) * (a * np.cos(w * t) + w * np.sin(w * t))
    S = 0.5 * thd ** 2 + 0.5 * (w * w + a * a) * th ** 2
    return t, np.zeros_like(t), S, 0.5 * thd ** 2, thd


def test_a_decaying_ring_down_is_passive_and_settles():
    t, E, S, kin, thd = _oscillator(decay=1.0)
    v = ring_down_check(t, E, S, kin, thd, damping=0.0, tol=1e-6, floor=1e-4, window=1.0)
    assert v.passive and v.decayed and v.final_kinetic < 1e-4
    strict = ring_down_check(t, E, S, kin, thd, damping=2.0, tol=1e-4, floor=1e-4, window=1.0)
    assert strict.passive and strict.dissipation.max_violation < 1e-4  # output strict with delta = 2 a
    assert not ring_down_check(t, E, S, kin, thd, damping=2.5, tol=1e-4, floor=1e-4, window=1.0).passive
    # settles after the last sample above the floor: exp(-2 t) w^2 / 2 ~ 1e-4 near t = 6.1 s
    above = np.flatnonzero(kin >= 1e-4)
    assert v.settle_time == t[above[-1] + 1] and 5.0 < v.settle_time < 7.0


def test_a_lossless_oscillator_is_passive_without_damping_and_active_with_it():
    """No decay: with damping 0 promised (a lossless law) it is passive though it never
    settles (the run ends at full speed, 10.25 s); promising damping it cannot keep a free
    load moving, so it is active."""
    t, E, S, kin, thd = _oscillator(decay=0.0, T=10.25)
    lossless = ring_down_check(t, E, S, kin, thd, damping=0.0, tol=1e-3, floor=1e-4, window=1.0)
    assert lossless.passive and not lossless.decayed and lossless.settle_time is None
    assert lossless.final_kinetic == pytest.approx(0.5 * (2 * np.pi) ** 2, rel=1e-3)
    promised = ring_down_check(t, E, S, kin, thd, damping=1e-3, tol=1.0, floor=1e-4, window=1.0)
    assert not promised.passive and not promised.decayed and promised.dissipation.passive


def test_a_ring_down_that_never_rises_above_the_floor_settles_at_once():
    t, E, S, kin, thd = _oscillator(decay=1.0)
    v = ring_down_check(t, E, S * 1e-9, kin * 1e-9, thd, damping=0.0, tol=1e-6, floor=1e-4, window=1.0)
    assert v.settle_time == t[0] and v.decayed


@pytest.mark.parametrize("floor, window", [(0.0, 1.0), (-1.0, 1.0), (np.inf, 1.0), (1e-4, 0.0), (1e-4, 10.0),
                                           (1e-4, np.nan)])
def test_ring_down_refuses_a_floor_or_window_outside_the_run(floor, window):
    t, E, S, kin, thd = _oscillator(decay=1.0)
    with pytest.raises(SignalError, match="floor must be > 0 J and window inside the run"):
        ring_down_check(t, E, S, kin, thd, damping=0.0, tol=1e-6, floor=floor, window=window)


def test_ring_down_accepts_any_window_inside_the_run():
    t, E, S, kin, thd = _oscillator(decay=1.0)
    for window in (0.5, 9.99):
        v = ring_down_check(t, E, S, kin, thd, damping=0.0, tol=1e-6, floor=1e-4, window=window)
        assert v.window == window and v.decayed == (window < 3.0)


def test_ring_down_settings_are_keyword_only():
    t, E, S, kin, thd = _oscillator(decay=1.0)
    with pytest.raises(TypeError):
        ring_down_check(t, E, S, kin, thd, 0.0, 1e-6, 1e-4, 1.0)


# ------------------------------------------------ tool survivors (tools/mutants.py, 2026-12-23)
def test_a_single_sample_is_a_valid_record_and_the_default_shift_is_zero_for_positive_storage():
    """Kills ``t.size < 1`` to ``<= 1`` (one sample is enough: "pass at least one sample")
    and the default storage shift min(0, min S) (storage_check's docstring) changed: with S
    between 0.2 and 0.5 J the textbook form's shift is 0, so its margin is E + S(0)."""
    from controllers.passivity import storage_check
    v = storage_check(np.array([0.0]), np.array([0.0]), np.array([0.3]), tol=0.0)
    assert v.passive and v.min_margin == 0.0
    t = np.linspace(0.0, 1.0, 5)
    S = np.array([0.3, 0.5, 0.2, 0.4, 0.3])
    E = np.array([0.0, 0.2, -0.1, 0.1, 0.0])
    v = storage_check(t, E, S, tol=1e-12)
    assert v.storage_lower_bound == 0.0
    assert v.textbook_min_margin == pytest.approx(-0.1 + 0.3)


def test_by_default_only_the_saturated_samples_do_no_damping_work():
    """Kills the default ``settle`` of ``lagged_damping_work`` changed from 0 s: with no lag,
    a unit damper's work is the sum of theta_dot_i^2 dt over the unsaturated steps only."""
    from controllers.passivity import lagged_damping_work
    t = 0.001 * np.arange(200)
    v = np.cos(20 * t)
    sat = np.zeros(200, bool)
    sat[50] = True
    w = lagged_damping_work(t, v, 0.0, saturated=sat)
    terms = v[:-1] ** 2 * 0.001
    terms[50] = 0.0
    assert w[-1] == pytest.approx(terms.sum(), rel=1e-12)


@pytest.mark.parametrize("mask, longest", [([1, 1, 1, 0, 0, 1, 1, 0], 3), ([0, 1, 1, 1, 1, 0, 1], 4),
                                           ([0, 0, 0], 0), ([1, 1, 0, 1, 1, 1], 3)])
def test_saturation_counts_its_longest_stretch_by_enumeration(mask, longest):
    """Kills the padding of ``saturation``'s run-length edges: stretches at the start or the end
    of the record count, checked against the longest run of consecutive saturated samples."""
    from controllers.passivity import saturation
    m = np.array(mask, bool)
    tau_des = np.where(m, 2.0, 0.5)
    s = saturation(tau_des, np.zeros(m.size), 2.0, 0.001)
    assert s.mask.tolist() == m.tolist() and s.steps == int(m.sum())
    assert s.longest_steps == longest and s.longest_s == pytest.approx(longest * 0.001)


def test_loop_damping_gains_are_keyword_only():
    """Kills the keyword-only ``*`` of ``loop_damping`` turned into ``/``."""
    from controllers.passivity import loop_damping
    with pytest.raises(TypeError):
        loop_damping(3.5, 0.1, 8.0, 0.06, 0.001, 100.0)


def test_release_decay_check_skips_a_leading_or_short_free_stretch_and_goes_on():
    """Kills the skip of a free stretch (one that starts the record, or lasts <= 2 window s)
    turned from `continue` into `break`: the later releases are still examined.  Planted: free
    from 0 to 1 s (no release before it), contact to 2 s, free 0.5 s (short), contact to 3 s,
    then free 5 s with a decaying ring (decayed) - one row, at the 3 s release."""
    from controllers.passivity import release_decay_check
    t = np.arange(0.0, 8.0, 0.01)
    contact = ((t >= 1.0) & (t < 2.0)) | ((t >= 2.5) & (t < 3.0))
    kinetic = np.where(t >= 3.0, 0.01 * np.exp(-(t - 3.0)), 0.0)
    rows = release_decay_check(t, kinetic, contact, floor=1e-5, window=1.0)
    assert len(rows) == 1
    (t_rel, first, last, decayed), = rows
    assert t_rel == pytest.approx(3.0) and decayed
    assert first == pytest.approx(0.01) and last == pytest.approx(0.01 * np.exp(-(7.99 - 3.0 - 1.0)), rel=1e-9)


# Survivors of tools/mutants.py on controllers/passivity.py after issue 19 (seed 2, 2026-12-24).

def test_loop_damping_is_immutable():
    """Kills ``LoopDamping``'s ``frozen=True`` dropped (results are immutable, the guide)."""
    from controllers.passivity import LoopDamping
    with pytest.raises(dataclasses.FrozenInstanceError):
        LoopDamping(0.1, 0.01, 0.02).damping = 0.0


def test_lagged_damping_work_options_are_keyword_only():
    """Kills the keyword-only ``*`` of ``lagged_damping_work`` turned into ``/`` (a mask
    passed by position where ``lag`` was meant is an error, not a silent swap)."""
    from controllers.passivity import lagged_damping_work
    t = np.arange(0.0, 1.0, 1e-3)
    with pytest.raises(TypeError):
        lagged_damping_work(t, np.ones_like(t), 0.01, np.zeros(t.size, bool))


def test_a_free_stretch_just_over_two_windows_is_examined():
    """Kills the stretch length ``t[b - 1] - t[a]`` (first to last free sample) read as
    ``t[b - 2] - t[a]``: on a 0.25 s grid with window 1 s, free samples 1.0 ... 3.25 s last
    2.25 s > 2 window and are examined (one row at the release, 1 s); one sample shorter,
    1.0 ... 3.0 s, lasts exactly 2 window and is not ("more than 2 window s")."""
    from controllers.passivity import release_decay_check
    t = np.arange(0.0, 6.0, 0.25)
    kinetic = np.where(t >= 1.0, 0.01 * np.exp(-(t - 1.0)), 0.0)
    for last_free, rows in ((3.25, 1), (3.0, 0)):
        contact = (t < 1.0) | (t > last_free)
        out = release_decay_check(t, kinetic, contact, floor=1e-5, window=1.0)
        assert len(out) == rows, (last_free, out)
    assert out == [] and release_decay_check(t, kinetic, (t < 1.0) | (t > 3.25), floor=1e-5,
                                             window=1.0)[0][0] == 1.0


def test_a_sample_at_speed_is_never_settled():
    """Kills ``settled``'s first-sample rule ``ok[0] = not moving[0]`` written to ``ok[1]``:
    at rest at t = 0 and moving from the next sample on, every sample at speed is not a
    rest (|theta_dot| >= speed), the first one is."""
    from controllers.passivity import settled
    t = np.arange(0.0, 0.5, 1e-3)
    v = np.where(t > 0.0, 1.0, 0.0)
    ok = settled(t, v, speed=0.05, hold=0.1)
    assert ok[0] and not ok[1:].any()
    back = settled(t, 1.0 - v, speed=0.05, hold=0.1)  # moving at t = 0 only: settled from 0.1 s on
    assert not back[0] and not back[1:100].any() and back[101:].all()
