"""Interval checks that begin at rest (``interval_check(start_ok=)``, ``settled``), on
planted systems with a known answer (no MuJoCo; docs/passivity.md, "Closed cycles from rest").

The planted rig: a load (J 7.8e-3 kg m^2, a virtual spring 3.5 N m/rad to ground) coupled
by a spring (30 N m/rad) to a rotor (5e-3 kg m^2, viscous 0.05 N m s/rad), pushed by a
one-sided wall (200 N m/rad) to 0.8 rad and let go.  The verdict's storage books the
load and the virtual spring only, as the project's books the load behind an ideal torque
source: every element is passive, but the rotor and the coupling spring hold energy at
speed that they give back later.
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers import SignalError, interval_check, settled

J, K, KS, JM, BM, KW = 7.8e-3, 3.5, 30.0, 5e-3, 0.05, 200.0


def _wall(t):
    """Wall position (rad): in to 0.8 rad at 0.3 rad/s, held 0.3 s, then gone (the load free for 4 s)."""
    return np.where(t < 0.8 / 0.3, 0.3 * t, np.where(t < 0.8 / 0.3 + 0.3, 0.8, -10.0))


def _planted(negative_damping=0.0, t_end=8.0):
    """t, port energy E (J), booked storage S (J), theta_dot; ``negative_damping`` (N m s/rad)
    on the load is a controller that makes energy at speed."""
    def f(t, y):
        x, v, xm, vm, e = y
        w = float(_wall(t))
        tau_wall = KW * (w - x) if x < w else 0.0
        tau_s = KS * (xm - x)
        a = (tau_s - K * x + negative_damping * v + tau_wall) / J
        am = (-tau_s - BM * vm) / JM
        return [v, a, vm, am, tau_wall * v]

    t = np.linspace(0.0, t_end, 8001)
    sol = solve_ivp(f, (0.0, t_end), [0.0] * 5, t_eval=t, rtol=1e-9, atol=1e-11, method="LSODA", max_step=1e-3)
    x, v, xm, vm, E = sol.y
    S = 0.5 * J * v ** 2 + 0.5 * K * x ** 2
    full = S + 0.5 * JM * vm ** 2 + 0.5 * KS * (xm - x) ** 2
    return t, E, S, v, full


@pytest.mark.parametrize("negative_damping", [0.0, 0.01])
def test_a_passive_rig_whose_storage_misses_the_rotor_passes_from_rest_and_fails_from_speed(negative_damping):
    """Also with a negative damper of 0.01 N m s/rad on the load that the rotor's losses pay
    for (the grid's loops passive through the plant's own dissipation)."""
    t, E, S, v, full = _planted(negative_damping)
    assert interval_check(t, E, full, tol=0.005).passive  # passive with the whole storage
    every = interval_check(t, E, S, tol=0.01)
    assert not every.passive and every.max_violation > 0.02  # the rotor gives back what it held
    i1 = np.searchsorted(t, every.t1)
    assert abs(v[i1]) > 1.0  # ... over an interval that begins at speed
    rest = settled(t, v, speed=0.05, hold=0.1)
    assert rest[0] and rest.sum() > 100  # the start and the hold at the wall
    assert interval_check(t, E, S, tol=0.01, start_ok=rest).passive


def test_a_controller_that_makes_energy_at_speed_still_fails_from_rest():
    """The same rig with a negative damper of 0.03 N m s/rad on the load, more than the rig
    dissipates: truly active (0.46 J made with the whole storage), and the booked storage,
    from rest, gains more than the port supplied."""
    t, E, S, v, full = _planted(negative_damping=0.03)
    assert interval_check(t, E, full, tol=0.01).max_violation > 0.3  # truly active
    rest = settled(t, v, speed=0.05, hold=0.1)
    out = interval_check(t, E, S, tol=0.01, start_ok=rest)
    assert not out.passive and out.max_violation > 0.1
    assert abs(v[np.searchsorted(t, out.t1)]) < 0.05  # it starts at rest


def test_energy_made_after_a_rest_is_caught_however_much_was_dissipated_before():
    """1 J supplied and dissipated, the load at rest from 3 s to 5 s, then 0.5 J made from
    nothing (the planted case of the every-interval check, test_interval.py): the rest
    between is a start, so the 0.5 J is found; without a start at rest only t = 0 is left,
    and the early dissipation hides it."""
    t = np.linspace(0.0, 10.0, 10_001)
    E = np.clip(t, 0.0, 1.0)
    S = np.interp(t, [0, 1, 3, 5, 8, 10], [0, 1, 0, 0, 0.5, 0.5])
    v = np.interp(t, [0, 0.5, 1, 2.9, 3, 5, 5.1, 8, 10], [0, 1, 1, 1, 0, 0, 1, 1, 1])
    rest = settled(t, v, speed=0.05, hold=0.1)
    out = interval_check(t, E, S, tol=0.01, start_ok=rest)
    assert not out.passive and out.max_violation == pytest.approx(0.5, abs=1e-9)
    only_start = np.zeros_like(rest)
    only_start[0] = True
    assert interval_check(t, E, S, tol=0.01, start_ok=only_start).passive


def test_settled_needs_the_whole_hold_at_rest_and_checks_its_input():
    t = np.arange(0.0, 1.0, 1e-3)
    v = np.where((t > 0.2) & (t < 0.5), 1.0, 0.0)
    ok = settled(t, v, speed=0.05, hold=0.1)
    assert ok[0] and ok[int(0.2 / 1e-3)] and not ok[int(0.55 / 1e-3)] and ok[int(0.61 / 1e-3)]
    assert not settled(t, v + 1.0, speed=0.05, hold=0.1).any()
    with pytest.raises(SignalError, match="start_ok"):
        interval_check(t, np.zeros_like(t), np.zeros_like(t), tol=0.01, start_ok=ok[:-1])
    # no start at all: nothing to check
    assert interval_check(t, np.zeros_like(t), t.copy(), tol=0.01, start_ok=np.zeros(t.size, bool)).max_violation == 0
