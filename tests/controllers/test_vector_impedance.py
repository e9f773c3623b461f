"""Impedance control with n = 2 (issue 21, item 4): the tip's kinematics against the
two-link closed form, the Cartesian spring against the gradient of its potential and
against J' K J, and the passivity verdict on a planted two-joint plant (numpy, no MuJoCo)
driven around loops by a hand: a gradient-field feedforward passes, a curl is caught."""
import numpy as np
import pytest

from controllers import (CartesianImpedance, GainError, ImpedanceController, JointImpedance, PlanarChain,
                         PotentialFeedforward, interval_check, joint_step_power, step_energy, tip_step_power)

L1, L2 = 0.30, 0.25  # m
CHAIN = PlanarChain(((0.0, -L1), (0.0, -L2)))


def test_the_tip_and_its_jacobian_are_the_two_link_closed_form():
    for q in np.random.default_rng(0).uniform(-2, 2, size=(10, 2)):
        s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q.sum()), np.cos(q.sum())
        assert np.allclose(CHAIN.tip(q), [L1 * s1 + L2 * s12, -L1 * c1 - L2 * c12], rtol=0, atol=1e-15)
        J = [[L1 * c1 + L2 * c12, L2 * c12], [L1 * s1 + L2 * s12, L2 * s12]]
        assert np.allclose(CHAIN.jacobian(q), J, rtol=0, atol=1e-15)


def test_a_three_link_jacobian_is_the_tips_derivative():
    """n = 3 with offsets off the link axes: each column against a central difference of tip(q)."""
    chain = PlanarChain(((0.05, -0.3), (-0.02, -0.2), (0.01, -0.15)))
    h = 1e-6
    for q in np.random.default_rng(2).uniform(-2, 2, size=(10, 3)):
        fd = np.stack([(chain.tip(q + h * e) - chain.tip(q - h * e)) / (2 * h) for e in np.eye(3)], axis=1)
        assert np.allclose(chain.jacobian(q), fd, rtol=0, atol=1e-9)
        assert np.array_equal(chain.points(q)[-1], chain.tip(q))


def test_one_joint_in_joint_space_is_the_1dof_impedance_law():
    one = JointImpedance([[3.5]], [[0.1]], [0.2])
    ref = ImpedanceController(3.5, 0.1, 0.2)
    for th, w in np.random.default_rng(1).uniform(-1, 1, size=(20, 2)):
        assert one(0.0, [th], [w])[0] == pytest.approx(ref(0.0, th, w), abs=1e-15)
    assert one.potential([[0.7]])[0] == pytest.approx(float(ref.potential(0.7)), abs=1e-15)


def test_the_cartesian_spring_is_minus_the_gradient_of_its_potential_and_renders_jt_k_j():
    K = np.array([[300.0, 80.0], [80.0, 150.0]])
    q0 = np.array([0.4, 0.7])
    law = CartesianImpedance(CHAIN, K, np.zeros((2, 2)), CHAIN.tip(q0), tau_max=1e9)
    h = 1e-6
    for q in np.random.default_rng(2).uniform(-1, 1, size=(8, 2)):
        grad = [(law.potential(q + h * e)[0] - law.potential(q - h * e)[0]) / (2 * h) for e in np.eye(2)]
        assert np.allclose(law(0.0, q, np.zeros(2)), -np.array(grad), atol=1e-6)
    # about x_0 the joint stiffness is J' K J (the dJ term vanishes with the force)
    J = CHAIN.jacobian(q0)
    dtau = np.stack([(law(0.0, q0 + h * e, np.zeros(2)) - law(0.0, q0 - h * e, np.zeros(2))) / (2 * h)
                     for e in np.eye(2)], axis=1)
    assert np.allclose(-dtau, J.T @ K @ J, rtol=1e-6)


def test_the_cartesian_damper_is_jt_b_j_and_takes_energy():
    B = np.array([[20.0, 5.0], [5.0, 8.0]])
    law = CartesianImpedance(CHAIN, np.zeros((2, 2)), B, (0.0, -0.55), tau_max=1e9)
    for q, v in zip(*np.random.default_rng(5).normal(size=(2, 10, 2))):
        J = CHAIN.jacobian(q)
        tau = law(0.0, q, v)
        assert np.allclose(tau, -J.T @ B @ J @ v, rtol=0, atol=1e-12)
        assert tau @ v <= 0.0


@pytest.mark.parametrize("K, B, named", [
    ([[3.0, 1.0], [0.0, 3.0]], np.eye(2), "symmetric"),
    ([[3.0, 0.0], [0.0, -1.0]], np.eye(2), "positive semi-definite"),
    (np.eye(2), -np.eye(2), "positive semi-definite"),
    (np.eye(3), np.eye(2), "2 x 2"),
])
def test_bad_gains_are_refused_naming_the_problem(K, B, named):
    with pytest.raises(GainError, match=named):
        JointImpedance(K, B, [0.0, 0.0])


