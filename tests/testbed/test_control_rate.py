"""A control period that is a whole multiple of the physics step (run's control_dt)."""
import math

import numpy as np
import pytest

from testbed import (
    HandEpisode,
    HandPerturbation,
    LoadFriction,
    Rig,
    RigConfig,
    TorqueLoopGains,
    run,
)
from testbed.loop import compute_n_steps
from tests.conftest import FREQ_RTOL
from tests.testbed.conftest import dominant_frequency, frictionless


def _open_loop_rig():
    """Zero torque-loop gains: u = tau_des, so a zero controller leaves the motor free and
    the command does not depend on the sensors (or on the control rate)."""
    return Rig(config=RigConfig(friction=LoadFriction(c0=1e-12, c1=0.0),
                                torque_loop=TorqueLoopGains(Kp=0.0, Kd=0.0)))


def test_500_hz_control_is_the_1_khz_physics_sampled():
    """Same plant steps, same state: the 2 ms run is the 1 ms run at every second step,
    bit for bit (friction and hand follow each physics step in both)."""
    hand = HandPerturbation((HandEpisode(0.2, 0.6, 0.4),))
    runs = {}
    for control_dt in (None, 0.002):
        rig = _open_loop_rig()
        runs[control_dt] = run(rig, lambda t, th, thd: 0.0, 1.0, theta_init=0.3, theta_dot_init=0.5,
                               hand=hand, control_dt=control_dt)
    fast, slow = runs[None], runs[0.002]
    assert fast.dt == 0.001 and slow.dt == 0.002 and slow.meta["physics_dt"] == 0.001
    assert len(slow) == 500 and np.allclose(np.diff(slow.t), 0.002, rtol=0, atol=1e-15)
    for name in ("theta", "theta_dot", "theta_motor", "theta_motor_dot", "friction_level", "tau_hand"):
        assert np.array_equal(getattr(slow, name), getattr(fast, name)[::2]), name
    # tau_ext is the mean over the control step's physics steps
    assert np.array_equal(slow.tau_ext, (fast.tau_ext[::2] + fast.tau_ext[1::2]) / 2)
    assert np.ptp(slow.theta) > 0.1 and np.max(np.abs(slow.tau_hand)) == pytest.approx(0.4)


def test_500_hz_control_free_oscillation_matches_closed_form():
    """Frictionless, zero torque: the low mode of the 2x2 M^-1 K eigenproblem (rotor on the
    spring behind the pendulum load), seen through 500 Hz samples."""
    rig = frictionless(_open_loop_rig())
    tr = run(rig, lambda t, th, thd: 0.0, 4.0, theta_dot_init=0.05, control_dt=0.002)
    Jm = float(rig.model.dof_armature[rig.ids.motor_dof]) + 1e-6
    M = np.diag([Jm, rig.load_inertia])
    K = np.array([[rig.k_spring, -rig.k_spring], [-rig.k_spring, rig.k_spring + rig.mgr]])
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    assert len(tr) == 2000
    assert dominant_frequency(tr.t, tr.theta) == pytest.approx(math.sqrt(w2[0]) / (2 * math.pi), rel=FREQ_RTOL)
    # and nothing is lost or made: the actuator's energy stays where it started (to the
    # 1 ms implicitfast integration's 0.4 %)
    e = rig.actuator_energy(tr.theta, tr.theta_dot, tr.theta_motor, tr.theta_motor_dot)
    assert np.max(np.abs(e - e[0])) < 0.01 * e[0]


def test_controller_runs_at_the_control_rate(rig):
    calls = []

    def controller(t, th, thd):
        calls.append(t)
        return 0.0
    tr = run(rig, controller, 0.3, control_dt=0.003)
    assert len(calls) == len(tr) == 100
    assert np.allclose(np.diff(calls), 0.003, rtol=0, atol=1e-12)


@pytest.mark.parametrize("control_dt", [0.0015, 0.0005, 0.0020001])
def test_control_dt_not_a_multiple_raises_naming_both(rig, control_dt):
    with pytest.raises(ValueError, match=rf"control_dt = {control_dt!r} s is not a whole multiple of the "
                                         r"physics timestep 0\.001 s"):
        run(rig, lambda t, th, thd: 0.0, 0.1, control_dt=control_dt)


@pytest.mark.parametrize("control_dt", [0.0, -0.002, float("nan"), "2ms"])
def test_control_dt_must_be_a_positive_number(rig, control_dt):
    with pytest.raises(ValueError, match="control_dt must be a positive number of seconds"):
        run(rig, lambda t, th, thd: 0.0, 0.1, control_dt=control_dt)


def test_compute_n_steps_tolerance():
    assert compute_n_steps(0.001, 0.001) == 1
    assert compute_n_steps(0.003 * (1 + 1e-12), 0.001) == 3  # float noise is within 1e-9
    assert compute_n_steps(0.1, 0.001) == 100
    with pytest.raises(ValueError):
        compute_n_steps(0.003 * (1 + 1e-8), 0.001)


@pytest.mark.parametrize("control_dt", [None, 0.002])
def test_progress_reports_each_second_and_the_end(rig, control_dt):
    seen = []
    run(rig, lambda t, th, thd: 0.0, 2.5, progress=seen.append, control_dt=control_dt)
    assert seen == pytest.approx([0.0, 0.4, 0.8, 1.0])


def test_default_control_dt_is_the_model_timestep(rig):
    hand = HandPerturbation((HandEpisode(0.05, 0.2, 0.3),))
    ctrl = lambda t, th, thd: 2.0 * (0.3 - th) - 0.1 * thd
    a = run(rig, ctrl, 0.4, hand=hand, seed=1)
    b = run(rig, ctrl, 0.4, hand=hand, seed=1, control_dt=rig.dt)
    for name in ("theta", "tau_meas", "u", "tau_ext"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
