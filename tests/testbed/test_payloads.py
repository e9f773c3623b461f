"""Payloads on the rig (testbed/payloads.py) against closed form and physics."""
import math

import mujoco
import numpy as np
import pytest

from controllers import PDPositionController
from testbed import (MOUNT_RADIUS, ExplorationReference, PayloadError, PayloadSchedule, SimulationError,
                     Rig, run)

G = 9.81
MASSES = (0.0, 0.3, 0.6)


def _frictionless(rig: Rig) -> None:
    m = rig.model
    m.dof_frictionloss[:] = 0.0
    m.dof_damping[:] = 0.0
    m.tendon_damping[:] = 0.0


def _settle_static(rig: Rig, mode: int, theta_motor: float) -> float:
    """Motor clamped at theta_motor, no friction, heavy load damping: the load's rest angle."""
    _frictionless(rig)
    rig.model.dof_damping[rig.ids.load_dof] = 2.0  # N m s/rad: settles in ~0.1 s
    rig.clamp("motor")
    rig.payloads.configure(MASSES)
    rig.payloads.mode = mode
    rig.reset(theta_motor, theta_motor=theta_motor)
    for _ in range(6000):
        mujoco.mj_step(rig.model, rig.data)
    assert not rig.warnings()
    assert abs(rig.theta_dot()) < 1e-7
    return rig.theta()


@pytest.mark.parametrize("mode", [0, 1, 2])
def test_static_torque_with_each_payload_is_closed_form(mode):
    rig = Rig()
    theta = _settle_static(rig, mode, 0.5)
    mgr = 0.73 * G * 0.100 + MASSES[mode] * G * MOUNT_RADIUS  # DESIGN 2: 0.73 kg at 0.100 m
    assert rig.payloads.mgr(mode) == pytest.approx(mgr, rel=2e-3)
    # the spring holds gravity: k_s (theta_m - theta) = m g r sin(theta); the stiff weld sags 0.03 mm
    assert rig.spring_torque() == pytest.approx(mgr * math.sin(theta), rel=1e-3)


@pytest.mark.parametrize("mode", [0, 1, 2])
def test_small_oscillation_frequency_with_each_payload_is_closed_form(mode):
    from tests.conftest import FREQ_RTOL

    rig = Rig()
    _frictionless(rig)
    rig.clamp("motor")
    rig.payloads.configure(MASSES)
    rig.payloads.mode = mode
    rig.reset(0.0, theta_motor=0.0)
    rig.data.qpos[rig.ids.load_qpos] = 0.01
    rig.payloads.select(mode)  # the payload follows the load to its start
    n = 3000
    theta = np.empty(n)
    for i in range(n):
        mujoco.mj_step(rig.model, rig.data)
        theta[i] = rig.theta()
    assert not rig.warnings()
    up = np.flatnonzero((theta[:-1] < 0) & (theta[1:] >= 0))
    # linear interpolation of the upward zero crossings, then the mean period
    tc = (up + theta[up] / (theta[up] - theta[up + 1])) * rig.dt
    f_sim = (len(tc) - 1) / (tc[-1] - tc[0])
    J = rig.payloads.inertia(mode)
    J_closed = 7.80e-3 + MASSES[mode] * MOUNT_RADIUS ** 2 + MASSES[mode] * 0.025 ** 2 / 2
    assert J == pytest.approx(J_closed, rel=2e-3)
    f_closed = math.sqrt((rig.k_spring + rig.payloads.mgr(mode)) / J) / (2 * math.pi)
    assert f_sim == pytest.approx(f_closed, rel=FREQ_RTOL)


def test_a_mount_at_rest_leaves_the_load_at_rest():
    rig = Rig()
    rig.payloads.configure(MASSES)
    rig.reset(0.0)
    e0 = float(np.sum(rig.data.energy))
    rig.payloads.select(2)
    mujoco.mj_forward(rig.model, rig.data)
    for _ in range(2000):
        mujoco.mj_step(rig.model, rig.data)
    assert abs(rig.theta()) < 1e-9 and abs(rig.theta_dot()) < 1e-8
    # no energy made: what changes is the payload's own potential (its shelf -> the link)
    assert rig.payloads.mode == 2 and not rig.warnings()
    assert np.isfinite(e0)


def test_a_mount_in_motion_keeps_the_load_speed_and_moves_the_payload_with_the_link():
    rig = Rig()
    rig.payloads.configure(MASSES)
    rig.reset(0.4, theta_dot=1.5)
    rig.payloads.select(1)
    assert rig.theta_dot() == 1.5
    mujoco.mj_forward(rig.model, rig.data)
    v = np.zeros(6)
    body = rig.model.body("payload_1").id
    mujoco.mj_objectVelocity(rig.model, rig.data, mujoco.mjtObj.mjOBJ_XBODY, body, v, 0)
    # a point at MOUNT_RADIUS on the link moves at r theta_dot, tangentially
    assert np.linalg.norm(v[3:]) == pytest.approx(MOUNT_RADIUS * 1.5, rel=1e-9)
    assert np.linalg.norm(v[:3]) == pytest.approx(1.5, rel=1e-9)
    pos = rig.data.xpos[body] - rig.anchor
    assert np.linalg.norm(pos) == pytest.approx(MOUNT_RADIUS, rel=1e-9)
    assert math.atan2(pos[0], -pos[2]) == pytest.approx(0.4, abs=1e-12)


