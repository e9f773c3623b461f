"""The interval and output-strict dissipation checks, the ring-down verdict, and the
energy-tank guard, on systems with a known answer (no MuJoCo)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers import (AnalyticGravity, CoulombOvercompensation, EnergyTank, GainError, SignalError,
                         ViscousOvercompensation, interval_check, ring_down_check, storage_check)


def test_interval_margin_catches_an_injection_after_1_J_was_dissipated():
    """The port supplies 1 J in the first second; friction dissipates all of it by t = 3 s;
    from t = 5 s to 8 s the stored energy grows by 0.5 J with nothing supplied.  The t = 0
    form sees a margin of 0.5 J and passes; the interval form finds the 0.5 J."""
    t = np.linspace(0.0, 10.0, 10_001)
    E = np.clip(t, 0.0, 1.0)
    S = np.interp(t, [0, 1, 3, 5, 8, 10], [0, 1, 0, 0, 0.5, 0.5])
    assert storage_check(t, E, S, tol=0.01).passive
    v = interval_check(t, E, S, tol=0.01)
    assert not v.passive
    assert v.max_violation == pytest.approx(0.5, abs=1e-9)
    assert 3.0 - 2e-3 <= v.t1 <= 5.0 + 2e-3 and v.t2 == pytest.approx(8.0, abs=2e-3)
    # without the injection both forms pass
    S_ok = np.interp(t, [0, 1, 3, 10], [0, 1, 0, 0])
    assert interval_check(t, E, S_ok, tol=0.01).passive and storage_check(t, E, S_ok, tol=0.01).passive


def test_interval_check_equals_brute_force_over_all_intervals():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5, 1.5, 300))
    E, S, v = (np.cumsum(rng.normal(0, 1, 300)) for _ in range(3))
    m = E - (S - S[0]) - 0.3 * np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] ** 2 + v[:-1] ** 2) * np.diff(t))])
    brute = max(m[i] - m[j] for i in range(300) for j in range(i, 300))
    out = interval_check(t, E, S, tol=0.0, damping=0.3, theta_dot=v)
    assert out.max_violation == pytest.approx(brute, rel=1e-12)


def _oscillator(c, t_end=6.0, k=3.5, m=7.8e-3, x0=0.2):
    """m x'' + c x' + k x = 0 from rest at x0, integrated tightly; returns t, S, x_dot."""
    sol = solve_ivp(lambda _, y: [y[1], -(k * y[0] + c * y[1]) / m], (0, t_end), [x0, 0.0],
                    t_eval=np.linspace(0, t_end, 6001), rtol=1e-11, atol=1e-13, method="DOP853")
    x, v = sol.y
    return sol.t, 0.5 * k * x ** 2 + 0.5 * m * v ** 2, v, 0.5 * m * v ** 2


def test_a_lossless_spring_mass_is_not_called_active():
    t, S, v, ke = _oscillator(c=0.0)
    assert np.ptp(S) < 1e-8  # it really is lossless
    r = ring_down_check(t, np.zeros_like(t), S, ke, v, damping=0.0, tol=1e-3, floor=1e-5, window=1.0)
    assert r.passive and not r.decayed
    # ... but a law that promised damping and delivers none is caught
    r = ring_down_check(t, np.zeros_like(t), S, ke, v, damping=0.05, tol=1e-3, floor=1e-5, window=1.0)
    assert not r.passive and not r.dissipation.passive


def test_ring_down_of_a_damped_oscillator_passes_and_a_negatively_damped_one_fails():
    t, S, v, ke = _oscillator(c=0.1)
    r = ring_down_check(t, np.zeros_like(t), S, ke, v, damping=0.05, tol=1e-3, floor=1e-5, window=1.0)
    assert r.passive and r.decayed and r.settle_time < 5.0
    # promising more damping than is there fails the output-strict bound
    assert not interval_check(t, np.zeros_like(t), S, 1e-3, damping=0.2, theta_dot=v).passive
    t, S, v, ke = _oscillator(c=-0.005, t_end=3.0)
    r = ring_down_check(t, np.zeros_like(t), S, ke, v, damping=0.0, tol=1e-3, floor=1e-5, window=1.0)
    assert not r.passive and r.dissipation.max_violation > 0.01


