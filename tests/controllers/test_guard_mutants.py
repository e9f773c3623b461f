"""The energy tank's passivity damper (Ryu and Hannaford 2002) drains a negative tank
(issue 22: the damper switched off survived, no test drove the tank below zero)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from controllers import EnergyTank, ViscousOvercompensation

DT, V, J = 1e-3, 1.0, 7.8e-3


def _constant_speed(guard, lag: np.ndarray, V=V):
    """A probe holds the load at V rad/s (tau_ext = -tau_s: no net torque, no energy stored
    or dissipated on the load side); the torque loop delivers the last command plus
    ``lag[k]`` N m.  Returns the guard's non-conservative torque (N m) per step."""
    out, prev_s, g = 0.0, 0.0, []
    for k, extra in enumerate(lag):
        tau_s = out + extra
        guard.observe_port(tau_s, -prev_s, out)
        prev_s = tau_s
        out = guard(V * k * DT, V)
        g.append(out - guard.position_part(V * k * DT))
    return np.array(g)


def _planted_deficit(lag_Nm: float):
    """A guard at 1 rad/s with one step of ``lag_Nm`` loop lag at step 10: (guard, its torques, T)."""
    guard = EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02,
                       initial=0.0, efficiency=0.0, max_damping=0.1)
    lag = np.zeros(200)
    lag[10] = lag_Nm
    g = _constant_speed(guard, lag)
    return guard, g, guard.history().tank


def test_a_deficit_is_drained_by_the_damper_and_the_tank_refills_to_zero():
    """One step of 5 N m loop lag at 1 rad/s puts 5 mJ into the load that no tank
    held: T = -5 mJ.  The passivity damper beta <= max_damping = 0.1 N m s/rad then takes
    beta v^2 = 0.1 W out of the load until the deficit is paid: 5 mJ / 0.1 W = 50 steps.
    Without it the tank would stay at -5 mJ and the injected energy would stay in the loop."""
    guard, g, T = _planted_deficit(5.0)
    assert T.min() == pytest.approx(-5e-3, abs=2e-4)  # the planted deficit
    k0 = int(np.argmin(T))
    # while in deficit the guard's torque is a damper: it opposes the motion, at most max_damping
    assert np.all(g[k0:k0 + 45] < 0) and np.all(g[k0:k0 + 45] >= -0.1 * V - 1e-12), \
        f"in deficit the guard applied {g[k0:k0 + 45].max():.3g} N m, not a damper"
    # the work it takes out of the load is the deficit, closed form 50 steps of 0.1 W
    drained = -np.sum(g[k0:] * V * DT)
    assert drained == pytest.approx(5e-3, abs=2e-4), f"the damper drained {drained * 1e3:.2f} mJ of 5 mJ"
    assert T[k0 + 60:].min() > -1e-9, f"the tank is still at {T[-1] * 1e3:.3f} mJ after the damper's 50 steps"
    # paid back and nothing credited (eta = 0): what the residual spends after is what the damper overpaid
    assert 0.0 <= np.sum(g[k0 + 60:] * V * DT) <= 2e-4 and abs(T[-1]) < 1e-4


@pytest.mark.parametrize("beta_max", [0.02, 0.1])
def test_the_deficit_drains_at_the_damper_rate(beta_max):
    """Drain time = deficit / (max_damping v^2): 5 mJ at 0.02 W takes 250 steps, at 0.1 W 50."""
    guard = EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02,
                       initial=0.0, efficiency=0.0, max_damping=beta_max)
    lag = np.zeros(400)
    lag[10] = 5.0
    _constant_speed(guard, lag)
    T = guard.history().tank
    k0 = int(np.argmin(T))
    steps = int(np.argmax(T[k0:] > -1e-9))
    assert steps == pytest.approx(5e-3 / (beta_max * V * V * DT), abs=2)


