"""The rig for n joints (issue 21 item 2) against physics and the arm's closed form.

Oracles: tests/testbed/arm2_closed_form.py (the planar chain by hand from the model's
parameter arrays: gravity torques, mass matrix, kinematics), the friction law of
testbed/friction.py written out again here, and the hand's applied force.

Tuned on: seed 1 (every tolerance below was set from its numbers, 2026-12-24); evaluated
on seed 2 here (and seeds 2, 5 in the branch's report).  The elbow's PD gains of
scenarios/protocols/arm_identify.py were chosen by trial on seed 1.
"""
from dataclasses import replace

import numpy as np
import pytest

from scenarios.protocols.arm_identify import ArmIdentifyConfig, run_identify_arm
from testbed import ARM2_MODEL_PATH, DEFAULT_MODEL_PATH, LoadFriction, ModelError, Rig, RigConfig, run
from testbed.chain import gravity_loads, link_moments
from testbed.exploration import PathReference
from tests.testbed.arm2_closed_form import Body, Q1, Q2, params_from_model, payload_body

SEED = 2  # not the tuning seed (1)
DURATION = 20.0  # s: 400 samples at 20 Hz
Q = [Q1, Q2]
OFF = LoadFriction(c0=1e-9, c1=0.0, static_ratio=1.0)  # dry friction off (c0 must be > 0)


def _closed_form():
    return params_from_model(Rig(ARM2_MODEL_PATH).model)


def _residual(result, P):
    """tau - (G(q) + M(q) q_ddot + b q_dot) per sample (N m), closed form at the samples."""
    s, rig_model = result.samples, Rig(ARM2_MODEL_PATH).model
    b = np.array([rig_model.dof_damping[rig_model.joint(f"load_{k}_joint").dofadr[0]] for k in (1, 2)])
    G = np.array([P.gravity_torque(q1, q2)[Q] for q1, q2 in s.theta])
    M = np.array([P.mass_matrix(q1, q2)[np.ix_(Q, Q)] for q1, q2 in s.theta])
    return s.tau - G - np.einsum("nij,nj->ni", M, s.theta_ddot) - b * s.theta_dot


def _quiet(result):
    """Samples labelled unperturbed, 0.15 s or more from any push (the 0.101 s filter
    then sees none; oracle: the hand's own force) and after the first second."""
    s, tr = result.samples, result.traj
    pushed = np.abs(tr.f_hand).sum(axis=1) > 0 if tr.f_hand is not None else np.zeros(len(tr.t), bool)
    near = np.convolve(pushed.astype(float), np.ones(301), mode="same") > 0
    return (s.label == 0) & ~near[np.round(s.t / tr.dt).astype(int)] & (s.t > 1.0)


@pytest.fixture(scope="module")
def frictionless_run():
    rig = Rig(ARM2_MODEL_PATH, RigConfig(friction=OFF))
    return run_identify_arm(ArmIdentifyConfig(seed=SEED, duration=DURATION), rig=rig)


@pytest.fixture(scope="module")
def default_run():
    return run_identify_arm(ArmIdentifyConfig(seed=SEED, duration=DURATION))


# ------------------------------------------------------------------ the rig reads n
def test_rig_reads_n_from_the_model_and_per_joint_values_from_its_file():
    one, arm = Rig(DEFAULT_MODEL_PATH), Rig(ARM2_MODEL_PATH)
    assert one.n == 1 and arm.n == 2
    assert isinstance(one.theta(), float) and isinstance(one.k_spring, float)
    m = arm.model
    assert arm.k_spring.tolist() == [m.tendon_stiffness[m.tendon(f"spring_{k}").id] for k in (1, 2)] == [30.0, 30.0]
    assert arm.tau_max.tolist() == [5.0, 5.0]
    assert arm.theta().shape == arm.theta_dot().shape == arm.spring_torque().shape == (2,)
    assert np.array_equal(arm.theta_limits, [[-1.75, 1.75], [-1.75, 1.75]])


