"""testbed.run against its documented contract on planted cases (issue 22, tools/mutants.py on
testbed/loop.py).  Each test names the defects it kills."""
import math

import numpy as np
import pytest

from testbed import HandEpisode, HandPerturbation, MalletThrow, PhysicsError, ProbeDrive, Wall, run


def test_tau_ext_is_the_rigs_weighted_sum_of_the_sensor_readings(rig):
    """Kills a `*` made `/` on a tau_ext term's coefficient in the loop's inlined sum: on the
    default model the torque term's coefficient is exactly 1 (x / 1 = x * 1), so the planted
    terms here have coefficients -0.3 and 1000 (the torque reading is about 2e-7 N m); the
    loop's last tau_ext is the rig's documented sum over the state it leaves."""
    (a0, c0), (a1, c1) = rig.tau_ext_terms
    rig.tau_ext_terms = ((a0, -0.3), (a1, 1000.0))
    hand = HandPerturbation((HandEpisode(0.0, 1.0, 0.4, "step"),))
    tr = run(rig, lambda t, th, thd: -2.0 * th, 0.05, hand=hand)
    sd = rig.data.sensordata
    assert abs(sd[a0]) > 1e-3 and abs(1000.0 * sd[a1]) > 1e-5  # both readings count
    assert tr.tau_ext[-1] == pytest.approx(-0.3 * sd[a0] + 1000.0 * sd[a1], rel=1e-12, abs=1e-12)


def test_a_warning_late_in_a_long_run_names_the_last_seconds_window(rig):
    """Kills the end-of-run warning window's start `(n - per_second) * dt` made `/ dt`: a
    runaway velocity after the last once-a-second check (t > 1 s of 1.5 s) is reported between
    t = 0.500 and 1.500 s."""
    def ctrl(t, th, thd):
        if 1.2 <= t < 1.2005:  # a runaway state: MuJoCo warns and resets it (the log stays finite)
            rig.data.qvel[:] = 1e11
        return 0.0
    with pytest.raises(PhysicsError, match=r"between t = 0\.500 and 1\.500 s"):
        run(rig, ctrl, 1.5)


def test_the_mallet_flies_for_exactly_its_flight(rig):
    """Kills the park test `t >= park_at` made `>`: a throw at 0.25 s with a 0.125 s flight (both
    exact in binary, as is 375 x 0.001 s) is in flight during control steps 250-374 and parked
    from step 375 (MalletThrow: "parked out of reach again flight s later")."""
    tr = run(rig, lambda t, th, thd: -2.0 * th, 0.5, mallet=(MalletThrow(0.25, 1.0, flight=0.125),))
    flying = np.flatnonzero(np.isfinite(tr.mallet_pos[:, 0]))
    assert flying[0] == 250 and flying[-1] == 374 and len(flying) == 125


def test_the_probe_starts_on_its_first_target(rig):
    """Kills the probe placed at the start on another entry of its schedule (theta[0] made
    theta[1]): the coupling starts unstretched, so the first port reading the controller gets
    (the initial mj_forward's tau_ext) is the pad's weight alone, as without a probe."""
    seen = []

    class Probe:
        def observe_port(self, tau_meas, tau_ext, tau_des):
            seen.append(tau_ext)

        def __call__(self, t, th, thd):
            return 0.0
    theta = np.full(20, 0.0)
    theta[1:] = 0.3  # a far second target: a stretched coupling would pull hard
    run(rig, Probe(), 0.01, probe=ProbeDrive(theta))
    free = []
    Probe.observe_port = lambda self, a, b, c: free.append(b)
    run(rig, Probe(), 0.002)
    assert seen[0] == pytest.approx(free[0], abs=1e-3)


def test_a_wall_that_appears_inside_the_load_has_no_speed_then(rig):
    """Kills the wall's speed where it (re)appears set to 1 rad/s instead of 0 (Wall.torque's
    law, which the loop inlines): a wall that appears 0.1 rad inside the load at rest pushes
    k 0.1 exactly at that step, and the loop's tau_wall is Wall.torque at every step."""
    th = np.full(60, np.nan)
    th[20:] = -0.1  # side +1, at -0.1 rad: the load (at 0) is 0.1 rad into it when it appears
    wall = Wall(th, np.ones(60), k=200.0, b=0.5)
    tr = run(rig, lambda t, a, b: 0.0, 0.06, wall=wall)
    expected = np.array([wall.torque(i, a, b, rig.dt) for i, (a, b) in enumerate(zip(tr.theta, tr.theta_dot))])
    assert np.allclose(tr.tau_wall, expected, rtol=0, atol=1e-12)
    assert tr.tau_wall[20] == pytest.approx(-200.0 * (tr.theta[20] + 0.1), rel=1e-3)


def test_the_measured_spring_torque_is_the_two_quantised_encoders():
    """Kills the motor encoder's rounding floor(x + 0.5) made floor(x + 1.5) or floor(x - 0.5)
    (a one-count bias, k_s x 6 mrad at 10 bits): tau_meas is k_s (quantise(theta_motor) -
    quantise(theta)) with SensorModel.quantise, and theta_meas is quantise(theta), at every step."""
    from testbed import Rig, RigConfig, SensorModel
    sensors = SensorModel(encoder_bits=10, tau_noise=0.0)
    rig = Rig(config=RigConfig(sensors=sensors))
    hand = HandPerturbation((HandEpisode(0.0, 0.1, 0.5, "step"),))
    tr = run(rig, lambda t, th, thd: -2.0 * th, 0.1, hand=hand)
    assert np.ptp(tr.theta) > 5 * sensors.encoder_step  # it moved over several counts
    assert np.array_equal(tr.theta_meas, sensors.quantise(tr.theta))
    expected = rig.k_spring * (sensors.quantise(tr.theta_motor) - sensors.quantise(tr.theta))
    assert np.allclose(tr.tau_meas, expected, rtol=0, atol=1e-9)