def _moving_under_gravity(guard, *, mgr, theta0, v, friction, steps, plant_change=None, mgr_after=None):
    """The load at theta0 + v t (rad) under gravity mgr sin theta, the spring holding it
    against gravity and friction (tau_s = mgr sin theta + friction sgn v), the loop
    delivering the command it was given; no contact (tau_ext = 0)."""
    tau_s = 0.0
    for k in range(steps):
        if plant_change is not None and k == plant_change[0]:
            plant_change[1]()
            mgr = mgr if mgr_after is None else mgr_after  # the payload really changed
        theta = theta0 + v * k * DT
        guard.observe_port(mgr * math.sin(theta) + friction * np.sign(v), 0.0, tau_s)
        tau_s = mgr * math.sin(theta) + friction * np.sign(v)
        guard(theta, v)
    return guard.history().tank


def test_the_tank_credits_eta_of_what_friction_dissipated_from_a_moving_start_under_gravity():
    """0.1 N m of friction at 1 rad/s for 0.5 s dissipates 0.05 J; the tank (eta 0.9) gains
    0.045 J; gravity's work (mgr = 0.7 N m, from 0.5 rad) is stored, not dissipated, and the
    first step's storage must be the load's, 1/2 J v^2 + mgr (1 - cos theta)."""
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.7, capacity=1.0,
                       initial=0.5, efficiency=0.9)
    T = _moving_under_gravity(guard, mgr=0.7, theta0=0.5, v=1.0, friction=0.1, steps=501)
    # up to the held torque's error on gravity's work, mgr dtheta / 2 (sin 1 - sin 0.5) = 0.13 mJ
    assert T[-1] - 0.5 == pytest.approx(0.9 * 0.1 * 0.5, abs=3e-4), f"credited {T[-1] - 0.5:.6f} J of 0.045 J"


def _switching_plant(J0, mgr0):
    values = {"J": J0, "mgr": mgr0}

    def plant():
        return values["J"], values["mgr"]
    return values, plant


@pytest.mark.parametrize("J_new", [J / 2, 2 * J])
def test_a_payload_change_is_booked_as_neither_dissipation_nor_injection(J_new):
    """A free load coasting at 2 rad/s (no torque, no gravity): nothing is dissipated, and
    when the payload estimate's inertia changes the storage is re-expressed, so the tank
    stays at its level; booking the jump 1/2 (J - J') v^2 would credit 7.8 mJ of nothing."""
    values, plant = _switching_plant(J, 0.0)
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.0, capacity=1.0,
                       initial=0.5, efficiency=0.9, plant=plant)
    T = _moving_under_gravity(guard, mgr=0.0, theta0=0.0, v=2.0, friction=0.0, steps=100,
                              plant_change=(50, lambda: values.update(J=J_new)))
    assert np.max(np.abs(T - 0.5)) < 1e-12, f"the payload change moved the tank by {np.max(np.abs(T - 0.5)):.3g} J"


def test_a_gravity_change_at_rest_is_not_credited():
    """At rest at 0.5 rad, the payload's m g r estimate halves (0.7 -> 0.35 N m): the stored
    mgr (1 - cos theta) changes with it and nothing was dissipated."""
    values, plant = _switching_plant(J, 0.7)
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.7, capacity=1.0,
                       initial=0.5, efficiency=0.9, plant=plant)
    T = _moving_under_gravity(guard, mgr=0.7, theta0=0.5, v=0.0, friction=0.0, steps=60,
                              plant_change=(30, lambda: values.update(mgr=0.35)))
    assert np.max(np.abs(T - 0.5)) < 1e-12


def test_the_tank_refuses_what_is_not_a_feedforward_and_a_zero_reserve():
    from controllers.errors import GainError

    class NoPositionPart:
        name, has_residual = "x", True

        def __call__(self, theta, theta_dot):
            return 0.0

    with pytest.raises(GainError, match="position_part"):
        EnergyTank(NoPositionPart(), dt=DT, load_inertia=J, mgr=0.0)
    with pytest.raises(GainError, match="reserve"):
        EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, reserve=0.0)
    EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02, reserve=0.02)