def test_a_missing_joint_element_is_named(tmp_path):
    src = ARM2_MODEL_PATH.parent
    (tmp_path / "arm2.xml").write_text((src / "arm2.xml").read_text().replace('name="spring_2"', 'name="spring_b"'))
    (tmp_path / "arm2_scene.xml").write_text((src / "arm2_scene.xml").read_text())
    with pytest.raises(ModelError, match="lacks the tendon 'spring_2'"):
        Rig(tmp_path / "arm2_scene.xml")


# ------------------------------------------------------------------ gravity per joint
def test_gravity_law_is_the_closed_form_in_every_pose_with_and_without_payload():
    rig, P = Rig(ARM2_MODEL_PATH), _closed_form()
    poses = np.random.default_rng(21).uniform(-1.6, 1.6, (7, 2))
    cf = np.array([P.gravity_torque(*q)[Q] for q in poses])
    assert np.max(np.abs(-rig.gravity_torque(poses) - cf)) < 1e-12
    rig.payloads.configure((0.0, 0.3))
    Pp = P.with_body(payload_body(rig.model, 1))
    for q in poses:
        held = gravity_loads(link_moments(rig.payloads.mgrs(1)), list(q))
        assert np.max(np.abs(np.array(held) - Pp.gravity_torque(*q)[Q])) < 1e-12


def test_the_chain_law_for_one_joint_is_the_actuators_bit_for_bit():
    rig = Rig(DEFAULT_MODEL_PATH)
    for x in np.random.default_rng(3).uniform(-1.5, 1.5, 50).tolist():
        assert gravity_loads([rig.mgr], [x]) == [rig.mgr * np.sin(x)]  # math.sin == np.sin on floats here
        assert -rig.gravity_torque(x) == gravity_loads([rig.mgr], [x])[0]


def test_reset_holds_gravity_in_closed_form_and_a_mounted_payload_sits_on_its_site():
    rig, P = Rig(ARM2_MODEL_PATH), _closed_form()
    for q in ([0.6, -0.9], [-1.2, 0.4], [1.5, 1.5]):
        rig.reset(q)
        assert np.max(np.abs(rig.spring_torque() - P.gravity_torque(*q)[Q])) < 1e-12
    rig.payloads.configure((0.0, 0.3))
    rig.payloads.mode = 1
    rig.reset([0.6, -0.9])
    d, body = rig.data, rig.model.body("payload_1").id
    assert np.max(np.abs(d.xipos[body] - d.site_xpos[rig.model.site("payload_mount").id])) < 1e-12
    Pp = P.with_body(payload_body(rig.model, 1))
    assert np.max(np.abs(rig.spring_torque() - Pp.gravity_torque(0.6, -0.9)[Q])) < 1e-12
    # held still for 1 s by its springs: the weld sags < 0.1 mm, the joints stay put
    traj = run(rig, lambda t, q, qd: np.array(Pp.gravity_torque(*q)[Q]), 1.0, theta_init=[0.6, -0.9])
    assert np.max(np.abs(traj.theta - [0.6, -0.9])) < 2e-4


# ------------------------------------------------------------------ identification on the arm
def test_quasi_static_joint_torques_match_the_closed_form_and_a_3pc_mass_error_does_not(frictionless_run):
    """Dry friction off: the measured joint torques are G(q) + M(q) q_ddot + b q_dot of the
    closed form (RMS 2.5e-3 / 1.3e-3 N m on seed 1); link 2's mass 3 % off in the closed
    form: 1.5e-2 / 4.9e-3 (seed 1), caught."""
    P, quiet = _closed_form(), _quiet(frictionless_run)
    assert quiet.sum() > 150
    rms = lambda r: np.sqrt(np.mean(r[quiet] ** 2, axis=0))  # noqa: E731
    good = rms(_residual(frictionless_run, P))
    assert np.all(good < [0.006, 0.003]), good
    heavy = replace(P, bodies=tuple(replace(b, mass=b.mass * 1.03) if b.name == "link_2" else b for b in P.bodies))
    bad = rms(_residual(frictionless_run, heavy))
    assert np.all(bad > [0.006, 0.003]), bad


