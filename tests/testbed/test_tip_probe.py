"""The tip probe on the arm (testbed.TipProbe; docs/arm.md section 9) and the there-and-back
identification path (testbed.exploration.ThereAndBack).

Oracles: the probe's schedule by construction (points, speed); static equilibrium of the
held arm, friction off: tau_ext = -(tau_g + tau_spring) per joint, tau_g from the arm's
closed form (tests/testbed/arm2_closed_form.py: dV_g/dq, minus gravity's torque), tau_spring
the logged spring torque."""
import math

import numpy as np
import pytest

from testbed import ARM2_MODEL_PATH, LoadFriction, ProbeDrive, Rig, RigConfig, TipProbe, run
from testbed.exploration import PathReference, ThereAndBack
from tests.testbed.arm2_closed_form import params_from_model

OFF = LoadFriction(c0=1e-9, c1=0.0, static_ratio=1.0)  # dry friction off (c0 must be > 0)


def _tip(q1, q2):
    return np.array([0.2 * math.sin(q1) + 0.15 * math.sin(q1 + q2), -0.2 * math.cos(q1) - 0.15 * math.cos(q1 + q2)])


def test_through_visits_the_points_at_the_speed():
    pts = [(0.0, -0.3), (0.1, -0.3), (0.1, -0.25)]
    p = TipProbe.through(pts, 0.05, 1e-3, ramp=0.2, dwell=0.3)
    np.testing.assert_allclose(p.position[0], pts[0])
    np.testing.assert_allclose(p.position[-1], pts[-1], atol=1e-12)
    assert np.min(np.linalg.norm(p.position - np.array(pts[1]), axis=1)) < 1e-12
    speed = np.linalg.norm(np.diff(p.position, axis=0), axis=1) / 1e-3
    np.testing.assert_allclose(speed[p.cruise[1:] & p.cruise[:-1]], 0.05, rtol=1e-9)
    assert not p.position.flags.writeable
    with pytest.raises(ValueError, match="coincide"):
        TipProbe.through([(0, 0), (0, 0)], 0.05, 1e-3)
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        TipProbe(np.zeros((5, 3)))


def test_the_held_arm_balances_gravity_spring_and_probe():
    """Friction off, no command: the probe holds the tip at a pose; after 1.5 s the
    per-joint external torque is what static equilibrium asks, to the pad's 1 g."""
    rig = Rig(ARM2_MODEL_PATH, RigConfig(friction=OFF))
    q_hold = np.array([0.6, -1.0])
    probe = TipProbe(np.tile(_tip(*q_hold), (2000, 1)))
    traj = run(rig, lambda t, th, thd: np.zeros(2), 2.0, seed=4, theta_init=q_hold + [0.05, -0.05], probe=probe)
    end = traj.t > 1.5
    np.testing.assert_allclose(traj.theta[end], np.tile(q_hold, (end.sum(), 1)), atol=2e-3)
    P = params_from_model(rig.model)
    tau_g = -np.array([P.gravity_torque(*q)[[1, 3]] for q in traj.theta[end]])  # gravity's own
    balance = traj.tau_ext[end] + tau_g + traj.tau_spring[end]
    assert np.max(np.abs(balance)) < 5e-3  # N m; the probe carries 0.6-0.9 N m at the shoulder
    assert np.min(np.abs(traj.tau_ext[end][:, 0])) > 0.3
    assert np.all(np.isnan(traj.probe_theta))


def test_the_tip_follows_a_moving_probe():
    rig = Rig(ARM2_MODEL_PATH)
    a, b = _tip(0.3, -0.8), _tip(1.1, -0.8)
    probe = TipProbe.through([a, b], 0.05, rig.dt)
    traj = run(rig, lambda t, th, thd: np.zeros(2), len(probe) * rig.dt, seed=4, theta_init=[0.3, -0.8], probe=probe)
    tips = np.array([_tip(*q) for q in traj.theta])
    assert np.max(np.linalg.norm(tips - probe.position, axis=1)) < 2e-3  # m: the 0.005 s coupling's lag
    np.testing.assert_allclose(tips[-1], b, atol=1e-3)


def test_the_arm_refuses_the_angle_probe():
    rig = Rig(ARM2_MODEL_PATH)
    with pytest.raises(ValueError, match="TipProbe"):
        run(rig, lambda t, th, thd: np.zeros(2), 0.01, probe=ProbeDrive(np.zeros(10)))
    with pytest.raises(ValueError, match="probe trajectory has 5 steps"):
        run(rig, lambda t, th, thd: np.zeros(2), 0.01, probe=TipProbe(np.tile(_tip(0, -1), (5, 1))))


def test_there_and_back_retraces_the_path():
    ref = ThereAndBack(PathReference.covering(2), 10.0)
    for s in (0.0, 0.37, 4.2, 10.0):
        np.testing.assert_allclose(ref(10.0 + s), ref(10.0 - s), atol=1e-15)
        np.testing.assert_allclose(ref.velocity(10.0 + s + 1e-12), -ref.velocity(10.0 - s), atol=1e-9)
    np.testing.assert_allclose(ref(20.0), np.zeros(2), atol=1e-15)
    with pytest.raises(ValueError, match="turn"):
        ThereAndBack(PathReference.covering(2), 0.0)
