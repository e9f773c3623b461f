"""The energy integrator and the storage-based verdicts on systems with a known answer.

The mass-spring-damper is driven by a force held over each step (zero-order hold, as a
digital controller and the simulator apply it) and discretised exactly
(``scipy.signal.cont2discrete``), so the port energy has a closed form to compare with.
"""
import numpy as np
import pytest
from scipy.signal import cont2discrete

from controllers import SignalError, interval_check, step_energy, step_power, storage_check

M, K, DT = 1.0, 10.0, 5e-4


def _zoh_msd(b, force, steps=12000):
    """m x'' + b x' + k x = F_k held over [t_k, t_k+1], from rest, exact; ``force(k, v_k)``."""
    A = np.array([[0.0, 1.0], [-K / M, -b / M]])
    Ad, Bd, *_ = cont2discrete((A, np.array([[0.0], [1.0 / M]]), np.eye(2), np.zeros((2, 1))), DT, method="zoh")
    y = np.zeros(2)
    x, v, F = np.empty(steps + 1), np.empty(steps + 1), np.empty(steps + 1)
    for k in range(steps + 1):
        x[k], v[k] = y
        F[k] = force(k, y[1])
        y = Ad @ y + Bd[:, 0] * F[k]
    return DT * np.arange(steps + 1), x, v, F


def _random_force(seed):
    rng = np.random.default_rng(seed)
    knots = rng.normal(0.0, 2.0, 61)
    knots[0] = 0.0
    return lambda k, v: float(np.interp(k * DT, np.linspace(0.0, 6.0, 61), knots))