def test_the_tank_must_hold_20_steps_of_spending():
    """docs/passivity.md: the tank must hold 20 steps' worth (the torque loop's 8 ms).  A
    0.8 N m residual at 2 rad/s would spend 0.8 x 2 x 1 ms x 20 = 32 mJ; a 10 mJ tank lets
    10 / 32 of it through."""
    guard = EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02,
                       initial=0.01, efficiency=0.0)
    assert guard(0.0, 2.0) == pytest.approx(0.8 * 0.01 / 0.032, rel=1e-12)
    assert guard.history().scale[0] == pytest.approx(0.3125, rel=1e-12)


def test_an_empty_tank_passes_no_residual_and_no_negative_one():
    guard = EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02,
                       initial=0.0, efficiency=0.0)
    assert guard(0.0, 1.0) == 0.0 and guard.history().scale[0] == 0.0


def test_a_deficit_between_whole_damper_steps_is_drained_exactly():
    """5.05 mJ at 0.1 W: 50 full damper steps and one of beta = -T / (v^2 dt) = 0.05 N m s/rad,
    after which the tank is at 0 (not left at -0.05 mJ)."""
    guard, g, T = _planted_deficit(5.05)
    k0 = int(np.argmin(T))
    assert T.min() == pytest.approx(-5.05e-3, abs=2e-4)
    assert -np.sum(g[k0:k0 + 60] * V * DT) == pytest.approx(-T.min(), abs=2e-4)
    assert T[k0 + 60:].min() > -1e-12, f"{T[k0 + 60:].min() * 1e3:.4f} mJ left undrained"


def test_a_storage_gain_the_port_did_not_pay_for_is_a_debt_not_a_withdrawal():
    """The load speeds up from 1 to 2 rad/s with no port torque seen (11.7 mJ of kinetic
    energy from nowhere the sensors saw): the tank is not debited but carries the debt, and
    of 40 mJ that 0.1 N m of friction then dissipates at 2 rad/s over 0.2 s only eta x
    (40 - 11.7) mJ is credited."""
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.0, capacity=1.0,
                       initial=0.5, efficiency=0.9)
    theta, tau_prev = 0.0, 0.0
    for k in range(301):
        v = 1.0 + min(k, 100) / 100.0
        friction = 0.1 if k > 100 else 0.0
        guard.observe_port(friction, 0.0, tau_prev)
        tau_prev = friction
        guard(theta, v)
        theta += v * DT
    T = guard.history().tank
    assert np.all(T[:101] == 0.5), "the debt was withdrawn from the tank"
    debt = 0.5 * J * (2.0 ** 2 - 1.0 ** 2)
    assert T[-1] - 0.5 == pytest.approx(0.9 * (0.1 * 2.0 * 0.2 - debt), abs=5e-4)


def test_without_port_readings_a_coasting_load_books_nothing_and_history_is_read_only():
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.0, capacity=1.0,
                       initial=0.5, efficiency=0.9)
    for k in range(50):
        guard(2.0 * k * DT, 2.0)
    h = guard.history()
    assert np.max(np.abs(h.tank - 0.5)) < 1e-12
    for a in (h.tank, h.scale, h.residual):
        with pytest.raises(ValueError):
            a[0] = 1.0


@pytest.mark.parametrize("kwargs", [dict(max_damping=-0.5), dict(max_damping=-1e-9), dict(dt=0.0), dict(dt=-0.5),
                                    dict(load_inertia=0.0), dict(load_inertia=-0.5), dict(mgr=-0.5), dict(mgr=-1e-9)])
def test_the_tank_refuses_each_bad_setting_alone(kwargs):
    from controllers.errors import GainError
    args = dict(dt=DT, load_inertia=J, mgr=0.0) | kwargs
    with pytest.raises(GainError):
        EnergyTank(ViscousOvercompensation(0.4), **args)


def test_the_tank_accepts_settings_at_their_boundaries():
    EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, max_damping=0.0)
    EnergyTank(ViscousOvercompensation(0.4), dt=0.5, load_inertia=0.5, mgr=0.5)