def test_the_path_covers_the_workspace_and_one_commensurate_sine_does_not():
    t = np.arange(0.0, 60.0, 0.05)
    cells = lambda ref: len({tuple(np.floor((ref(x) + 1.3) / 0.325).astype(int)) for x in t})  # noqa: E731
    covering = PathReference.covering(2)
    same = PathReference(((1.3, 0.0), (1.3, 0.0)), ((8.25, 8.25), (8.25, 8.25)), (0.0, 0.0))  # a diagonal line
    assert cells(covering) >= 0.8 * 64  # of the 8 x 8 cells of [-1.3, 1.3]^2
    assert cells(same) <= 16


def test_friction_per_joint_is_the_law_at_each_joint_and_opposes_motion(default_run):
    tr, P, s = default_run.traj, _closed_form(), default_run.samples
    G = np.abs(np.array([P.gravity_torque(*q)[Q] for q in tr.theta]))
    law = (0.05 + 0.15 * G) * (1.0 + 0.3 * np.exp(-(tr.theta_dot / 0.1) ** 2))  # testbed.friction, by hand
    assert np.max(np.abs(tr.friction_level - law)) < 1e-12
    quiet, res = _quiet(default_run), _residual(default_run, P)
    Gs = np.abs(np.array([P.gravity_torque(*q)[Q] for q in s.theta]))
    level = (0.05 + 0.15 * Gs) * (1.0 + 0.3 * np.exp(-(s.theta_dot / 0.1) ** 2))
    assert np.all(np.abs(res[quiet]) <= level[quiet] + 0.04)  # seed 1: exceeded by at most 0.027 N m
    for k in range(2):
        moving = quiet & (np.abs(s.theta_dot[:, k]) > 0.1)
        assert np.mean(np.sign(res[moving, k]) == np.sign(s.theta_dot[moving, k])) > 0.95


def test_friction_planted_on_one_joint_shows_up_only_there(default_run):
    planted = Rig(ARM2_MODEL_PATH, RigConfig(friction=(LoadFriction(), LoadFriction(c0=0.25))))
    other = run_identify_arm(ArmIdentifyConfig(seed=SEED, duration=DURATION), rig=planted)
    P = _closed_form()
    rms = lambda r: np.sqrt(np.mean(_residual(r, P)[_quiet(r)] ** 2, axis=0))  # noqa: E731
    before, after = rms(default_run), rms(other)
    assert after[1] > 2.5 * before[1]  # seed 1: 0.073 -> 0.277 N m
    assert abs(after[0] - before[0]) < 0.02 * before[0]  # seed 1: 0.1932 -> 0.1930


# ------------------------------------------------------------------ pushes at the tip
def test_a_push_is_J_transpose_f_in_closed_form_and_the_sensor_reads_it(default_run):
    tr, P = default_run.traj, _closed_form()
    pad = Body("pad", 2, 0.0, (0.0, -0.15), 0.0)  # the contact site: 0.15 m down link 2
    cf = np.array([P.jacobian(pad, *q)[0].T[Q] @ f[[0, 2]] for q, f in zip(tr.theta, tr.f_hand)])
    assert np.max(np.abs(cf)) > 0.2  # pushes of N m size reached both joints
    assert np.max(np.abs(tr.tau_hand - cf)) < 1e-12
    # the contact sensor: J^T f plus the 1 g pad's own weight and inertia (seed 1: 3.4e-3 N m)
    assert np.max(np.abs(tr.tau_ext - cf)) < 5e-3


