"""The two-joint arm (models/arm2.xml on models/arm2_scene.xml, docs/arm.md) against
closed form: reference numbers, static torques and spring deflections, the small-oscillation
frequencies of the linearised four-coordinate system, energy, and zero MuJoCo warnings.

The closed form (tests/testbed/arm2_closed_form.py) is derived by hand from the model's
parameter arrays, never from MuJoCo's dynamics; mj_fullM and finite differences enter only
as a peer check beside it.
"""
import math
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from testbed import ARM2_MODEL_PATH, ModelError, Rig, compile_model
from tests.conftest import FREQ_RTOL
from tests.testbed.arm2_closed_form import M1, M2, Q1, Q2, params_from_model, payload_body

ARM_ALONE = ARM2_MODEL_PATH.parent / "arm2.xml"
JOINTS = ("motor_1_joint", "load_1_joint", "motor_2_joint", "load_2_joint")  # the order of x
G = 9.81


def _arm(path=ARM2_MODEL_PATH):
    m = compile_model(path)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    return m, d


def _adr(m):
    """qpos and dof addresses of the four coordinates x (hinges: one each)."""
    qpos = np.array([m.jnt_qposadr[m.joint(j).id] for j in JOINTS])
    dof = np.array([m.jnt_dofadr[m.joint(j).id] for j in JOINTS])
    return qpos, dof


def _warnings(d) -> dict:
    """MuJoCo's warnings so far: the rig's own readout (Rig.warnings, which the loop turns
    into PhysicsError), applied to bare MjData since the rig does not load the arm yet."""
    return Rig.warnings(SimpleNamespace(data=d))


def _frictionless(m):
    m.dof_frictionloss[:] = 0.0
    m.dof_damping[:] = 0.0
    m.tendon_damping[:] = 0.0


def _set(m, d, x, v=None):
    qa, da = _adr(m)
    d.qpos[qa] = x
    d.qvel[da] = 0.0 if v is None else v


def _mount(m, d, k):
    """Mount payload k at the tip flange moving with link 2 (weld on, gravcomp off)."""
    mujoco.mj_forward(m, d)
    b, s, link2 = m.body(f"payload_{k}").id, m.site("payload_mount").id, m.body("link_2").id
    j = m.joint(f"payload_{k}_joint")
    qa, da = int(j.qposadr[0]), int(j.dofadr[0])
    d.qpos[qa:qa + 3] = d.site_xpos[s]
    d.qpos[qa + 3:qa + 7] = d.xquat[link2]
    vel = np.zeros(6)  # (angular, linear) of the site, world orientation
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, s, vel, 0)
    d.qvel[da:da + 3] = vel[3:]
    d.qvel[da + 3:da + 6] = d.xmat[link2].reshape(3, 3).T @ vel[:3]  # free joint: body frame
    m.body_gravcomp[b] = 0.0
    d.eq_active[m.equality(f"payload_{k}_mount").id] = 1
    mujoco.mj_forward(m, d)


# ------------------------------------------------------------------ numbers
def test_reference_numbers():
    """docs/arm.md section 1, from the compiled model."""
    m, d = _arm()
    P = params_from_model(m)
    b = {x.name: x for x in P.bodies}
    assert b["link_1"].mass == 0.73  # the paper's load (Sec. VII)
    assert -b["link_1"].r[1] == pytest.approx(0.100)
    assert b["link_1"].mass * 0.1 ** 2 + b["link_1"].inertia == pytest.approx(7.8e-3)  # DESIGN 2
    assert (b["link_2"].mass, -b["link_2"].r[1], -P.elbow[1]) == pytest.approx((0.40, 0.075, 0.20))
    assert b["link_2"].inertia == pytest.approx(0.40 * 0.15 ** 2 / 12)  # uniform bar of 0.15 m
    assert b["rotor_1"].mass == b["rotor_2"].mass == 0.05
    assert P.armature == (0.005, 0.0, 0.005, 0.0) and P.k == (30.0, 30.0)
    _, da = _adr(m)
    assert list(m.dof_frictionloss[da]) == [0.10, 0.05, 0.10, 0.05]
    assert list(m.dof_damping[da]) == [0.05, 0.01, 0.05, 0.01]
    for j in ("load_1_joint", "load_2_joint"):
        assert m.jnt_limited[m.joint(j).id] and tuple(m.jnt_range[m.joint(j).id]) == (-1.75, 1.75)
    assert [tuple(m.actuator_ctrlrange[m.actuator(a).id]) for a in ("motor_1", "motor_2")] == [(-5, 5)] * 2
    assert [float(m.body_mass[m.body(f"payload_{k}").id]) for k in (1, 2, 3)] == [0.1, 0.2, 0.3]
    mujoco.mj_forward(m, d)
    assert d.site("contact").xpos == pytest.approx((0, 0, -0.35))  # the tip, hanging
    assert d.site("payload_mount").xpos == pytest.approx((0, 0.035, -0.35))
    # home: the four hinges at 0, the rest (payloads, mallet) padded from qpos0
    assert np.array_equal(m.key("home").qpos, m.qpos0)


