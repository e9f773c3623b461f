"""The model against closed form: frequencies, deflection, energy, friction, sensors, gravity."""
import math

import mujoco
import numpy as np
import pytest

from testbed import HandEpisode, HandPerturbation, MalletThrow, Rig, run
from tests.conftest import FREQ_RTOL
from tests.testbed.conftest import dominant_frequency, free_oscillation, frictionless


def test_reference_numbers(rig):
    # docs/design.md section 2: 0.73 kg, COM 0.10 m, inertia about 7.8e-3, k_s 30, contact 0.12 m
    assert rig.load_mass == pytest.approx(0.73, rel=1e-9)
    assert rig.mgr == pytest.approx(0.73 * 9.81 * 0.10, rel=1e-4)
    assert rig.load_inertia == pytest.approx(7.8e-3, rel=0.01)
    assert rig.k_spring == 30.0
    assert rig.contact_radius == pytest.approx(0.12, rel=1e-9)


@pytest.mark.parametrize("theta", [-1.4, -0.7, 0.0, 0.3, 1.1, 1.5])
def test_gravity_torque_matches_mgr_sin(rig, theta):
    m, d, ids = rig.model, rig.data, rig.ids
    rig.reset(theta, theta)  # spring relaxed; bias force at rest is gravity alone
    mujoco.mj_forward(m, d)
    gravity_on_load = -d.qfrc_bias[ids.load_dof]
    assert gravity_on_load == pytest.approx(-0.73 * 9.81 * 0.10 * math.sin(theta), abs=2e-4)
    assert rig.gravity_torque(theta) == pytest.approx(gravity_on_load, abs=1e-9)


def test_small_oscillation_motor_locked(rig):
    """Load on the spring against a clamped rotor: omega^2 = (k_s + m g r) / J."""
    frictionless(rig)
    rig.clamp("motor")
    t, th, _, _ = free_oscillation(rig, 0.02, 0.0, 3.0)
    f_expected = math.sqrt((rig.k_spring + rig.mgr) / rig.load_inertia) / (2 * math.pi)
    assert dominant_frequency(t, th) == pytest.approx(f_expected, rel=FREQ_RTOL)


def test_small_oscillation_two_mass_with_spring(rig):
    """Free rotor + spring + load: the non-zero mode of the 2x2 M^-1 K eigenproblem."""
    frictionless(rig)
    Jm = float(rig.model.dof_armature[rig.ids.motor_dof]) + 1e-6
    Jl, k, g = rig.load_inertia, rig.k_spring, rig.mgr
    M = np.diag([Jm, Jl])
    K = np.array([[k, -k], [-k, k + g]])
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    # excite the high (spring) mode: amplitudes from its eigenvector
    vals, vecs = np.linalg.eig(np.linalg.solve(M, K))
    v = vecs[:, np.argmax(vals.real)].real
    v = 0.02 * v / np.max(np.abs(v))
    t, th, thm, _ = free_oscillation(rig, v[1], v[0], 3.0)
    f_expected = math.sqrt(w2[1]) / (2 * math.pi)
    assert dominant_frequency(t, thm - th) == pytest.approx(f_expected, rel=FREQ_RTOL)


def test_static_spring_deflection(rig):
    """Load clamped, constant motor torque: deflection = torque / k_s."""
    frictionless(rig)
    rig.model.dof_damping[rig.ids.motor_dof] = 0.5  # settle quickly; no effect on the equilibrium
    rig.clamp("load")
    m, d = rig.model, rig.data
    rig.reset(0.0, 0.0)
    d.ctrl[rig.ids.motor_actuator] = 1.5
    for _ in range(3000):
        mujoco.mj_step(m, d)
    assert rig.theta_motor() - rig.theta() == pytest.approx(1.5 / rig.k_spring, rel=1e-4)
    assert rig.spring_torque() == pytest.approx(1.5, rel=1e-4)


def test_energy_conserved_without_friction_and_damping(rig):
    frictionless(rig)
    t, th, thm, e = free_oscillation(rig, 0.8, 0.5, 5.0, integrator=mujoco.mjtIntegrator.mjINT_RK4)
    assert np.ptp(th) > 1.0  # it really swung
    assert np.max(np.abs(e - e[0])) < 1e-4 * abs(e[0])


def _push(rig, amplitude, duration=2.0):
    """Spring disconnected, rotor clamped: the load alone under gravity, rig friction and a hand."""
    rig.model.tendon_stiffness[rig.ids.spring_tendon] = 0.0
    rig.model.tendon_damping[rig.ids.spring_tendon] = 0.0
    rig.clamp("motor")
    hand = HandPerturbation((HandEpisode(0.1, duration, amplitude),))
    return run(rig, lambda t, th, thd: 0.0, duration, hand=hand)


def test_friction_holds_below_breakaway(rig):
    # at theta = 0, f_c = 0.05 N m and the static level is 1.3 f_c = 0.065 N m
    tr = _push(rig, 0.06)
    assert np.max(np.abs(tr.theta)) < 2e-4


def test_friction_slides_above_breakaway(rig):
    tr = _push(rig, 0.09)
    assert tr.theta[-1] > 0.02
    # it comes to rest (sticks again) inside the dry-friction band around the
    # gravity balance: |push - m g r sin theta| <= static level
    th = tr.theta[-1]
    assert abs(tr.theta_dot[-1]) < 1e-3
    assert abs(0.09 - rig.mgr * math.sin(th)) <= rig.config.friction.level(th, 0.0) + 1e-3


