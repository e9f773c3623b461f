"""The energy tank (controllers.guard, the issue-19 EnergyTank) on planted cases with a
closed-form answer (issue 22: the damper switched off survived, no test drove the tank
below zero).  Since issue 19 a loop lag is a debt against credit, not a withdrawal, so the
negative tank the passivity damper (Ryu and Hannaford 2002) drains is planted by the one
path left: a spend mispredicted within a step (an impact).  Also: the credit eta x the
friction dissipated (exact sensors and the stated bound), debts, the horizon rule, payload
changes, refusals."""
from __future__ import annotations

import math

import numpy as np
import pytest

from controllers import EnergyTank, ViscousOvercompensation

DT, V, J = 1e-3, 1.0, 7.8e-3
V0, K_HIT = 0.02, 10  # creep speed (rad/s) and the step of the impact


def _struck(guard, *, v0=V0, V=V, k_hit=K_HIT, steps=300):
    """The load creeps at v0 rad/s, and at step ``k_hit`` an impact sets it moving at V
    rad/s (encoder and velocity estimate alike).  The guard budgeted the residual's spend at
    the creep speed, so the step of the impact spends R (v0 + V) dt / 2 against the tank:
    a spend mispredicted within a step, the one path to T < 0 that the issue-19 guard keeps
    (a loop lag is a debt, not a withdrawal).  Returns the guard's torque (N m) per step."""
    theta, g = 0.0, []
    for k in range(steps):
        v = v0 if k < k_hit else V
        theta += v * DT
        g.append(guard(theta, v) - guard.position_part(theta))
    return np.array(g), guard.history().tank


def _deficit(V=V, R=10.0, T0=6e-3, v0=V0, k_hit=K_HIT):
    """Closed form: T_0 less k_hit - 1 creep steps of R v0 dt, less the impact step's R (v0 + V) dt / 2."""
    return R * 0.5 * (v0 + V) * DT - (T0 - (k_hit - 1) * R * v0 * DT)


def _struck_guard(max_damping=0.1):
    """A guard around a bare callable field (all residual: 10 N m while theta_dot > 0), budget
    T_0 = 6 mJ, reserve 1 mJ, no credit (eta = 0)."""
    return EnergyTank(lambda theta, theta_dot: 10.0 if theta_dot > 0 else 0.0, dt=DT, load_inertia=J, mgr=0.0,
                      capacity=0.02, initial=6e-3, reserve=1e-3, efficiency=0.0, max_damping=max_damping)


def test_a_deficit_is_drained_by_the_damper_and_the_tank_refills_to_zero():
    """An impact from 0.02 to 1 rad/s under a 10 N m residual budgeted at the creep speed (19
    steps of 0.2 mJ fit the 4.2 mJ left) spends 5.1 mJ in one step: T = -0.9 mJ.  The
    passivity damper beta <= max_damping = 0.1 N m s/rad then takes beta v^2 = 0.1 W out
    of the load until the deficit is paid: 9 steps.  Without it the tank would stay at
    -0.9 mJ and the injected energy would stay in the loop."""
    guard = _struck_guard()
    g, T = _struck(guard)
    D = _deficit()
    assert D == pytest.approx(0.9e-3, rel=1e-9)
    assert T[:K_HIT].min() > 0.0 and T.min() == pytest.approx(-D, abs=1e-12)  # the planted deficit
    k0 = int(np.argmin(T))
    assert k0 == K_HIT
    # while in deficit the guard's torque is the damper: -max_damping v, the residual cut to 0
    assert np.all(g[k0:k0 + 8] == pytest.approx(-0.1 * V, rel=1e-12)), \
        f"in deficit the guard applied {g[k0:k0 + 8]} N m, not the damper -0.1 N m"
    # the work it takes out of the load is the deficit (closed form 9 steps of 0.1 W)
    drained = -np.sum(g[k0:] * V * DT)
    assert drained == pytest.approx(D, abs=1e-12), f"the damper drained {drained * 1e3:.4f} mJ of {D * 1e3} mJ"
    assert T[k0 + 9:].min() > -1e-12, f"the tank is still at {T[-1] * 1e3:.4f} mJ after the damper's 9 steps"
    # paid back and nothing credited (eta = 0): the tank stays empty, the residual stays cut
    assert np.max(np.abs(T[k0 + 10:])) < 1e-12 and np.max(np.abs(g[k0 + 10:])) < 1e-9