def test_the_arm_file_alone_is_the_robot_and_the_scene_adds_the_bench():
    m = compile_model(ARM_ALONE)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "mallet") < 0
    assert m.nq == 4 + 3 * 7  # four hinges and three parked payloads
    s, d = _arm()
    assert s.nq == m.nq + 7 and s.body("probe").mocapid[0] >= 0  # the mallet's free joint
    mujoco.mj_forward(s, d)
    # the probe starts on the pad (the connect's anchor is taken from there), inactive
    probe = s.equality("probe_coupling").id
    assert s.eq_type[probe] == mujoco.mjtEq.mjEQ_CONNECT and not s.eq_active0[probe]
    assert d.body("probe").xpos == pytest.approx(d.body("pad").xpos, abs=1e-12)
    # the mallet and the parked payloads wait out of the arm's reach (0.35 m + pad)
    for body in ("mallet", "payload_1", "payload_2", "payload_3"):
        assert np.linalg.norm(d.body(body).xpos) > 0.5


def test_compile_model_errors_are_one_line(tmp_path):
    with pytest.raises(ModelError, match="model file not found"):
        compile_model(tmp_path / "arm3.xml")
    bad = tmp_path / "arm2.xml"
    bad.write_text(ARM_ALONE.read_text().replace('joint="load_2_joint" coef="-1"', 'joint="wrist_joint" coef="-1"'))
    with pytest.raises(ModelError, match=r"does not compile: .*wrist_joint") as err:
        compile_model(bad)
    assert "\n" not in str(err.value)


# --------------------------------------------------------------- statics
POSES = [(0.0, 0.0), (0.5, -0.3), (-1.2, 0.9), (1.5, 1.5), (-0.7, -1.6), (1.0, 0.0), (-1.5, 1.2)]


def test_mass_matrix_against_mujoco():
    """Peer check of the hand-derived M(q) (kinetic energy of every body) against mj_fullM."""
    m, d = _arm()
    P = params_from_model(m)
    _, da = _adr(m)
    for q1, q2 in POSES:
        _set(m, d, (0.3, q1, -0.2, q2))
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)  # mujoco 4: mjData.qM is gone
        assert full[np.ix_(da, da)] == pytest.approx(P.mass_matrix(q1, q2), rel=1e-12, abs=1e-15)


class _GravityFromSensors:
    """Gravity torque about each load joint (N m, positive = the joint's positive sense)
    from the sensors arm2.xml exposes for the friction law (docs/arm.md section 3):
    tau_g,k = a . ((c_k - o_k) x M_k g) + a . ((p - o_k) x m_p g), with c_k = link_k_com,
    o_k = axis_k_pos, p = payload_mount_pos, M_k link k's subtree mass, m_p the payload's."""

    def __init__(self, m):
        adr = lambda n: int(m.sensor_adr[m.sensor(n).id])  # noqa: E731
        self.com = [adr(f"link_{k}_com") for k in (1, 2)]
        self.axis = [adr(f"axis_{k}_pos") for k in (1, 2)]
        self.mount = adr("payload_mount_pos")
        self.mass = [float(m.body_subtreemass[m.body(f"link_{k}").id]) for k in (1, 2)]
        self.g = tuple(float(x) for x in m.opt.gravity)
        # the hinges' common axis (world: the bodies are unrotated, params_from_model checks)
        self.a = tuple(float(x) for x in m.jnt_axis[m.joint("load_1_joint").id])

    def _moment(self, r) -> float:
        """a . (r x g) (m^2/s^2), written out: np.cross costs 40 us a call."""
        (ax, ay, az), (rx, ry, rz), (gx, gy, gz) = self.a, r, self.g
        return ax * (ry * gz - rz * gy) + ay * (rz * gx - rx * gz) + az * (rx * gy - ry * gx)

    def __call__(self, d, payload_mass=0.0) -> np.ndarray:
        sd = d.sensordata
        p = sd[self.mount:self.mount + 3]
        out = np.empty(2)
        for i in (0, 1):
            c, o = sd[self.com[i]:self.com[i] + 3], sd[self.axis[i]:self.axis[i] + 3]
            out[i] = self.mass[i] * self._moment(c - o) + payload_mass * self._moment(p - o)
        return out