def test_force_sensor_reads_the_applied_push(rig):
    tr = _push(rig, 0.3)
    on = tr.tau_hand != 0
    # the 1 g pad's own weight and inertia are the only difference
    assert np.max(np.abs(tr.tau_ext[on] - tr.tau_hand[on])) < 2e-3
    assert np.max(np.abs(tr.tau_ext[~on])) < 2e-3


def test_mallet_impulse_between_inelastic_and_elastic(rig):
    """A 1.9 m/s strike on the clamped load: torque impulse / r is in [m v, 2 m v]."""
    rig.clamp("load")
    v = 1.9
    tr = run(rig, lambda t, th, thd: 0.0, 0.5, mallet=(MalletThrow(0.1, v, side=1.0),))
    impulse = np.sum(tr.tau_ext) * tr.dt / rig.contact_radius
    m_mallet = float(rig.model.body_subtreemass[rig.ids.mallet_body])
    assert m_mallet == pytest.approx(0.2)
    assert m_mallet * v * 0.99 < impulse < 2 * m_mallet * v * 1.01
    assert np.any(np.isfinite(tr.mallet_pos[:, 0]))


def test_random_excitation_no_warnings_no_nan():
    rig = Rig()
    rng = np.random.default_rng(3)
    knots = rng.uniform(-4, 4, 60)
    tk = np.linspace(0, 6, 60)
    hand = HandPerturbation.random(6.0, rng)
    strikes = (MalletThrow(2.0, 2.5, 1.0), MalletThrow(4.0, 3.0, -1.0))
    tr = run(rig, lambda t, th, thd: float(np.interp(t, tk, knots)), 6.0, hand=hand, mallet=strikes)
    assert tr.meta["warnings"] == {}
    for name in ("theta", "theta_motor", "tau_ext", "u", "theta_motor_dot"):
        assert np.all(np.isfinite(getattr(tr, name)))
    assert np.max(np.abs(tr.theta)) > 0.5  # the excitation really moved it
    assert np.max(np.abs(tr.theta)) < 1.8  # the joint limits held


def test_actuator_energy_equals_mujoco_energy(rig):
    """The rig's energy bookkeeping (used by the passivity storage) against MuJoCo's own."""
    m, d = rig.model, rig.data
    for theta, theta_m, v, vm in ((0.4, 0.5, 1.3, -2.0), (-1.1, -1.0, -0.4, 0.7)):
        rig.reset(theta, theta_m)
        d.qvel[rig.ids.load_dof], d.qvel[rig.ids.motor_dof] = v, vm
        mujoco.mj_forward(m, d)
        e_mj = d.energy[0] + d.energy[1]
        rig.reset(0.0, 0.0)
        mujoco.mj_forward(m, d)
        e0 = d.energy[0] + d.energy[1]  # reference: the parked mallet's constant potential
        assert rig.actuator_energy(theta, v, theta_m, vm) == pytest.approx(e_mj - e0, abs=1e-9)
        # the storage leaves out exactly the SEA's internal energy: rotor motion, spring
        internal = 0.5 * rig.actuator_inertia[0, 0] * vm ** 2 + 0.5 * rig.k_spring * (theta_m - theta) ** 2
        assert rig.storage_energy(theta, v) == pytest.approx(e_mj - e0 - internal, abs=1e-9)


def test_loop_applies_the_friction_law(rig):
    """The 1 kHz loop inlines LoadFriction.level; it must be the same law at every step."""
    hand = HandPerturbation.random(3.0, np.random.default_rng(2))
    tr = run(rig, lambda t, th, thd: 2.0 * (0.8 * math.sin(2 * t) - th), 3.0, hand=hand)
    law = rig.config.friction
    expected = np.array([law.level(a, b) for a, b in zip(tr.theta, tr.theta_dot)])
    assert np.allclose(tr.friction_level, expected, rtol=1e-12, atol=0)
    assert np.ptp(tr.friction_level) > 0.05  # it really varied with position and speed


def test_loop_applies_the_wall_law_and_the_sensor_sees_it(rig):
    """The loop inlines Wall.torque; the same law at every step (including where a second
    push begins), and the contact-site sensor measures it as tau_ext."""
    from testbed import Wall

    wall = (Wall.push_and_release(rig.dt, side=-1.0, start=-0.1, depth=0.6, speed=0.5, after=0.8)
            + Wall.push_and_release(rig.dt, side=1.0, start=0.1, depth=-0.6, speed=0.5, after=0.8))
    ctrl = lambda t, th, thd: -3.5 * th - 0.1 * thd  # noqa: E731
    tr = run(rig, ctrl, len(wall.theta) * rig.dt, wall=wall)
    expected = np.array([wall.torque(i, a, b, rig.dt) for i, (a, b) in enumerate(zip(tr.theta, tr.theta_dot))])
    assert np.allclose(tr.tau_wall, expected, rtol=0, atol=1e-12)
    assert tr.tau_wall.min() < -1.5 and tr.tau_wall.max() > 1.5  # both pushes happened, each way
    assert np.max(np.abs(tr.theta)) > 0.55
    contact = np.abs(tr.tau_wall) > 0.2
    assert np.allclose(tr.tau_ext[contact], tr.tau_wall[contact], atol=5e-3)  # the pad's weight


def test_run_starts_at_the_given_speed(rig):
    tr = run(rig, lambda t, th, thd: 0.0, 0.01, theta_init=0.3, theta_dot_init=-1.2)
    assert tr.theta[0] == pytest.approx(0.3) and tr.theta_dot[0] == pytest.approx(-1.2)
    assert tr.theta_motor_dot[0] == pytest.approx(-1.2)  # the motor turns with the load
