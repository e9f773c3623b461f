"""A lab's own field through the Python API (issue 19): a restoring field -2 theta seen 50 ms
late, as a FieldFeedforward, judged by the passivity verdict's runs and guarded by the
energy tank, whole or as the residual of its declared undelayed form."""
import numpy as np
import pytest

from controllers import DelayedField, EnergyTank, FieldFeedforward
from scenarios.protocols.impedance import DESIGN_INERTIA, DESIGN_MGR, TANK_CAPACITY, TANK_EFFICIENCY
from scenarios.protocols.passivity import TOL, simulate_passivity, ring_down, wall_schedule


@pytest.fixture(scope="module")
def rig():
    from testbed import Rig

    return Rig()


def _field(rig, declared: bool):
    delayed = DelayedField(lambda th: -2.0 * th, delay=0.05, dt=rig.dt)
    if not declared:
        return delayed  # a bare callable: the tank takes all of it as residual
    return FieldFeedforward(delayed, name="delayed-spring", position_part=lambda th: -2.0 * th,
                            potential=lambda th: np.asarray(th) ** 2)


def _tank(rig, ff):
    return EnergyTank(ff, dt=rig.dt, load_inertia=DESIGN_INERTIA, mgr=DESIGN_MGR, capacity=TANK_CAPACITY,
                      efficiency=TANK_EFFICIENCY)


def _after_release(pr):
    tr = pr.traj
    late = tr.t > tr.t[np.flatnonzero(tr.tau_wall != 0)[-1]] + 1.0
    return float(np.sqrt(np.mean(tr.theta_dot[late] ** 2)))


def test_the_delayed_field_unguarded_is_caught_by_the_wall_run(rig):
    """At B_imp 0 (K_imp 3.5) the field is active (the grid's physics check: every
    ring-down keeps ringing): the wall run finds it from rest (19.8 J) and it rings at
    22.6 rad/s after the release.  At the default B_imp 0.1 the same field is passive on
    this rig through the plant's losses (the grid's delayed-field cell 3.5 / 0.1, whose
    physics does not depend on booking the delay line), and the wall run from rest
    says so, though the load still rings at about 2 rad/s a second after the release."""
    w = wall_schedule(rig)
    pr = simulate_passivity(rig, _field(rig, True), len(w.theta) * rig.dt, wall=w, B_imp=0.0)
    assert not pr.energy.interval.passive and pr.energy.interval.max_violation > 10 * TOL
    assert _after_release(pr) > 10.0
    pr = simulate_passivity(rig, _field(rig, True), len(w.theta) * rig.dt, wall=w)
    assert pr.energy.interval.passive and _after_release(pr) > 1.0


@pytest.mark.parametrize("declared", [True, False], ids=["residual of -2 theta", "all residual"])
def test_the_delayed_field_guarded_is_passive(rig, declared):
    w = wall_schedule(rig)
    pr = simulate_passivity(rig, _tank(rig, _field(rig, declared)), len(w.theta) * rig.dt, wall=w)
    assert pr.energy.interval.passive and pr.energy.strict.passive
    assert pr.tank.tank.min() >= -TOL and _after_release(pr) < 0.05
    pr, v = ring_down(rig, _tank(rig, _field(rig, declared)), 0.2, 0.0)
    assert v.passive and v.decayed