def _gravity_from_sensors(m, d, payload_mass=0.0):
    return _GravityFromSensors(m)(d, payload_mass)


@pytest.mark.parametrize("q1, q2", POSES)
def test_static_gravity_torques_in_closed_form(q1, q2):
    """At rest MuJoCo's bias force is gravity alone: -dV_g/dq of the hand-derived chain,
    in every pose (stable or not); the friction law's sensors give the same torques."""
    m, d = _arm()
    P = params_from_model(m)
    _set(m, d, (q1 + 0.1, q1, q2 - 0.1, q2))  # springs loaded: they must not enter the bias
    mujoco.mj_forward(m, d)
    _, da = _adr(m)
    closed = -P.gravity_torque(q1, q2)
    assert -d.qfrc_bias[da] == pytest.approx(closed, abs=1e-12)
    assert closed[[M1, M2]] == pytest.approx(0.0, abs=1e-15)  # rotors on their axes
    assert _gravity_from_sensors(m, d) == pytest.approx(closed[[Q1, Q2]], abs=1e-12)
    # the textbook terms: m g l sums for the elbow, everything distal for the shoulder
    s1, s12 = math.sin(q1), math.sin(q1 + q2)
    elbow = -(0.40 * 0.075 + 0.001 * 0.15) * G * s12
    shoulder = -(0.73 * 0.10 + 0.05 * 0.20 + 0.401 * 0.20) * G * s1 + elbow
    assert closed[[Q1, Q2]] == pytest.approx((shoulder, elbow), abs=1e-12)