def test_bad_signals_are_refused():
    t = np.linspace(0, 1, 11)
    with pytest.raises(SignalError, match="needs theta_dot"):
        interval_check(t, t, t, 0.01, damping=0.1)
    with pytest.raises(SignalError, match="tol"):
        interval_check(t, t, t, float("nan"))
    with pytest.raises(SignalError, match="window"):
        ring_down_check(t, t, t, t, t, damping=0.0, tol=0.01, floor=1e-5, window=5.0)


def _load(guard, *, friction=0.0, v0=0.5, steps=4000, dt=1e-3, J=7.8e-3):
    """A load (no gravity, Coulomb ``friction`` N m) behind a torque source that applies each
    command one step late, semi-implicit Euler, with the loop's timing: the guard sees, before
    step k, the torque acting during step k and the previous command.  Returns the work the
    applied residual did and the energy friction took (J)."""
    theta, v, applied, applied_r, spent, dissipated = 0.2, v0, 0.0, 0.0, 0.0, 0.0
    for _ in range(steps):
        guard.observe_port(applied, 0.0, applied)
        tau_des = guard(theta, v)
        f = -friction * np.sign(v)
        v_next = v + (applied + f) / J * dt
        ds = 0.5 * (v + v_next) * dt
        spent += applied_r * ds
        dissipated -= f * ds
        v = v_next
        theta += v * dt
        applied, applied_r = tau_des, tau_des - guard.position_part(theta - v * dt)
    return spent, dissipated


@pytest.mark.parametrize("ff", [CoulombOvercompensation(0.0, 0.3), ViscousOvercompensation(0.4)])
def test_tank_lets_the_residual_spend_only_its_budget(ff):
    """With nothing dissipated the residual may do at most the initial budget of work;
    unguarded it would do 0.3 N m x 8+ rad or grow the speed without bound."""
    guard = EnergyTank(ff, dt=1e-3, load_inertia=7.8e-3, mgr=0.0, capacity=0.05)
    spent, _ = _load(guard)
    # the budget, and the lag of the guard's own cut command (the source applies each
    # command a step late), which the tank books as a debt against later credit
    assert guard.debt < 0.003
    assert spent <= 0.05 + guard.debt + 1e-3
    assert spent > 0.04  # and it does use the budget: transparency while it lasts
    h = guard.history()
    assert h.scale[0] == 1.0 and h.scale[-1000:].mean() < 0.15
    assert h.tank.min() > -0.005  # a step whose spend was mispredicted; the damper pays it back
    assert guard.name == f"{ff.name}+tank" and not guard.has_residual
    unguarded = 0.0
    theta, v = 0.2, 0.5
    for _ in range(4000):
        tau = ff(theta, v)
        v_next = v + tau / 7.8e-3 * 1e-3
        unguarded += tau * 0.5 * (v + v_next) * 1e-3
        v = v_next
        theta += v * 1e-3
    assert unguarded > 1.0


@pytest.mark.parametrize("eta", [0.0, 0.9])
def test_tank_spends_at_most_its_budget_and_its_share_of_what_friction_took(eta):
    """A 0.3 N m Coulomb compensation on a load with 0.1 N m of friction: with efficiency eta
    the residual does at most T_0 + eta x (friction's dissipation); eta = 0 leaves the budget
    alone, whatever the plant.  Unguarded, it would overpower the friction and run away."""
    ff = CoulombOvercompensation(0.0, 0.3)
    guard = EnergyTank(ff, dt=1e-3, load_inertia=7.8e-3, mgr=0.0, capacity=0.05, efficiency=eta)
    spent, dissipated = _load(guard, friction=0.1, steps=6000)
    assert dissipated > 0.05
    assert spent <= 0.05 + eta * dissipated + 2e-3
    assert spent > 0.03 + 0.8 * eta * dissipated  # and it does pass that share on