def test_a_payload_change_while_moving_under_gravity_credits_only_the_friction():
    """From 0.5 rad at 1 rad/s with 0.1 N m of friction for 0.5 s, the payload's m g r halving
    (0.7 -> 0.35 N m) halfway: the tank gains eta x 50 mJ, as without the change; a storage
    re-expressed with the wrong sign of gravity would be a 27 mJ debt."""
    values, plant = _switching_plant(J, 0.7)
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.7, capacity=1.0,
                       initial=0.5, efficiency=0.9, plant=plant)
    T = _moving_under_gravity(guard, mgr=0.7, theta0=0.5, v=1.0, friction=0.1, steps=501,
                              plant_change=(250, lambda: values.update(mgr=0.35)), mgr_after=0.35)
    assert T[-1] - 0.5 == pytest.approx(0.9 * 0.1 * 0.5, abs=3e-4), f"credited {T[-1] - 0.5:.6f} J of 0.045 J"


def test_the_drain_rate_is_max_damping_times_speed_squared_at_2_rad_s():
    """At 2 rad/s the same 5 N m lag step injects 10 mJ and the damper takes 0.1 x 4 = 0.4 W:
    25 steps (the speed enters squared, not as 1)."""
    guard = EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02,
                       initial=0.0, efficiency=0.0, max_damping=0.1)
    lag = np.zeros(200)
    lag[10] = 5.0
    g = _constant_speed(guard, lag, V=2.0)
    T = guard.history().tank
    k0 = int(np.argmin(T))
    assert T.min() == pytest.approx(-1e-2, abs=5e-4)
    assert np.all(g[k0:k0 + 20] == pytest.approx(-0.1 * 2.0))  # beta = max_damping, torque -beta v
    assert int(np.argmax(T[k0:] > -1e-9)) == pytest.approx(25, abs=2)


class _SplitFree:
    """A feedforward without ``split``: p(theta) = 0.3 N m, residual ``beta`` theta_dot."""
    name, has_residual = "split-free", True

    def __init__(self, beta):
        self.beta = beta

    def position_part(self, theta):
        return 0.3

    def __call__(self, theta, theta_dot):
        return 0.3 + self.beta * theta_dot


def test_a_feedforward_without_split_is_split_into_position_part_and_the_rest():
    guard = EnergyTank(_SplitFree(0.1), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02, efficiency=0.0)
    assert guard(0.0, 1.0) == pytest.approx(0.4, rel=1e-12)  # full tank: p + r
    empty = EnergyTank(_SplitFree(0.1), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02, initial=0.0, efficiency=0.0)
    assert empty(0.0, 1.0) == pytest.approx(0.3, rel=1e-12)  # empty: p only


def test_an_empty_tank_passes_a_braking_residual_in_full():
    """r theta_dot < 0 takes energy out: nothing to pay for, so alpha = 1 even with T = 0."""
    empty = EnergyTank(_SplitFree(-0.2), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02, initial=0.0, efficiency=0.0)
    assert empty(0.0, 1.0) == pytest.approx(0.3 - 0.2, rel=1e-12) and empty.history().scale[0] == 1.0


def test_more_refusals_and_immutable_history_and_keyword_only_settings():
    from controllers.errors import GainError
    ff = ViscousOvercompensation(0.4)
    for bad in (dict(initial=-0.5), dict(initial=-1e-9), dict(efficiency=-0.5), dict(efficiency=-1e-9)):
        with pytest.raises(GainError):
            EnergyTank(ff, dt=DT, load_inertia=J, mgr=0.0, **bad)
    EnergyTank(ff, dt=DT, load_inertia=J, mgr=0.0, initial=0.0, efficiency=0.0)
    with pytest.raises(TypeError):
        EnergyTank(ff, DT, J, 0.0)
    guard = EnergyTank(ff, dt=DT, load_inertia=J, mgr=0.0)
    guard(0.0, 1.0)
    import dataclasses
    with pytest.raises(dataclasses.FrozenInstanceError):
        guard.history().tank = np.zeros(1)