@pytest.mark.parametrize("beta_max", [0.02, 0.1])
def test_the_deficit_drains_at_the_damper_rate(beta_max):
    """Drain time = deficit / (max_damping v^2 dt): 0.9 mJ at 0.02 W takes 45 steps, at 0.1 W 9."""
    guard = _struck_guard(max_damping=beta_max)
    _, T = _struck(guard)
    k0 = int(np.argmin(T))
    steps = int(np.count_nonzero(T[k0:] < -1e-12))
    assert steps == pytest.approx(_deficit() / (beta_max * V * V * DT), abs=1)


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


@pytest.mark.parametrize("bound", [(0.0, 0.0), (0.1, 0.02)], ids=["exact", "stated-bound"])
def test_the_tank_credits_eta_of_what_friction_dissipated_from_a_moving_start_under_gravity(bound):
    """0.1 N m of friction at 1 rad/s for 0.5 s dissipates 0.05 J; the tank (eta 0.9) gains
    0.045 J with exact sensors; under the stated bound (gain 10 %, bias 0.02 N m) with no
    contact (W = 0) the least the load can have dissipated is 0.05 J - bias / (1 - gain) x
    0.5 rad (controllers.guard eq. (2)), so 0.9 x 0.0389 J.  Gravity's work (mgr = 0.7 N m,
    from 0.5 rad) is stored, not dissipated, and the first step's storage must be the
    load's, 1/2 J v^2 + mgr (1 - cos theta)."""
    ge, b = bound
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.7, capacity=1.0,
                       initial=0.5, efficiency=0.9, gain_error=ge, bias=b)
    T = _moving_under_gravity(guard, mgr=0.7, theta0=0.5, v=1.0, friction=0.1, steps=501)
    least = 0.1 * 0.5 - b / (1 - ge) * 0.5
    # up to the held torque's error on gravity's work, mgr dtheta / 2 (sin 1 - sin 0.5) = 0.13 mJ
    assert T[-1] - 0.5 == pytest.approx(0.9 * least, abs=3e-4), f"credited {T[-1] - 0.5:.6f} J of {0.9 * least} J"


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


def test_the_tank_refuses_what_is_not_a_field_and_a_zero_reserve_and_takes_a_bare_callable_as_residual():
    """A bare callable is a field, all of it residual (p = 0): a full tank passes it whole,
    an empty one passes nothing.  What is not callable, or has no position_part and
    has_residual beside its call, is refused; so is a zero reserve."""
    from controllers.errors import GainError

    class NotCallable:
        name, has_residual = "x", True

        def position_part(self, theta):
            return 0.0

    for bad in (NotCallable(), 0.7):
        with pytest.raises(GainError, match="callable field"):
            EnergyTank(bad, dt=DT, load_inertia=J, mgr=0.0)
    def field(theta, theta_dot):  # a user's field, N m
        return 0.3 + 0.5 * theta_dot

    full = EnergyTank(field, dt=DT, load_inertia=J, mgr=0.0, capacity=0.02, efficiency=0.0)
    assert full.name == "field+tank" and not full.has_residual and full.position_part(0.4) == 0.0
    assert full(0.0, 0.01) == pytest.approx(0.3 + 0.005, rel=1e-12)  # spend 19 x 0.305 N m x 0.01 rad/s x 1 ms << 20 mJ: whole
    empty = EnergyTank(field, dt=DT, load_inertia=J, mgr=0.0, capacity=0.02, initial=0.0, efficiency=0.0)
    assert empty(0.0, 0.01) == 0.0  # its constant 0.3 N m is residual too, not a position part
    with pytest.raises(GainError, match="reserve"):
        EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, reserve=0.0)
    EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02, reserve=0.02)


def _rule(K_imp, J_=J, mgr=0.0, dt=DT):
    """docs/passivity.md, "Horizon and tolerance": N = ceil(2 t_s (1 + omega_n t_s) / dt), t_s = 8 ms."""
    t_s = 0.008
    return math.ceil(round(2 * t_s * (1 + math.sqrt((K_imp + mgr) / J_) * t_s) / dt, 9))