def _settle_clamped(m, d, motors, seconds=3.0):
    """Rotors clamped at ``motors`` (rad; an overwhelming armature, as Rig.clamp), links
    released from there with the springs relaxed, frictionless, load damping 1.0 and
    0.2 N m s/rad (about critical): run to rest, return x."""
    qa, da = _adr(m)
    m.dof_armature[da[[M1, M2]]] = 1e9
    m.dof_damping[da[[Q1, Q2]]] = (1.0, 0.2)
    mujoco.mj_setConst(m, d)  # mujoco 4 caches the constant part of the mass matrix
    _set(m, d, (motors[0], motors[0], motors[1], motors[1]))
    for _ in range(int(seconds / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert not _warnings(d)
    assert np.max(np.abs(d.qvel[da])) < 1e-8
    return d.qpos[qa].copy()


def _predicted_rest(P, motors):
    """The closed-form rest pose: k_s (m_k - q_k) = G_k(q) for both links (scipy fsolve)."""
    k, motors = np.array(P.k), np.asarray(motors, float)
    return scipy.optimize.fsolve(lambda q: k * (motors - q) - P.gravity_torque(*q)[[Q1, Q2]],
                                 motors, xtol=1e-13)


#: rotor angles (rad): hanging, out, folded, and raised above the shoulder
CLAMPED = [(0.0, 0.0), (0.45, 0.32), (-0.6, 0.5), (1.0, -0.6), (1.6, 1.2)]


@pytest.mark.parametrize("motors", CLAMPED)
def test_spring_deflection_at_equilibrium(motors):
    """Rotors clamped, links at rest under gravity: each spring's torque k_s (m_k - q_k)
    holds the m g l terms it carries (closed form at the pose reached), and the pose is
    the closed-form rest pose."""
    m, d = _arm()
    _frictionless(m)
    P = params_from_model(m)
    x = _settle_clamped(m, d, motors)
    q = x[[Q1, Q2]]
    spring = np.array(P.k) * (x[[M1, M2]] - q)
    assert spring == pytest.approx(P.gravity_torque(*q)[[Q1, Q2]], rel=1e-8, abs=1e-10)
    # the clamp's 1e9 kg m^2 still turns by ~4e-9 rad in 3 s: predict from where it is
    assert q == pytest.approx(_predicted_rest(P, x[[M1, M2]]), abs=1e-9)


def _settle_driven(m, d, ctrl, x0, payload, seconds=8.0):
    """Rotors driven by constant torques ``ctrl`` (N m), payload mounted at x0,
    frictionless, damped about critically: run to rest, return x.  (A rotor clamped by
    a 1e9 armature leaves a mounted payload ringing on its weld on this arm.)"""
    qa, da = _adr(m)
    m.dof_damping[da] = (0.1, 0.2, 0.03, 0.03)
    _set(m, d, x0)
    _mount(m, d, payload)
    d.ctrl[:] = ctrl
    for _ in range(int(seconds / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert not _warnings(d)
    assert np.max(np.abs(d.qvel[da])) < 1e-7
    return d.qpos[qa].copy()


@pytest.mark.parametrize("k, pose", [(3, (0.5, 0.4)), (2, (-0.8, 0.2)), (1, (1.0, -0.5))])
def test_spring_deflection_with_a_mounted_payload(k, pose):
    """Payload k at the tip flange adds its m g l terms.  Spring torques set to the
    closed-form holding torques at ``pose``: the arm rests where gravity with the
    payload, in closed form, equals them, to 5e-4 (the stiff weld sags under 0.2 mm)."""
    m, d = _arm()
    _frictionless(m)
    P = params_from_model(m).with_body(payload_body(m, k))
    u = P.gravity_torque(*pose)[[Q1, Q2]]
    k_s = np.array(P.k)
    x = _settle_driven(m, d, u, (pose[0] + u[0] / k_s[0], pose[0], pose[1] + u[1] / k_s[1], pose[1]), k)
    q = x[[Q1, Q2]]
    sag = np.linalg.norm(d.body(f"payload_{k}").xipos - d.site("payload_mount").xpos)
    assert 0 < sag < 2e-4
    spring = k_s * (x[[M1, M2]] - q)
    assert spring == pytest.approx(P.gravity_torque(*q)[[Q1, Q2]], rel=5e-4)
    assert q == pytest.approx(pose, abs=1e-3)  # gravity stiffness alone holds the pose
    mp = float(m.body_mass[m.body(f"payload_{k}").id])
    mujoco.mj_forward(m, d)  # sensors of this state (mj_step leaves those of the step's start)
    assert _gravity_from_sensors(m, d, mp) == pytest.approx(-P.gravity_torque(*q)[[Q1, Q2]], abs=1e-12)


# --------------------------------------------------------- small oscillations
def _closed_form_modes(P):
    """Generalized eigenproblem K phi = omega^2 M phi about the hanging pose (x = 0)."""
    K = P.spring_stiffness() + P.gravity_hessian(0.0, 0.0)
    w2, phi = scipy.linalg.eigh(K, P.mass_matrix(0.0, 0.0))
    return np.sqrt(w2) / (2 * math.pi), phi


def _measured_frequency(mode_shape, M0, periods=8, max_steps=20000):
    """Free oscillation of one mode from rest (0.01 rad peak), frictionless, on the model's
    own integrator: the frequency (Hz) of its modal coordinate eta = phi' M0 x(t) over
    ``periods`` whole periods, from its upward zero crossings (linearly interpolated;
    eta swings about 0, the hanging pose, so no mean is taken out)."""
    m, d = _arm()
    _frictionless(m)
    qa, _ = _adr(m)
    _set(m, d, 0.01 * mode_shape / np.max(np.abs(mode_shape)))
    h, prev, ups = m.opt.timestep, mode_shape @ M0 @ d.qpos[qa], []
    for i in range(1, max_steps + 1):
        mujoco.mj_step(m, d)
        eta = mode_shape @ M0 @ d.qpos[qa]
        if prev < 0 <= eta:
            ups.append((i - 1 + prev / (prev - eta)) * h)
            if len(ups) > periods:
                break
        prev = eta
    assert not _warnings(d)
    assert len(ups) > periods, "the mode did not oscillate"
    return periods / (ups[-1] - ups[0])


@pytest.fixture(scope="module")
def modes():
    m, _ = _arm()
    P = params_from_model(m)
    f, phi = _closed_form_modes(P)
    M0 = P.mass_matrix(0.0, 0.0)
    measured = np.array([_measured_frequency(phi[:, i], M0) for i in range(4)])
    return SimpleNamespace(P=P, closed=f, phi=phi, measured=measured)


def test_small_oscillation_frequencies_in_closed_form(modes):
    """All four modes (two pendulum, two spring) within 0.5 % (FREQ_RTOL); what is left
    is the integrator's: semi-implicit Euler turns omega into (2/h) arcsin(omega h / 2)
    (+0.03 % at 13 Hz, +0.16 % at 31 Hz), and against that the measured frequencies are
    within 1e-4."""
    assert np.all(np.diff(modes.closed) > 0) and modes.closed[0] > 0
    assert modes.measured == pytest.approx(modes.closed, rel=FREQ_RTOL)
    h = compile_model(ARM2_MODEL_PATH).opt.timestep
    w = 2 * math.pi * modes.closed
    discrete = 2 / h * np.arcsin(w * h / 2) / (2 * math.pi)
    assert modes.measured == pytest.approx(discrete, rel=1e-4)


def test_the_frequency_check_catches_a_planted_model_error(modes):
    """The 0.5 % check is sharp: the closed form with a 3 % error in link 2's mass, or
    in the rotors' armature, disagrees with the simulated arm beyond it."""
    from dataclasses import replace

    P = modes.P
    heavier = replace(P, bodies=tuple(replace(b, mass=1.03 * b.mass) if b.name == "link_2" else b
                                      for b in P.bodies))
    rotor = replace(P, armature=tuple(1.03 * a for a in P.armature))
    for wrong in (heavier, rotor):
        f, _ = _closed_form_modes(wrong)
        assert np.max(np.abs(modes.measured / f - 1)) > FREQ_RTOL


def test_linearisation_against_mujoco():
    """Peer check: mj_fullM and the finite-difference stiffness of MuJoCo's forces at the
    hanging pose give the hand-derived M and K (and so the same frequencies)."""
    m, d = _arm()
    _frictionless(m)
    P = params_from_model(m)
    _, da = _adr(m)
    K = np.zeros((4, 4))
    h = 1e-6
    for j in range(4):
        force = []
        for s in (h, -h):
            x = np.zeros(4)
            x[j] = s
            _set(m, d, x)
            mujoco.mj_forward(m, d)
            force.append((d.qfrc_passive - d.qfrc_bias)[da].copy())
        K[:, j] = -(force[0] - force[1]) / (2 * h)
    assert K == pytest.approx(P.spring_stiffness() + P.gravity_hessian(0.0, 0.0), abs=1e-6)


# ------------------------------------------------------------------ energy
SWING = (0.9, 0.8, -0.5, -0.6)  # x at rest: both links well out, both springs loaded 0.1 rad


def _swing(integrator, timestep, seconds, every=10, spring_damping=0.0):
    """Frictionless, undamped (friction and damping set to 0 in the test; the springs'
    damping ``spring_damping``, N m s/rad), sleep off: a large swing of both links from
    rest at SWING.  Returns the hand-derived energy (J) at every ``every``-th step and the
    swing's energy above the hanging rest (J)."""
    m, d = _arm()
    P = params_from_model(m)
    _frictionless(m)
    m.tendon_damping[:] = spring_damping
    m.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    m.opt.integrator, m.opt.timestep = integrator, timestep
    qa, da = _adr(m)
    _set(m, d, SWING)
    n = int(round(seconds / timestep))
    e, reach = [], np.zeros(2)
    for i in range(n):
        mujoco.mj_step(m, d)
        if i % every == 0:
            e.append(P.energy(d.qpos[qa], d.qvel[da]))
            reach = np.maximum(reach, np.abs(d.qpos[qa[[Q1, Q2]]] - np.array(SWING)[[Q1, Q2]]))
    assert not _warnings(d)
    assert np.all(reach > 0.7)  # both links really swung
    assert np.max(np.abs(d.qpos[qa[[Q1, Q2]]])) < 1.7  # inside the limits: no constraint force
    return np.array(e), P.energy(np.array(SWING), np.zeros(4)) - P.gravity_potential(0.0, 0.0)


def test_energy_conserved_without_friction_and_damping():
    """RK4: the hand-derived energy (1/2 v' M(q) v, gravity, springs) is constant over 3 s,
    to 1e-6 of the swing's energy at 0.25 ms, and what is left is RK4's truncation error:
    it falls by more than 4^3 from 1 ms (order > 3)."""
    drift = {}
    for h in (1e-3, 2.5e-4):
        e, scale = _swing(mujoco.mjtIntegrator.mjINT_RK4, h, 3.0, every=int(round(1e-2 / h)))
        drift[h] = np.max(np.abs(e - e[0])) / scale
    assert drift[2.5e-4] < 1e-6
    assert drift[1e-3] / drift[2.5e-4] > 4 ** 3
    # planted: the springs' own damping (the model's 0.005 N m s/rad) is caught at once
    e, scale = _swing(mujoco.mjtIntegrator.mjINT_RK4, 2.5e-4, 0.5, every=40, spring_damping=0.005)
    assert (e[0] - e[-1]) / scale > 100 * 1e-6


def test_mujoco_energy_is_the_closed_form_energy():
    """Peer check of the bookkeeping: data.energy (potential + kinetic) equals the
    hand-derived energy up to one constant (the parked bodies' potential), in any state."""
    m, d = _arm()
    P = params_from_model(m)
    m.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    rng = np.random.default_rng(5)
    offsets = []
    for _ in range(5):
        x, v = rng.uniform(-1.5, 1.5, 4), rng.uniform(-3, 3, 4)
        _set(m, d, x, v)
        mujoco.mj_forward(m, d)
        offsets.append(d.energy.sum() - P.energy(x, v))
    assert np.ptp(offsets) < 1e-12


def test_energy_on_the_models_own_integrator_is_first_order_in_the_step():
    """implicitfast at 1 ms (the model's) is semi-implicit Euler: its energy error is
    integration error of first order, a quarter of the step gives a quarter of it
    (docs/arm.md gives the figures)."""
    err = {}
    for h in (1e-3, 2.5e-4):
        e, scale = _swing(mujoco.mjtIntegrator.mjINT_IMPLICITFAST, h, 3.0, every=int(round(2e-3 / h)))
        err[h] = np.max(np.abs(e - e[0])) / scale
    assert 3.0 < err[1e-3] / err[2.5e-4] < 5.5


# ---------------------------------------------------------------- warnings
class _FrictionLaw:
    """docs/arm.md section 3, as testbed.LoadFriction per load joint: the dry-friction
    level (c0 + c1 |tau_g,k|) (1 + (static_ratio - 1) exp(-(qdot_k / v_stribeck)^2)),
    written into dof_frictionloss each step; c0 is the model file's floor (0.05 N m)."""

    def __init__(self, m, c1=0.15, static_ratio=1.3, v_stribeck=0.1):
        _, da = _adr(m)
        self.m, self.dofs = m, (int(da[Q1]), int(da[Q2]))
        self.c0 = [float(m.dof_frictionloss[k]) for k in self.dofs]  # read before any change
        self.c1, self.excess, self.v = c1, static_ratio - 1.0, v_stribeck
        self.gravity = _GravityFromSensors(m)

    def __call__(self, d, payload_mass=0.0) -> np.ndarray:
        """Write the levels for the state of the last forward pass; returns tau_g (N m)."""
        tau_g = self.gravity(d, payload_mass)
        for i, dof in enumerate(self.dofs):
            v = d.qvel[dof] / self.v
            self.m.dof_frictionloss[dof] = (self.c0[i] + self.c1 * abs(tau_g[i])) * (1 + self.excess * math.exp(-v * v))
        return tau_g


def _friction_push(joint, fraction, seconds=0.6):
    """Springs off, every other friction and damping off, gravity cancelled each step on
    both links, the friction law written each step; then a push of ``fraction`` x joint
    ``joint``'s (1 or 2) static level, at rest, on that joint alone (qfrc_applied:
    between it and its parent).  Returns that joint's angle over time, from its start."""
    m, d = _arm()
    law = _FrictionLaw(m)
    _frictionless(m)
    m.tendon_stiffness[:] = 0.0
    qa, da = _adr(m)
    k = Q1 if joint == 1 else Q2
    _set(m, d, (0.0, 0.6, 0.0, 0.5))  # out of the hanging pose: the law's gravity term is on
    mujoco.mj_forward(m, d)
    law(d)
    push = fraction * m.dof_frictionloss[da[k]]
    out = np.empty(int(seconds / m.opt.timestep))
    for i in range(len(out)):
        tau_g = law(d)
        # the sensors' gravity torques (equal to the closed form, test above) cancelled
        d.qfrc_applied[da[[Q1, Q2]]] = -tau_g
        d.qfrc_applied[da[k]] += push
        mujoco.mj_step(m, d)
        out[i] = d.qpos[qa[k]]
    assert not _warnings(d)
    return out - out[0]


@pytest.mark.parametrize("joint", [1, 2])
def test_the_friction_law_holds_below_breakaway_and_slides_above(joint):
    """Per joint, the dry friction written into dof_frictionloss each step (docs/arm.md
    section 3) holds 0.9 x the static level (no creep: noslip) and gives way at 1.1 x."""
    assert np.max(np.abs(_friction_push(joint, 0.9))) < 2e-4
    assert _friction_push(joint, 1.1)[-1] > 0.02


def test_zero_warnings_under_random_excitation_payload_mallet_and_limits():
    """6 s of random torques up to the 5 N m limit into the joint limits, the friction law
    per step, a payload mounted in motion, a hand at the tip and a mallet strike: no
    MuJoCo warning, finite state, the limits hold."""
    m, d = _arm()
    law = _FrictionLaw(m)
    rng = np.random.default_rng(21)
    qa, da = _adr(m)
    t = np.arange(6000) * m.opt.timestep
    tk, knots = np.linspace(0, 6, 40), rng.uniform(-5, 5, (40, 2))
    ctrl = np.stack([np.interp(t, tk, knots[:, j]) for j in (0, 1)], axis=1)
    pad, mallet = m.body("pad").id, m.joint("mallet_joint")
    payload, q_max, touched = 0.0, 0.0, False
    for i in range(len(t)):
        d.ctrl[:] = ctrl[i]
        if i == 2000:
            _mount(m, d, 3)
            payload = float(m.body_mass[m.body("payload_3").id])
        d.xfrc_applied[pad, :3] = (1.5, 0.0, 0.5) if 3000 <= i < 3500 else 0.0
        if i == 4000:  # thrown at the pad from 3 cm, 2.5 m/s, along the pad's tangent
            a, v = int(mallet.qposadr[0]), int(mallet.dofadr[0])
            tangent = d.site("contact").xmat.reshape(3, 3)[:, 0]
            d.qpos[a:a + 3] = d.xipos[pad] - 0.057 * tangent
            d.qpos[a + 3:a + 7] = (1, 0, 0, 0)
            d.qvel[v:v + 3], d.qvel[v + 3:v + 6] = 2.5 * tangent, 0.0
        law(d, payload)
        mujoco.mj_step(m, d)
        q_max = max(q_max, float(np.max(np.abs(d.qpos[qa[[Q1, Q2]]]))))
        touched |= d.ncon > 0
    assert _warnings(d) == {}
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert 1.7 < q_max < 1.85  # the excitation reached the limits and they held
    assert touched


def test_the_warnings_readout_catches_a_planted_bad_state():
    m, d = _arm()
    assert _warnings(d) == {}
    d.qvel[0] = float("nan")
    mujoco.mj_step(m, d)
    assert "mjWARN_BADQVEL" in _warnings(d)


def test_a_runaway_at_full_torque_is_held_by_the_limits():
    """Both motors at +5 N m for 3 s: each load stops at its 1.75 rad limit, within 0.05 rad."""
    m, d = _arm()
    qa, _ = _adr(m)
    d.ctrl[:] = 5.0
    peak = 0.0
    for _ in range(3000):
        mujoco.mj_step(m, d)
        peak = max(peak, float(np.max(d.qpos[qa[[Q1, Q2]]])))
    assert not _warnings(d)
    assert 1.75 < peak < 1.80