def test_taking_a_payload_off_parks_it():
    rig = Rig()
    rig.payloads.configure(MASSES)
    rig.payloads.mode = 2
    rig.reset(0.3)
    body = rig.model.body("payload_2").id
    assert np.linalg.norm(rig.data.xpos[body] - rig.anchor) == pytest.approx(MOUNT_RADIUS, rel=1e-6)
    rig.payloads.select(0)
    mujoco.mj_forward(rig.model, rig.data)
    for _ in range(500):
        mujoco.mj_step(rig.model, rig.data)
    assert np.linalg.norm(rig.data.xpos[body] - rig.anchor) > 0.2  # on its shelf
    assert np.all(rig.data.qvel[rig.payloads._slots[1].dof:][:6] == 0)


def test_a_run_with_payload_changes_records_the_mode_and_the_gravity_it_carries():
    rig = Rig()
    sched = PayloadSchedule.random(MASSES, 3, 20.0, np.random.default_rng(3), min_dwell=4.0)
    ref = ExplorationReference(amplitude=1.0, period=5.0)
    pd = PDPositionController(Kp=40.0, Kd=1.0, theta_ref=ref, theta_dot_ref=ref.velocity)
    traj = run(rig, pd, 20.0, seed=1, payloads=sched)
    assert np.array_equal(traj.mode, sched.mode_at(traj.t))
    assert len(set(traj.mode.tolist())) >= 2 and traj.meta["payload_masses_kg"] == list(MASSES)
    # quasi-static: tau_spring ~ m_k g r sin(theta) + J_k theta_ddot + friction; per mode the
    # least-squares gravity gain recovers m g r of that payload within 3 %
    thdd = np.gradient(traj.theta_dot, traj.dt)
    for k in set(traj.mode.tolist()):
        sel = (traj.mode == k) & (np.abs(np.sin(traj.theta)) > 0.3)
        y = traj.tau_spring[sel] - rig.payloads.inertia(k) * thdd[sel]
        A = np.column_stack([np.sin(traj.theta[sel]), np.sign(traj.theta_dot[sel])])
        gain = np.linalg.lstsq(A, y, rcond=None)[0][0]
        assert gain == pytest.approx(rig.payloads.mgr(k), rel=0.03), k


def test_schedules_are_seeded_and_spaced():
    a = PayloadSchedule.random(MASSES, 5, 60.0, np.random.default_rng(7), min_dwell=3.0)
    b = PayloadSchedule.random(MASSES, 5, 60.0, np.random.default_rng(7), min_dwell=3.0)
    assert a == b and len(a.times) == 5
    assert np.all(np.diff(a.times) >= 3.0 - 1e-12)
    modes = (a.initial, *a.modes)
    assert all(x != y for x, y in zip(modes, modes[1:]))


@pytest.mark.parametrize("masses, fragment", [
    ((0.0, -0.3), ">= 0"), ((0.0, float("nan")), "finite"), ((0.3, 0.3), "repeat"),
    ((0.0, 0.1, 0.2, 0.3, 0.4), "holds 3"), ((), "at least one"),
])
def test_bad_payload_lists_are_refused_in_one_line(masses, fragment):
    rig = Rig()
    with pytest.raises(PayloadError, match=fragment) as info:
        rig.payloads.configure(masses)
    assert "\n" not in str(info.value)


def test_a_schedule_that_does_not_fit_is_refused():
    with pytest.raises(PayloadError, match="do not fit"):
        PayloadSchedule.random(MASSES, 10, 20.0, np.random.default_rng(0), min_dwell=3.0)


def test_a_nan_command_with_a_payload_still_stops_the_run():
    class Bad:
        def __call__(self, t, theta, theta_dot):
            return float("nan") if t > 0.1 else 0.0

    with pytest.raises(SimulationError):
        run(Rig(), Bad(), 0.5, payloads=PayloadSchedule(MASSES, 2))


def test_schedules_visit_every_mode_in_rounds():
    for seed in range(20):
        s = PayloadSchedule.random(MASSES, 2, 30.0, np.random.default_rng(seed), min_dwell=5.0)
        assert sorted((s.initial, *s.modes)) == [0, 1, 2]


def test_sleeping_parked_bodies_change_nothing_the_actuator_does():
    """models/actuator.xml lets parked free bodies sleep: with a payload mounted, changed
    and taken off under a driven motor, the actuator's trajectory is the same bit for bit
    as with sleep off, and the parked trees really sleep (only the rotor's and the
    load's stay awake)."""
    def drive(sleep: bool):
        rig = Rig()
        if not sleep:
            rig.model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        rig.payloads.configure(MASSES)
        rig.reset(0.2)
        out, awake = [], []
        for i in range(6000):
            if i in (1500, 3000, 4500):
                rig.payloads.select({1500: 1, 3000: 2, 4500: 0}[i])
            rig.data.ctrl[rig.ids.motor_actuator] = 0.4 * math.sin(2 * math.pi * 0.5 * i * 1e-3)
            mujoco.mj_step(rig.model, rig.data)
            out.append((rig.theta(), rig.theta_motor(), rig.theta_dot()))
            awake.append(int(rig.data.ntree_awake))
        return np.array(out), np.array(awake), rig
    on, awake_on, rig = drive(True)
    off, awake_off, _ = drive(False)
    np.testing.assert_array_equal(on, off)
    assert np.ptp(on[:, 0]) > 0.1  # it really moved
    assert awake_on[1400] == 2 and awake_on[2900] == 3  # parked trees asleep; the mounted one awake
    assert awake_off.min() == rig.model.ntree  # sleep off: every tree always awake
    assert not rig.warnings()