def test_the_tank_must_hold_the_horizon_rules_steps_of_spending():
    """The tank must hold N steps' worth, N from the gains by the horizon rule: 19 steps at
    the nominal K_imp 3.5 (J 7.8e-3, no gravity), 21 once bound to K_imp 8.5.  A 0.8 N m
    residual at 2 rad/s would spend 0.8 x 2 x 1 ms x N; a 10 mJ tank lets 10 mJ / that through."""
    guard = EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02,
                       initial=0.01, efficiency=0.0)
    assert _rule(3.5) == 19
    assert guard(0.0, 2.0) == pytest.approx(0.8 * 0.01 / (0.8 * 2.0 * DT * 19), rel=1e-12)
    assert guard.history().scale[0] == pytest.approx(0.01 / (0.8 * 2.0 * DT * 19), rel=1e-12)
    bound = EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02,
                       initial=0.01, efficiency=0.0)
    bound.bind_impedance(8.5, 0.1)
    assert _rule(8.5) == 21
    assert bound(0.0, 2.0) == pytest.approx(0.8 * 0.01 / (0.8 * 2.0 * DT * 21), rel=1e-12)


def test_the_horizon_rule_gives_the_documented_steps_at_the_design_values():
    """docs/passivity.md: 18 steps at K_imp 0, 19 at 3.5, 20 at 5, 21 at 8.5 and 10, 23 at 20
    (design J 7.8e-3 kg m^2, m g r 0.716 N m, dt 1 ms); a finer control period needs more steps."""
    mgr = 0.73 * 9.81 * 0.10
    for K_imp, N in [(0.0, 18), (3.5, 19), (5.0, 20), (8.5, 21), (10.0, 21), (20.0, 23)]:
        assert _rule(K_imp, mgr=mgr) == N
        assert EnergyTank.horizon_steps(K_imp, DT, J, mgr) == N, f"K_imp {K_imp}: not the documented {N} steps"
    assert EnergyTank.horizon_steps(3.5, DT / 2, J, mgr) == _rule(3.5, mgr=mgr, dt=DT / 2) == 38


def test_an_empty_tank_passes_no_residual_and_no_negative_one():
    guard = EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02,
                       initial=0.0, efficiency=0.0)
    assert guard(0.0, 1.0) == 0.0 and guard.history().scale[0] == 0.0


def test_a_deficit_between_whole_damper_steps_is_drained_exactly():
    """The impact to 2 rad/s leaves 10.1 - 4.2 = 5.9 mJ of deficit; at 0.4 W that is 14 full
    damper steps and one of beta = -T / (v^2 dt) = 0.075 N m s/rad, after which the tank is
    at 0 (not left at -0.3 mJ)."""
    guard = _struck_guard()
    g, T = _struck(guard, V=2.0)
    D = _deficit(V=2.0)
    k0 = int(np.argmin(T))
    assert T.min() == pytest.approx(-D, abs=1e-12) and D == pytest.approx(5.9e-3, rel=1e-9)
    assert np.all(g[k0:k0 + 14] == pytest.approx(-0.1 * 2.0, rel=1e-12))
    assert g[k0 + 14] == pytest.approx(-0.075 * 2.0, rel=1e-6), "the last damper step is not the remainder"
    assert -np.sum(g[k0:k0 + 60] * 2.0 * DT) == pytest.approx(D, abs=1e-12)
    assert T[k0 + 15:].min() > -1e-12, f"{T[k0 + 15:].min() * 1e3:.4f} mJ left undrained"


def test_a_storage_gain_the_port_did_not_pay_for_is_a_debt_not_a_withdrawal():
    """The load speeds up from 1 to 2 rad/s with no port torque seen (11.7 mJ of kinetic
    energy from nowhere the sensors saw): the tank is not debited but carries the debt
    (EnergyTank.debt = 1/2 J (2^2 - 1^2)), and of the 39.8 mJ that 0.1 N m of friction then
    dissipates at 2 rad/s over 199 steps only eta x (39.8 - 11.7) mJ is credited (exact sensors)."""
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.0, capacity=1.0,
                       initial=0.5, efficiency=0.9, gain_error=0.0, bias=0.0)
    theta, tau_prev = 0.0, 0.0
    debt = 0.5 * J * (2.0 ** 2 - 1.0 ** 2)
    for k in range(301):
        v = 1.0 + min(k, 100) / 100.0
        friction = 0.1 if k > 100 else 0.0
        guard.observe_port(friction, 0.0, tau_prev)
        tau_prev = friction
        guard(theta, v)
        theta += v * DT
        if k == 101:  # the encoder's step velocity reaches 2 rad/s one sample after the estimate
            assert guard.debt == pytest.approx(debt, rel=1e-9)
    T = guard.history().tank
    assert np.all(T[:101] == 0.5), "the debt was withdrawn from the tank"
    assert guard.debt == pytest.approx(0.0, abs=1e-15)  # repaid
    assert T[-1] - 0.5 == pytest.approx(0.9 * (0.1 * 2.0 * DT * 199 - debt), abs=1e-9)