def test_the_command_is_clipped_per_joint_and_counted():
    law = JointImpedance(np.diag([100.0, 1.0]), np.zeros((2, 2)), [0.0, 0.0], tau_max=5.0)
    assert np.allclose(law(0.0, [-1.0, -1.0], [0.0, 0.0]), [5.0, 1.0]) and law.n_saturated == 1


def test_the_two_port_powers_agree_through_the_jacobian():
    """At a fixed pose, J' f . q_dot = f . J q_dot at every step (held torque, mean velocity)."""
    rng = np.random.default_rng(3)
    q, qd, f = rng.normal(size=2), rng.normal(size=(50, 2)), rng.normal(size=(50, 2))
    J = CHAIN.jacobian(q)
    assert np.allclose(joint_step_power(f @ J, qd), tip_step_power(f, qd @ J.T), rtol=0, atol=1e-12)
    assert joint_step_power(f @ J, qd)[0] == pytest.approx(f[0] @ J @ (0.5 * (qd[0] + qd[1])), abs=1e-12)


# ------------------------------------------------ the planted two-joint plant
M = np.array([[0.30, 0.05], [0.05, 0.10]])  # kg m^2, constant
DAMPING = 0.01  # N m s/rad per joint: the plant is passive
A_NM, B_NM = 0.8, 0.3


class _Gravity:
    """V = -A cos q1 - B cos(q1 + q2): a conservative feedforward with its potential."""

    def gradient(self, q):
        s1, s12 = np.sin(q[:, 0]), np.sin(q[:, 0] + q[:, 1])
        return np.stack([A_NM * s1 + B_NM * s12, B_NM * s12], axis=1)

    def potential(self, q):
        return -A_NM * np.cos(q[:, 0]) - B_NM * np.cos(q[:, 0] + q[:, 1])


def _curl(k):
    def ff(theta, theta_dot):
        return k * np.array([-theta[1], theta[0]])
    return ff


def drive(law, *, radius=0.4, period=1.0, loops=2, dt=2e-4, sense=1.0):
    """The plant driven by a hand (stiff spring to q_ref on a circle through 0, counter-
    clockwise in (q1, q2) for sense 1, clockwise for -1): t s, q rad, v rad/s and the
    hand's tau_ext N m per step, semi-implicit Euler."""
    n = int(loops * period / dt)
    w = 2 * np.pi / period
    q, v = np.zeros(2), np.zeros(2)
    Q, V, T = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    Minv = np.linalg.inv(M)
    for i in range(n):
        t = i * dt
        ref = radius * np.array([1 - np.cos(w * t), -sense * np.sin(w * t)])
        ref_dot = radius * w * np.array([np.sin(w * t), -sense * np.cos(w * t)])
        tau_ext = 50.0 * (ref - q) + 2.0 * (ref_dot - v)
        Q[i], V[i], T[i] = q, v, tau_ext
        v = v + dt * Minv @ (law(t, q, v) + tau_ext - DAMPING * v)
        q = q + dt * v
    return dt * np.arange(n), Q, V, T


def verdict(law, run, extra_storage=0.0):
    """The interval check on joint_step_power, storage 1/2 v' M v + the law's total
    potential (+ ``extra_storage``, J per sample: a tank)."""
    t, Q, V, T = run
    E = step_energy(t, joint_step_power(T, V))
    S = 0.5 * np.einsum("ni,ij,nj->n", V, M, V) + law.total_potential(Q) + extra_storage
    return interval_check(t, E, S, tol=5e-3)


def _hand_loops(law, **kw):
    return verdict(law, drive(law, **kw))


def test_a_gradient_field_feedforward_passes_and_a_curl_is_caught():
    gains = dict(K=np.diag([2.0, 1.0]), B=np.diag([0.05, 0.05]), theta_0=[0.0, 0.0])
    assert _hand_loops(JointImpedance(**gains)).passive
    assert _hand_loops(JointImpedance(**gains, feedforward=PotentialFeedforward(_Gravity()))).passive
    curl = JointImpedance(**gains, feedforward=_curl(1.0))
    curl.total_potential = curl.potential  # a curl has no potential: the storage books the spring only
    v = _hand_loops(curl)
    # the curl makes 2 k pi r^2 = 1.0 J a counter-clockwise loop; the plant's damping takes some back
    assert not v.passive and v.max_violation > 0.5
    # clockwise it takes that energy instead: the hand must go the field's way to be paid
    assert _hand_loops(curl, sense=-1.0).passive


def test_the_learned_gradient_field_passes_as_the_feedforward():
    from learning import GradientFieldGP

    rng = np.random.default_rng(4)
    q = rng.uniform(-0.3, 1.1, size=(120, 2))
    g = _Gravity().gradient(q) + 0.005 * rng.standard_normal(q.shape)
    ff = PotentialFeedforward(GradientFieldGP().fit(q, g))
    law = JointImpedance(np.diag([2.0, 1.0]), np.diag([0.05, 0.05]), [0.0, 0.0], feedforward=ff)
    assert _hand_loops(law, loops=1).passive
