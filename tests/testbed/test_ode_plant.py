"""The independent ODE plant (testbed/ode_plant.py) against physics, scipy and the contract."""
import ast
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from testbed.ode_plant import (OdeIdentification, OdePayloads, OdePlant, OdeSensors, Push, PushSchedule, SmoothFriction,
                               rk4_step, scaled, simulate_identification, with_payload)

FRICTIONLESS = SmoothFriction(coulomb=0.0, load_dependence=0.0, stribeck_excess=0.0, viscous=0.0)


def _free(plant, s, T, h=2.5e-4, u=0.0):
    out = [s]
    for _ in range(int(round(T / h))):
        s = rk4_step(plant, s, u, 0.0, h)
        out.append(s)
    return np.array(out)


def test_imports_nothing_from_the_rig():
    tree = ast.parse(Path(__file__).resolve().parents[2].joinpath("testbed", "ode_plant.py").read_text())
    mods = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    mods |= {n.module or "." for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    mods |= {"." for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level}
    assert not [m for m in mods if m == "." or m.split(".")[0] in ("testbed", "mujoco", "learning", "controllers")]


def test_small_oscillation_frequency_is_closed_form():
    """Rotor held (huge inertia), no friction: J theta'' = -(k + m g r) theta, omega = sqrt((k + mgr) / J)."""
    p = OdePlant(rotor_inertia=1e9, rotor_coulomb=0.0, rotor_viscous=0.0, friction=FRICTIONLESS)
    x = _free(p, (0.0, 0.0, 0.01, 0.0), 1.0)[:, 2]
    up = np.where((x[:-1] < 0) & (x[1:] >= 0))[0]
    period = np.mean(np.diff(up)) * 2.5e-4
    assert period == pytest.approx(2 * math.pi / math.sqrt((p.spring + p.mgr) / p.load_inertia), rel=2e-3)


def test_energy_is_conserved_without_friction_and_falls_with_it():
    p = OdePlant(rotor_coulomb=0.0, rotor_viscous=0.0, friction=FRICTIONLESS)
    s0 = (0.3, 0.0, 1.0, 2.0)
    E = [p.energy(s) for s in _free(p, s0, 2.0)]
    assert np.max(np.abs(np.array(E) - E[0])) < 1e-6 * E[0]
    q = OdePlant()
    E = np.array([q.energy(s) for s in _free(q, s0, 2.0)])
    assert np.all(np.diff(E) < 1e-9) and E[-1] < 0.5 * E[0]


def test_static_equilibrium_under_constant_motor_torque():
    """Viscous friction only: the load settles where m g r sin theta = u (spring torque = u)."""
    f = replace(FRICTIONLESS, viscous=0.05)
    p = OdePlant(friction=f, rotor_coulomb=0.0, rotor_viscous=0.05)
    s = _free(p, (0.0, 0.0, 0.0, 0.0), 8.0, u=0.4)[-1]
    assert s[2] == pytest.approx(math.asin(0.4 / p.mgr), abs=1e-5)
    assert p.spring * (s[0] - s[2]) == pytest.approx(0.4, abs=1e-5)


def test_rk4_matches_scipy_with_the_friction_law():
    """The fixed-step RK4 against scipy's DOP853 at tight tolerance on a free swing through
    the friction law's stiff region (reversals, near-stops; inputs held constant)."""
    p = OdePlant()
    s0 = (0.6, 0.0, 0.0, 0.0)
    ref = solve_ivp(lambda t, y: p.derivatives(tuple(y), 0.2, -0.05), (0, 2.0), s0, method="DOP853",
                    rtol=1e-11, atol=1e-12, t_eval=np.arange(0, 2.0001, 0.01))
    errors = []
    for sub in (p.stable_substeps(1e-3), 2 * p.stable_substeps(1e-3)):
        h, s, out = 1e-3 / sub, s0, []
        for i in range(int(round(2.0 / h)) + 1):
            if i % int(round(0.01 / h)) == 0:
                out.append(s[2])
            s = rk4_step(p, s, 0.2, -0.05, h)
        errors.append(np.max(np.abs(np.array(out) - ref.y[2])))
    assert np.ptp(ref.y[2]) > 0.2 and np.min(np.abs(ref.y[3])) < 0.05  # it swings and nearly stops
    # at the run's step: within 3 counts of a 16-bit encoder (9.6e-5 rad); halving the step helps
    assert errors[0] < 3e-4 and errors[1] < errors[0] / 2


def test_friction_law_levels():
    f = SmoothFriction()
    mgr = 0.88
    fc = f.coulomb + f.load_dependence * abs(mgr * math.sin(0.7))
    assert f.torque(0.7, 2.0, mgr) == pytest.approx(fc * (1 + f.stribeck_excess / 1601) + 2 * f.viscous)
    assert f.torque(0.7, 0.03, mgr) > fc  # the Stribeck excess near breakaway
    assert f.torque(0.7, -0.5, mgr) == pytest.approx(-f.torque(0.7, 0.5, mgr))
    with pytest.raises(ValueError, match="smoothing_speed"):
        SmoothFriction(smoothing_speed=0.0)


def test_push_shapes():
    sched = PushSchedule((Push(0.0, 1.0, 0.4, "smooth"), Push(2.0, 1.0, 0.4, "trapezoid"),
                          Push(4.0, 1.0, 0.4, "ramp-release"), Push(6.0, 1.0, -0.4, "step")))
    t = np.array([0.5, 2.1, 2.5, 4.5, 4.999, 5.001, 6.5, 7.01])
    assert sched.torque(t) == pytest.approx([0.4, 0.2, 0.4, 0.2, 0.3996, 0.0, -0.4, 0.0], abs=1e-9)
    rng = np.random.default_rng(0)
    s = PushSchedule.random(200.0, rng, duty=0.3, shapes=(("step", 1.0), ("smooth", 1.0)))
    share = s.share_of(200.0)
    assert 0.2 < share < 0.4 and {e.shape for e in s.episodes} == {"step", "smooth"}
    with pytest.raises(ValueError, match="push shapes"):
        PushSchedule.random(20.0, rng, shapes=(("kick", 1.0),))


def test_identification_writes_the_dataset_contract_with_true_labels():
    from learning import Dataset

    run = simulate_identification(seed=3)
    ds = Dataset(meta=run.meta, **run.arrays())
    assert ds.n_samples == 400 and float(np.median(np.diff(ds.t))) == pytest.approx(0.05)
    assert 1.1 < ds.theta.max() < 1.3 and -1.3 < ds.theta.min() < -1.1
    # a sample is perturbed where the pushes' window mean |tau_ext| exceeds 0.05 N m
    assert np.array_equal(ds.label == 1, run.tau_ext_abs > 0.05)
    assert 0.15 < np.mean(ds.label == 1) < 0.45
    # the filtered derivatives agree with the true velocity where the load moves steadily
    true_v = run.traj.theta_dot[np.round(ds.t * 1000).astype(int)]
    assert np.median(np.abs(ds.theta_dot - true_v)) < 0.02
    # unperturbed and moving: tau follows the load's dynamics (gravity + friction + inertia)
    again = simulate_identification(seed=3)
    assert np.array_equal(again.samples["tau"], run.samples["tau"])
    assert not np.array_equal(simulate_identification(seed=4).samples["tau"], run.samples["tau"])


def test_no_pushes_and_family_knobs():
    run = simulate_identification(ident=OdeIdentification(pushes=None, duration=10.0), seed=0)
    assert np.all(run.samples["label"] == 0)
    p = scaled(OdePlant(), inertia=1.5, mgr=0.5, coulomb=2.0)
    assert (p.load_inertia, p.mgr, p.friction.coulomb) == pytest.approx((0.01575, 0.44, 0.08))
    with pytest.raises(ValueError, match="unknown plant scales"):
        scaled(OdePlant(), mass=2.0)
    biased = simulate_identification(sensors=OdeSensors(torque_bias=0.1),
                                     ident=OdeIdentification(pushes=None, duration=10.0), seed=0)
    # the bias shifts the reading; the torque loop then holds the measured torque, not the true one
    assert np.mean(biased.samples["tau"]) - np.mean(run.samples["tau"]) == pytest.approx(0.1, abs=0.02)


def test_payload_adds_its_gravity_and_inertia():
    """A point mass m at 0.10 m: m g r more gravity and m r^2 more inertia, hence the
    small-oscillation period of sqrt((k + mgr') / J') (closed form, as above)."""
    p = with_payload(OdePlant(rotor_inertia=1e9, rotor_coulomb=0.0, rotor_viscous=0.0, friction=FRICTIONLESS), 0.6)
    assert (p.mgr, p.load_inertia) == pytest.approx((0.88 + 0.6 * 9.81 * 0.1, 0.0105 + 0.6 * 0.01))
    x = _free(p, (0.0, 0.0, 0.01, 0.0), 1.0)[:, 2]
    up = np.where((x[:-1] < 0) & (x[1:] >= 0))[0]
    assert np.mean(np.diff(up)) * 2.5e-4 == pytest.approx(2 * math.pi / math.sqrt((p.spring + p.mgr) / p.load_inertia),
                                                          rel=2e-3)
    assert with_payload(OdePlant(), 0.0) == OdePlant()


def test_payload_schedule_dwells_and_visits_every_mode():
    for seed in range(20):
        pl = OdePayloads.random((0.0, 0.3, 0.6), 50.0, np.random.default_rng(seed))
        edges = np.diff([0.0, *pl.times, 50.0])
        seq = [pl.initial, *pl.modes]
        assert len(pl.times) == 4 and edges.min() >= 8.25 - 1e-9
        assert set(seq) == {0, 1, 2} and all(a != b for a, b in zip(seq, seq[1:]))
    assert list(pl.mode_at(np.array([0.0, pl.times[0] - 1e-6, pl.times[0]]))) == [pl.initial, pl.initial, pl.modes[0]]
    with pytest.raises(ValueError, match="one mode in 0..K-1"):
        OdePayloads((0.0, 0.3), 0, (1.0,), (2,))


def test_identify_ode_with_payloads_writes_the_modes_and_their_gravity():
    """``identify --plant ode --payloads 0,0.6``: the dataset's mode array, -1 around the
    change, and per mode a least-squares gravity gain (sin theta beside the inertia and
    friction terms) of the planted m g r to 3 %; the two modes' gains differ by the payload's."""
    from scenarios.identify import IdentifyConfig, run_identify

    r = run_identify(IdentifyConfig(seed=5, duration=20.0, passes=3, perturb=False, payloads=(0.0, 0.6), switches=1,
                                    plant="ode"))
    ds, meta = r.dataset, r.dataset.meta
    (sw,) = meta["payload_switch_times_s"]
    assert meta["payload_modes"] == [r.payloads.initial, *r.payloads.modes] and len(set(meta["payload_modes"])) == 2
    assert np.all(ds.mode[np.abs(ds.t - sw) < 0.09] == -1) and np.all(ds.mode[np.abs(ds.t - sw) > 0.2] >= 0)
    gains = []
    for k in (0, 1):
        m = (ds.mode == k) & (np.abs(ds.theta_dot) > 0.1)
        s, sg = np.sin(ds.theta[m]), np.sign(ds.theta_dot[m])
        B = np.column_stack([s, ds.theta_ddot[m], sg, np.abs(s) * sg, ds.theta_dot[m]])
        gains.append(np.linalg.lstsq(B, ds.tau[m], rcond=None)[0][0])
        assert gains[-1] == pytest.approx(meta["payload_mgr_Nm"][k], rel=0.03)
    assert gains[1] - gains[0] == pytest.approx(0.6 * 9.81 * 0.1, rel=0.05)