def test_a_loop_lag_is_a_debt_against_credit_not_a_withdrawal():
    """A probe holds the load at 1 rad/s (tau_ext = friction - tau_s); one step of 5 N m loop
    lag puts 5 mJ into the load that no command asked for.  The tank stays where it was
    (the old guard took it to -5 mJ) and carries the 5 mJ as a debt: of the 30 mJ that
    0.1 N m of friction then dissipates over 300 steps, eta x (30 - 5) mJ is credited."""
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.0, capacity=1.0,
                       initial=0.5, efficiency=0.9, gain_error=0.0, bias=0.0)
    tau_s_prev = f_prev = 0.0
    for k in range(401):
        f = 0.1 if k >= 100 else 0.0
        # the command is 0 throughout (no residual); the loop delivers 5 N m over step 10 -> 11
        guard.observe_port(tau_s_prev, f_prev - tau_s_prev, 0.0)
        tau_des = guard(V * k * DT, V)
        assert tau_des == 0.0
        tau_s_prev, f_prev = (5.0 if k == 10 else 0.0), f
        if k == 50:
            assert guard.debt == pytest.approx(5.0 * V * DT, rel=1e-9)
    T = guard.history().tank
    assert np.all(T[:151] == 0.5), f"the lag was withdrawn: tank {T.min():.4f} J"  # 50 friction steps repay it
    assert T[-1] - 0.5 == pytest.approx(0.9 * (0.1 * V * DT * 300 - 5.0 * V * DT), abs=1e-9)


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
                                    dict(load_inertia=0.0), dict(load_inertia=-0.5), dict(mgr=-0.5), dict(mgr=-1e-9),
                                    dict(bias=-0.01), dict(gain_error=1.0), dict(gain_error=-0.1)])
def test_the_tank_refuses_each_bad_setting_alone(kwargs):
    """(The sensor bound's two conditions, ``0 <= gain_error < 1 and bias >= 0``, each alone:
    kills their ``and`` made ``or``, seed-2 sample of 2026-12-24.)"""
    from controllers.errors import GainError
    args = dict(dt=DT, load_inertia=J, mgr=0.0) | kwargs
    with pytest.raises(GainError):
        EnergyTank(ViscousOvercompensation(0.4), **args)


def test_the_tank_accepts_settings_at_their_boundaries():
    EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, max_damping=0.0)
    EnergyTank(ViscousOvercompensation(0.4), dt=0.5, load_inertia=0.5, mgr=0.5)


def test_a_payload_change_while_moving_under_gravity_credits_only_the_friction():
    """From 0.5 rad at 1 rad/s with 0.1 N m of friction for 0.5 s, the payload's m g r halving
    (0.7 -> 0.35 N m) halfway: the tank gains eta x 50 mJ (exact sensors), as without the
    change; a storage re-expressed with the wrong sign of gravity would be a 27 mJ debt."""
    values, plant = _switching_plant(J, 0.7)
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.7, capacity=1.0,
                       initial=0.5, efficiency=0.9, plant=plant, gain_error=0.0, bias=0.0)
    T = _moving_under_gravity(guard, mgr=0.7, theta0=0.5, v=1.0, friction=0.1, steps=501,
                              plant_change=(250, lambda: values.update(mgr=0.35)), mgr_after=0.35)
    assert T[-1] - 0.5 == pytest.approx(0.9 * 0.1 * 0.5, abs=3e-4), f"credited {T[-1] - 0.5:.6f} J of 0.045 J"


def test_the_drain_rate_is_max_damping_times_speed_squared_at_2_rad_s():
    """At 2 rad/s the damper takes 0.1 x 4 = 0.4 W: the 5.9 mJ deficit of the impact to
    2 rad/s takes ceil(14.75) = 15 steps (with the speed entering as 1, not squared, 30)."""
    guard = _struck_guard()
    g, T = _struck(guard, V=2.0)
    k0 = int(np.argmin(T))
    assert T.min() == pytest.approx(-_deficit(V=2.0), abs=1e-12)
    assert np.all(g[k0:k0 + 14] == pytest.approx(-0.1 * 2.0))  # beta = max_damping, torque -beta v
    assert int(np.count_nonzero(T[k0:] < -1e-12)) == math.ceil(_deficit(V=2.0) / (0.1 * 2.0 ** 2 * DT))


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