def test_one_label_per_sample_agrees_with_the_applied_force(default_run):
    s, tr = default_run.samples, default_run.traj
    assert s.theta.shape == s.tau.shape == s.tau_ext.shape == (400, 2) and s.label.shape == (400,)
    per = int(round(1.0 / (20.0 * tr.dt)))
    oracle_abs = np.abs(tr.tau_hand[: 400 * per].reshape(400, per, 2)).mean(axis=1).max(axis=1)
    oracle = np.where(oracle_abs < 0.015, 0, np.where(oracle_abs > 0.055, 1, -1))  # thresholds -+ 5e-3
    both = (oracle >= 0) & (s.label >= 0)
    assert both.sum() > 300 and np.all(oracle[both] == s.label[both])
    assert 30 < np.sum(s.label == 1) < 250 and np.sum(s.label == 0) > 100


def test_the_same_seed_gives_the_same_arm_run_bit_for_bit():
    a = run_identify_arm(ArmIdentifyConfig(seed=4, duration=3.0))
    b = run_identify_arm(ArmIdentifyConfig(seed=4, duration=3.0))
    for name in ("theta", "tau_meas", "tau_ext", "tau_hand", "f_hand", "u"):
        assert np.array_equal(getattr(a.traj, name), getattr(b.traj, name))
    assert a.traj.meta["n_joints"] == 2 and "n_joints" not in run(Rig(), lambda t, x, v: 0.0, 0.01).meta
    assert not a.traj.meta["warnings"]  # zero MuJoCo warnings on the arm (the loop raises on one)


def test_a_payload_changed_mid_run_on_the_arm_enters_each_joints_friction_law():
    from testbed import PayloadSchedule

    rig, P = Rig(ARM2_MODEL_PATH), _closed_form()
    schedule = PayloadSchedule((0.0, 0.3), initial=0, times=(1.0,), modes=(1,))
    traj = run(rig, lambda t, q, qd: np.array(P.gravity_torque(*q)[Q]) + [0.3 * np.sin(t), 0.0], 2.0,
               theta_init=[0.4, 0.3], payloads=schedule)
    heavy = P.with_body(payload_body(rig.model, 1))
    for mode, cf in ((0, P), (1, heavy)):
        on = (traj.mode == mode) & (np.arange(len(traj.t)) % 50 == 0)
        G = np.abs(np.array([cf.gravity_torque(*q)[Q] for q in traj.theta[on]]))
        law = (0.05 + 0.15 * G) * (1.0 + 0.3 * np.exp(-(traj.theta_dot[on] / 0.1) ** 2))
        assert np.max(np.abs(traj.friction_level[on] - law)) < 1e-12
    assert not traj.meta["warnings"]


def test_the_joint_pd_in_floats_is_the_array_law_to_the_bit():
    """scenarios.protocols.arm_identify._JointPD computes joint by joint in floats (the loop's
    cost): the same values as np.clip(Kp (q_ref - q) + Kd (q_dot_ref - q_dot), -tau_max,
    tau_max), saturated draws included, and PathReference.state is the reference and its
    derivative (central difference)."""
    from scenarios.protocols.arm_identify import PD_KD, PD_KP, _JointPD
    from testbed import PathReference, ThereAndBack

    ref, tau_max = PathReference.covering(2), np.array([5.0, 3.0])
    pd = _JointPD(PD_KP, PD_KD, ref, tau_max)
    rng = np.random.default_rng(7)
    saturated = 0
    for _ in range(2000):
        t, q, v = rng.uniform(0, 50), rng.normal(size=2), rng.normal(size=2) * 4
        law = np.clip(np.asarray(PD_KP) * (ref(t) - q) + np.asarray(PD_KD) * (ref.velocity(t) - v), -tau_max, tau_max)
        assert np.array_equal(np.asarray(pd(t, q, v)), law)
        saturated += int(np.any(np.abs(law) == tau_max))
        h = 1e-6
        assert np.allclose(ref.state(t)[1], (ref(t + h) - ref(t - h)) / (2 * h), atol=1e-6)
    assert saturated > 100  # the clip was exercised
    back = ThereAndBack(ref, 10.0)
    for t in (3.0, 10.0, 14.5, 19.0):
        q, v = back.state(t)
        assert np.array_equal(q, back(t)) and np.array_equal(v, back.velocity(t))
