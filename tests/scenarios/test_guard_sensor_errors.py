"""The energy-tank guard under its stated sensor-error bound (issue 19): contact and spring
sensors read (1 + g) tau + b with |g| <= 10 %, |b| <= 0.02 N m.  Judged on the true port
energy and the true storage S + T, computed here from the rig's state (not the guard's
books, not controllers.passivity)."""
import numpy as np
import pytest

from controllers import CoulombOvercompensation, EnergyTank
from scenarios.protocols.impedance import DESIGN_INERTIA, DESIGN_MGR, TANK_CAPACITY, TANK_EFFICIENCY, impedance
from scenarios.protocols.passivity import TOL, wall_schedule

K_IMP, B_IMP, C = 3.5, 0.1, 0.5  # the audit: a 0.5 N m Coulomb residual in the tank


@pytest.fixture(scope="module")
def rig():
    from testbed import Rig

    return Rig()


def _guard(rig, *, contact=(1.0, 0.0), spring=(1.0, 0.0), **kw):
    """The tank around coulomb-overcomp (c 0.5 N m) whose sensors read gain x tau + bias."""
    g = EnergyTank(CoulombOvercompensation(DESIGN_MGR, C), dt=rig.dt, load_inertia=DESIGN_INERTIA, mgr=DESIGN_MGR,
                   capacity=TANK_CAPACITY, efficiency=TANK_EFFICIENCY, **kw)
    observe = g.observe_port
    (ge, be), (gs, bs) = contact, spring
    g.observe_port = lambda tau_s, tau_ext, tau_des: observe(gs * tau_s + bs, ge * tau_ext + be, tau_des)
    return g


def _true_violation(rig, traj, tank) -> float:
    """Largest rise of S + T over any interval beyond the port work (J): S the load's true
    kinetic and gravity energy, the virtual spring and the gravity term's potential; the
    port work tau_ext (held over each step) times the true displacement."""
    th, thd = traj.theta, traj.theta_dot
    S = (0.5 * rig.actuator_inertia[1, 1] * thd ** 2 + rig.mgr * (1 - np.cos(th)) + 0.5 * K_IMP * th ** 2
         - DESIGN_MGR * (1 - np.cos(th)) + tank)
    E = np.concatenate([[0.0], np.cumsum(traj.tau_ext[:-1] * np.diff(th))])
    m = S - E
    return float(np.max(m - np.minimum.accumulate(m)))


def _probe(rig, ff):
    """60 s driven stiffness probe sweeping +-1.2 rad at 0.2 rad/s."""
    from testbed import ProbeDrive, run

    probe = ProbeDrive.sweep((0.0, 1.2, -1.2, 1.2, -1.2, 1.2, 0.0), 0.2, rig.dt, ramp=0.3)
    return run(rig, impedance(rig, K_IMP, B_IMP, 0.0, ff), len(probe.theta) * rig.dt, seed=0, probe=probe)


def _walls(rig, ff):
    """5 wall cycles (push to +1 rad, release, push to -1 rad, release)."""
    from testbed import run

    w = wall_schedule(rig)
    w = w + w + w + w + w
    return run(rig, impedance(rig, K_IMP, B_IMP, 0.0, ff), len(w.theta) * rig.dt, seed=0, wall=w)


ERRORS = [dict(contact=(0.9, 0.0)), dict(contact=(1.1, 0.0)), dict(contact=(1.0, 0.02)), dict(contact=(1.0, -0.02)),
          dict(spring=(0.9, 0.0)), dict(spring=(1.1, 0.0)), dict(spring=(1.0, 0.02)), dict(spring=(1.0, -0.02)),
          dict(contact=(1.1, 0.02), spring=(0.9, -0.02)), dict(contact=(0.9, -0.02), spring=(1.1, 0.02))]


@pytest.mark.parametrize("error", ERRORS, ids=[str(e) for e in ERRORS])
@pytest.mark.parametrize("protocol", [_probe, _walls], ids=["probe", "walls"])
def test_the_guard_stays_passive_within_its_sensor_error_bound(rig, error, protocol):
    ff = _guard(rig, **error)
    traj = protocol(rig, ff)
    h = ff.history()
    assert _true_violation(rig, traj, h.tank) <= TOL
    assert h.tank.min() >= -TOL
    assert h.scale.mean() > 0.02  # and some of the residual does get through


def test_a_guard_that_trusts_its_contact_sensor_is_caught():
    """The planted case: the same guard with the error bound set to zero, its contact sensor
    reading 10 % high, injects energy on the probe (the stored spring energy's 10 %)."""
    from testbed import Rig

    rig = Rig()
    ff = _guard(rig, contact=(1.1, 0.0), gain_error=0.0, bias=0.0)
    traj = _probe(rig, ff)
    assert _true_violation(rig, traj, ff.history().tank) > 5 * TOL
    exact = _guard(rig, gain_error=0.0, bias=0.0)  # and with exact sensors it is passive
    traj = _probe(rig, exact)
    assert _true_violation(rig, traj, exact.history().tank) <= TOL


def test_the_robust_credit_keeps_gp_sgn_transparent_in_zero_impedance(reproduced):
    """gp-sgn+tank under the stated bound (EnergyTank's default) renders zero impedance with
    <= 0.05 N m RMS (issue 19; 0.044 on the full run's model), where the position-only gp
    is above 0.1: the bound costs transparency, not all of it."""
    from learning import load_model
    from scenarios.protocols.impedance import make_feedforward_for
    from scenarios.protocols.zero_impedance import simulate_zero_impedance
    from testbed import Rig

    from controllers import rms_over

    out, summaries = reproduced
    rig = Rig()
    gp = load_model(out / "classify" / "model_sgn.npz")
    ff = EnergyTank(make_feedforward_for("gp-sgn", {"gp-sgn": (gp, None)}), dt=rig.dt, load_inertia=DESIGN_INERTIA,
                    mgr=DESIGN_MGR, capacity=TANK_CAPACITY, efficiency=TANK_EFFICIENCY)
    assert (ff.gain_error, ff.bias) == (0.1, 0.02)
    traj, mask, _ = simulate_zero_impedance(rig, ff)
    assert rms_over(traj.tau_ext, mask) <= 0.05
    assert summaries["zero-impedance"]["feedforward"]["gp"]["rms_interaction_torque"] > 0.1