# ------------------------------------------------ tool survivors (tools/mutants.py)
def _credit_by_definition(theta, tau_ext, tau_des, v0, *, J_, mgr, eta, gw, gb, dt):
    """The robust credit C_k of the module docstring, eq. (2), by its definition, O(n^2):
    C_k = max(C_{k-1}, min over j < k and s1, s2 of C_j + eta (A_s(k) - A_s(j))), with
    A_s = P - s1 gw W - s2 gb (theta - theta_0), P and W from eq. (1) (encoder velocity, the
    mean of the end velocities over a step, held torques), C_0 = 0 and A_s(0) = 0."""
    n = len(theta)
    v = np.empty(n)
    v[0] = v0
    v[1:] = np.diff(theta) / dt
    H = 0.5 * J_ * v * v + mgr * (1 - np.cos(theta))
    P, W, C = np.zeros(n), np.zeros(n), np.zeros(n)
    A = np.zeros((n, 4))
    signs = [(s1, s2) for s1 in (1, -1) for s2 in (1, -1)]
    for k in range(1, n):
        ds = 0.5 * (v[k - 1] + v[k]) * dt
        P[k] = P[k - 1] + (tau_des[k] + tau_ext[k]) * ds - (H[k] - H[k - 1])
        W[k] = W[k - 1] + tau_ext[k] * ds
        A[k] = [P[k] - s1 * gw * W[k] - s2 * gb * (theta[k] - theta[0]) for s1, s2 in signs]
        cap = min(C[j] + eta * (A[k, i] - A[j, i]) for j in range(k) for i in range(4))
        C[k] = max(C[k - 1], cap)
    return C


def _planted_port_run(case):
    rng = np.random.default_rng(19)
    n = 250
    t = DT * np.arange(n)
    if case == "reversals":  # contact of both signs, motion both ways, a command paying for it
        theta = 0.3 * np.sin(2 * np.pi * 1.5 * t) + 0.05 * np.sin(2 * np.pi * 7 * t)
        tau_ext = 0.3 * np.sin(2 * np.pi * 2.3 * t + 1.0) + 0.02 * rng.standard_normal(n)
        tau_des = 0.5 * np.gradient(theta, DT) + 0.05 * rng.standard_normal(n)  # pushing against friction
        return theta, tau_ext, tau_des, 0.3 * 2 * np.pi * 1.5 + 0.05 * 2 * np.pi * 7
    # "debt first": moving at 1 rad/s from rest (the first step's kinetic energy is a debt, A < 0),
    # contact along the motion (W > 0) or against it (W < 0), the command paying for the rest:
    # each of the four (direction, sign of W) makes a different sign choice s the least at the start
    d, c = {"down, along": (-1, 1), "down, against": (-1, -1), "up, along": (1, 1), "up, against": (1, -1)}[case]
    return d * t, np.full(n, 0.2 * d * c), np.full(n, 0.6 * d), 0.0


@pytest.mark.parametrize("case", ["reversals", "down, along", "down, against", "up, along", "up, against"])
def test_the_robust_credit_is_its_definition_over_every_earlier_interval(case):
    """Kills slips in ``_credit``'s O(1) running minima (the four sign choices' terms, their
    initial values at the start, the minimum's update): on planted runs the tank (zero
    residual, so T = T_0 + C) follows the credit's definition, a minimum over every earlier
    sample and all four sign choices (eq. (2))."""
    ge, b, eta = 0.1, 0.02, 0.9
    theta, tau_ext, tau_des, v0 = _planted_port_run(case)
    guard = EnergyTank(ViscousOvercompensation(0.0), dt=DT, load_inertia=J, mgr=0.7, capacity=10.0, initial=1.0,
                       efficiency=eta, gain_error=ge, bias=b)
    for k in range(len(theta)):
        guard.observe_port(0.0, tau_ext[k], tau_des[k])
        guard(theta[k], v0 if k == 0 else (theta[k] - theta[k - 1]) / DT)
    C = _credit_by_definition(theta, tau_ext, tau_des, v0, J_=J, mgr=0.7, eta=eta, gw=ge / (1 - ge), gb=b / (1 - ge),
                              dt=DT)
    assert C[-1] > 0.01  # the run earns credit
    assert np.allclose(guard.history().tank, 1.0 + C, rtol=0, atol=1e-12)
