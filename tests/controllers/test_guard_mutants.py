"""The energy tank's passivity damper (Ryu and Hannaford 2002) drains a negative tank
(issue 22: the damper switched off survived, no test drove the tank below zero)."""
from __future__ import annotations

import numpy as np
import pytest

from controllers import EnergyTank, ViscousOvercompensation

DT, V, J = 1e-3, 1.0, 7.8e-3


def _constant_speed(guard, lag: np.ndarray):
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


def test_a_deficit_is_drained_by_the_damper_and_the_tank_refills_to_zero():
    """One step of 5 N m loop lag at 1 rad/s puts 5 mJ into the load that no tank
    held: T = -5 mJ.  The passivity damper beta <= max_damping = 0.1 N m s/rad then takes
    beta v^2 = 0.1 W out of the load until the deficit is paid: 5 mJ / 0.1 W = 50 steps.
    Without it the tank would stay at -5 mJ and the injected energy would stay in the loop."""
    guard = EnergyTank(ViscousOvercompensation(0.4), dt=DT, load_inertia=J, mgr=0.0, capacity=0.02,
                       initial=0.0, efficiency=0.0, max_damping=0.1)
    lag = np.zeros(200)
    lag[10] = 5.0
    g = _constant_speed(guard, lag)
    T = guard.history().tank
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