def _probe_at_1_rad_s(guard, steps=4000, dt=1e-3):
    """The load held at 1 rad/s by a probe against 0.1 N m of friction (tau_ext = 0.1 - tau_s):
    returns the residual's work and the port work the contact sensor saw (J)."""
    spent, port, tau_des, v = 0.0, 0.0, 0.0, 1.0
    for k in range(steps):
        theta = v * k * dt
        guard.observe_port(tau_des, 0.1 - tau_des, tau_des)
        port += (0.1 - tau_des) * v * dt
        tau_des = guard(theta, v)
        spent += (tau_des - guard.position_part(theta)) * v * dt
    return spent, port


def test_tank_credits_measured_dissipation_at_its_efficiency():
    """0.1 W dissipated for 4 s, and with exact sensors the tank passes on 90 % of it to a
    0.3 N m residual."""
    ff = CoulombOvercompensation(0.0, 0.3)
    guard = EnergyTank(ff, dt=1e-3, load_inertia=7.8e-3, mgr=0.0, capacity=0.05, initial=0.0, efficiency=0.9,
                       gain_error=0.0, bias=0.0)
    spent, _ = _probe_at_1_rad_s(guard)
    assert spent == pytest.approx(0.9 * 0.1 * 4.0, abs=0.005)


def test_the_robust_credit_is_the_least_dissipation_the_sensor_error_allows():
    """The same run under the stated bound (gain 10 %, bias 0.02 N m): the tank passes on
    90 % of the least the load can have dissipated, 0.4 J - (0.1/0.9) |W| - (0.02/0.9) 4 rad,
    W the port work the sensor saw (eq. (2) of controllers.guard), and no more."""
    ff = CoulombOvercompensation(0.0, 0.3)
    guard = EnergyTank(ff, dt=1e-3, load_inertia=7.8e-3, mgr=0.0, capacity=0.05, initial=0.0, efficiency=0.9)
    spent, port = _probe_at_1_rad_s(guard)
    least = 0.4 - 0.1 / 0.9 * abs(port) - 0.02 / 0.9 * 4.0
    assert spent == pytest.approx(0.9 * least, abs=0.005)


def test_tank_refuses_what_it_cannot_guard():
    with pytest.raises(GainError, match="position-only"):
        EnergyTank(AnalyticGravity(0.7), dt=1e-3, load_inertia=7.8e-3, mgr=0.7)
    with pytest.raises(GainError, match="efficiency"):
        EnergyTank(ViscousOvercompensation(), dt=1e-3, load_inertia=7.8e-3, mgr=0.7, efficiency=1.0)
    with pytest.raises(GainError, match="initial"):
        EnergyTank(ViscousOvercompensation(), dt=1e-3, load_inertia=7.8e-3, mgr=0.7, capacity=0.01, initial=0.1)
    assert math.isfinite(EnergyTank(ViscousOvercompensation(), dt=1e-3, load_inertia=7.8e-3, mgr=0.7).tank)


def test_a_change_of_the_tanks_load_values_is_neither_dissipation_nor_injection():
    """A load held at rest at 0.8 rad while the plant's m g r steps from 0.72 to 1.31 N m
    (a payload mounted): with the values re-expressed the tank stays where it was; with
    fixed values the storage step 0.59 (1 - cos 0.8) = 0.18 J would be booked."""
    ff = CoulombOvercompensation(0.0, 0.3)
    values = [(7.8e-3, 0.72)]
    guard = EnergyTank(ff, dt=1e-3, load_inertia=7.8e-3, mgr=0.72, capacity=0.05, initial=0.02,
                       plant=lambda: values[0])
    for k in range(200):
        if k == 100:
            values[0] = (1.4e-2, 1.31)
        guard.observe_port(0.0, 0.0, 0.0)
        guard(0.8, 0.0)
    assert guard.tank == pytest.approx(0.02, abs=1e-12) and guard.mgr == 1.31
    with pytest.raises(GainError, match="plant must be a callable"):
        EnergyTank(ff, dt=1e-3, load_inertia=7.8e-3, mgr=0.7, plant=0.7)