def test_step_energy_is_the_work_of_a_held_force_exactly():
    """A free mass under held forces: the step form equals the kinetic energy gained."""
    rng = np.random.default_rng(1)
    F = rng.normal(0.0, 1.0, 400)
    v = np.concatenate([[0.0], np.cumsum(F[:-1] * DT / M)])  # exact for a held force
    E = step_energy(DT * np.arange(400), step_power(F, v))
    np.testing.assert_allclose(E, 0.5 * M * v ** 2, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_passive_mass_spring_damper(seed):
    t, x, v, F = _zoh_msd(0.5, _random_force(seed))
    E = step_energy(t, step_power(F, v))
    S = 0.5 * M * v ** 2 + 0.5 * K * x ** 2
    verdict = storage_check(t, E, S, tol=1e-5)
    assert verdict.passive and verdict.textbook_passive and verdict.tol == 1e-5
    assert interval_check(t, E, S, tol=1e-5).passive
    # output-strict with the damping it has (0.5), not with more
    assert interval_check(t, E, S, tol=1e-5, damping=0.45, theta_dot=v).passive
    assert not interval_check(t, E, S, tol=1e-5, damping=0.6, theta_dot=v).passive
    # and the margin is the dissipated energy, b integral v^2
    dissipated = 0.5 * np.sum(0.5 * (v[1:] ** 2 + v[:-1] ** 2) * DT)
    assert E[-1] - S[-1] == pytest.approx(dissipated, rel=1e-3)


def test_active_negative_damper_is_flagged():
    """A negative damper pushed for 1 s, then held by a passive environment (a damper on the
    port) that absorbs what it makes: the port only ever supplies energy at first."""
    force = _random_force(5)
    t, x, v, F = _zoh_msd(-0.5, lambda k, vk: force(k, vk) if k * DT < 1.0 else -0.2 * vk)
    E = step_energy(t, step_power(F, v))
    S = 0.5 * M * v ** 2 + 0.5 * K * x ** 2
    verdict = storage_check(t, E, S, tol=1e-3)
    assert not verdict.passive and verdict.min_margin < -0.1
    assert not verdict.textbook_passive
    assert not interval_check(t, E, S, tol=1e-3).passive


def test_storage_check_catches_growth_the_textbook_form_misses():
    # Port supplies nothing, storage grows from S(0) = 1 J: active, yet E >= -S(0).
    t = np.linspace(0.0, 1.0, 11)
    E = np.zeros_like(t)
    S = 1.0 + t
    v = storage_check(t, E, S, tol=1e-3)
    assert v.textbook_passive and not v.passive
    assert v.min_margin == pytest.approx(-1.0)
    assert v.worst_time == pytest.approx(1.0)
    assert v.min_energy == 0.0


def test_bad_signals_raise():
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(SignalError, match="must match"):
        step_energy(t, np.ones(4))
    with pytest.raises(SignalError, match="strictly increasing"):
        step_energy(t[::-1], np.ones(5))
    with pytest.raises(SignalError, match="NaN"):
        step_power(np.array([1.0, np.nan]), np.ones(2))
    with pytest.raises(SignalError, match="sampled together"):
        step_power(np.ones(3), np.ones(2))
    with pytest.raises(SignalError, match="tol"):
        storage_check(t, np.zeros(5), np.zeros(5), tol=-1.0)
    with pytest.raises(SignalError, match="not a lower bound"):
        storage_check(t, np.zeros(5), np.zeros(5), tol=0.0, storage_lower_bound=1.0)


def test_release_decay_check_on_planted_signals():
    """After a contact: a ring that keeps its amplitude has not decayed; an exponential
    decay, and an overdamped creep falling 10x in energy, have."""
    from controllers import release_decay_check

    t = np.arange(0.0, 8.0, 1e-3)
    contact = t < 1.0
    s = np.where(contact, 0.0, 1.0)
    ring = 0.05 * (s * np.sin(20 * (t - 1))) ** 2
    decay = ring * np.exp(-3 * np.clip(t - 1, 0, None))
    creep = 0.01 * s * np.exp(-1.0 * np.clip(t - 1, 0, None))  # kinetic energy e^-6 after 6 s
    for kinetic, ok in ((ring, False), (decay, True), (creep, True)):
        (rel,) = release_decay_check(t, kinetic, contact, floor=1e-5, window=1.0)
        assert rel[0] == pytest.approx(1.0) and rel[3] is ok
    assert release_decay_check(t, ring, np.zeros_like(contact), floor=1e-5, window=1.0) == []  # no contact, no release


def test_release_motion_paid_by_a_falling_storage_has_decayed_and_a_ring_has_not():
    """A load gliding at a steady speed after the release (kinetic energy 3.5e-4 J, not
    falling) is decaying when the storage pays for it (S falls 0.01 J/s: bounded below, it
    runs out); the same glide with S level is not, nor is a ring whose S only swings by
    its own kinetic energy."""
    from controllers import release_decay_check

    t = np.arange(0.0, 5.0, 1e-3)
    contact = t < 1.0
    glide = np.where(contact, 0.0, 3.5e-4)
    falling = 0.05 - 0.01 * np.clip(t - 1.0, 0.0, None)
    ((*_, ok),) = release_decay_check(t, glide, contact, floor=1e-5, window=1.0, storage=falling)
    assert ok
    ((*_, ok),) = release_decay_check(t, glide, contact, floor=1e-5, window=1.0, storage=np.full_like(t, 0.05))
    assert not ok
    ring = np.where(contact, 0.0, 1e-3 * np.sin(20 * t) ** 2)
    ((*_, ok),) = release_decay_check(t, ring, contact, floor=1e-5, window=1.0, storage=0.05 + ring)
    assert not ok


def test_saturation_counts_and_longest_stretch():
    from controllers import saturation

    tau_des = np.array([0.0, 5.0, 5.0, 1.0, -5.0, -5.0, -5.0, 0.0])
    u = np.zeros(8)
    u[0] = 5.0
    s = saturation(tau_des, u, 5.0, 1e-3)
    assert s.steps == 6 and s.longest_steps == 3 and s.longest_s == pytest.approx(3e-3)


def test_lagged_damping_work_is_the_lagged_dampers_power():
    """v theta_dot integrates to integral v^2 + lag/2 v^2 (closed form for the lag), and
    a saturated stretch counts nothing."""
    from scipy.signal import lfilter

    from controllers import lagged_damping_work

    t = np.arange(0.0, 2.0, 1e-3)
    theta_dot = np.sin(7 * t) + 0.3
    w = lagged_damping_work(t, theta_dot, 0.01)
    a = 1 - np.exp(-1e-3 / 0.01)
    v = lfilter([a], [1, -(1 - a)], theta_dot)
    expected = np.concatenate([[0.0], np.cumsum(v[:-1] ** 2 * 1e-3)]) + 0.01 / 2 * (v ** 2 - v[0] ** 2)
    assert np.max(np.abs(w - expected)) < 2e-3
    sat = np.zeros(t.size, bool)
    sat[500:1000] = True
    ws = lagged_damping_work(t, theta_dot, 0.01, saturated=sat, settle=0.02)
    assert np.all(np.diff(ws[500:1020]) == 0.0)  # nothing over the stretch and its settle time


def test_loop_damping_of_the_default_torque_loop():
    """Kp 8, Kd 0.06 s, 1 kHz: lag 7.7 ms; K_imp 3.5 with B_imp 0 is negatively damped
    (0 delivered, docs/design.md), B_imp 0.1 delivers 0.073."""
    from controllers import loop_damping

    d = loop_damping(3.5, 0.1, Kp=8.0, Kd=0.06, dt=1e-3, velocity_cutoff_hz=100.0)
    assert d.lag == pytest.approx(0.06 / 9 + 1e-3)
    assert d.damping == pytest.approx(0.1 - 3.5 * d.lag)
    assert loop_damping(3.5, 0.0, Kp=8.0, Kd=0.06, dt=1e-3, velocity_cutoff_hz=100.0).damping == 0.0
    assert d.velocity_lag == pytest.approx(d.lag + 1 / (2 * np.pi * 100))
