"""The gradient-field GP (issue 21, item 3b): its kernel against finite differences of the
SE kernel, its likelihood against scipy, its field against a closed-form two-link
gravity potential, and the work of its feedforward around closed loops against a planted
curl and against one GP per joint (the baseline)."""
import numpy as np
import pytest
from scipy.stats import multivariate_normal

from learning import PerJointGP
from learning.gp.gradient_field import GradientFieldGP
from learning.gp.gradient_kernels import gradient_gram, gradient_gram_half_traces, potential_cross

# a two-link arm hanging at q = 0 (z = -l cos q): V = -A cos q1 - B cos(q1 + q2), J
A_NM, B_NM = 2.4, 0.9


def potential(q):
    return -A_NM * np.cos(q[:, 0]) - B_NM * np.cos(q[:, 0] + q[:, 1])


def gravity(q):
    s1, s12 = np.sin(q[:, 0]), np.sin(q[:, 0] + q[:, 1])
    return np.stack([A_NM * s1 + B_NM * s12, B_NM * s12], axis=1)


def _se(x, y, ls, s):
    return s ** 2 * np.exp(-0.5 * np.sum((x - y) ** 2 / ls ** 2))


def _data(n=150, noise=0.01, seed=0, curl=0.0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.2, 1.2, size=(n, 2))
    g = gravity(q) + curl * np.stack([-q[:, 1], q[:, 0]], axis=1) + noise * rng.standard_normal((n, 2))
    return q, g


def loop_work(field, centre=(0.2, -0.1), radius=0.6, m=4000) -> float:
    """J: the work of tau(q) around the circle q(phi) = centre + radius (cos phi, sin phi),
    by the periodic trapezoid rule (exponentially accurate for a smooth field)."""
    phi = 2 * np.pi * np.arange(m) / m
    q = np.asarray(centre) + radius * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    dq = radius * np.stack([-np.sin(phi), np.cos(phi)], axis=1)
    return float(np.sum(field(q) * dq) * 2 * np.pi / m)


def test_the_gradient_kernel_is_the_mixed_second_derivative_of_the_se_kernel():
    rng = np.random.default_rng(1)
    A, B = rng.normal(size=(3, 2)), rng.normal(size=(4, 2))
    ls, s, h = np.array([0.7, 1.3]), 1.7, 1e-4
    K, Kv = gradient_gram(A, B, ls, s), potential_cross(A, B, ls, s)
    for i in range(3):
        for j in range(4):
            for a in range(2):
                for b in range(2):
                    ea, eb = h * np.eye(2)[a], h * np.eye(2)[b]
                    fd = (_se(A[i] + ea, B[j] + eb, ls, s) - _se(A[i] + ea, B[j] - eb, ls, s)
                          - _se(A[i] - ea, B[j] + eb, ls, s) + _se(A[i] - ea, B[j] - eb, ls, s)) / (4 * h * h)
                    assert K[3 * a + i, 4 * b + j] == pytest.approx(fd, abs=1e-6)
            for b in range(2):
                eb = h * np.eye(2)[b]
                fd = (_se(A[i], B[j] + eb, ls, s) - _se(A[i], B[j] - eb, ls, s)) / (2 * h)
                assert Kv[i, 4 * b + j] == pytest.approx(fd, abs=1e-7)


def test_the_gradient_gram_is_a_covariance():
    X = np.random.default_rng(2).uniform(-1, 1, size=(40, 3))
    K = gradient_gram(X, X, np.array([0.5, 0.8, 1.1]), 1.2)
    assert np.allclose(K, K.T, atol=1e-14) and np.linalg.eigvalsh(K).min() > -1e-10


def test_the_half_traces_are_the_gram_derivatives():
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, size=(7, 2))
    W = rng.normal(size=(14, 14))
    W = W + W.T
    ls, s, h = np.array([0.6, 0.9]), 1.3, 1e-6
    got = gradient_gram_half_traces(W, X, ls, s)
    theta = np.log(np.concatenate([ls, [s]]))
    for c in range(3):
        tp, tm = theta.copy(), theta.copy()
        tp[c] += h
        tm[c] -= h
        dK = (gradient_gram(X, X, np.exp(tp[:2]), np.exp(tp[2])) - gradient_gram(X, X, np.exp(tm[:2]), np.exp(tm[2]))) / (2 * h)
        assert got[c] == pytest.approx(0.5 * np.sum(W * dK), rel=1e-6, abs=1e-8)


def test_the_likelihood_is_scipys_and_its_gradient_the_finite_difference():
    q, g = _data(40)
    gp = GradientFieldGP(optimize=False).fit(q, g)
    theta = gp.theta_ + np.array([0.1, -0.2, 0.3, -0.5, 0.2])
    K = gp._gram(theta)
    assert gp.log_marginal_likelihood(theta) == pytest.approx(
        multivariate_normal(mean=np.zeros(len(K)), cov=K).logpdf(gp.y_train_), rel=1e-10)
    lml, grad = gp.log_marginal_likelihood(theta, eval_gradient=True)
    for c in range(len(theta)):
        e = 1e-6 * np.eye(len(theta))[c]
        fd = (gp.log_marginal_likelihood(theta + e) - gp.log_marginal_likelihood(theta - e)) / 2e-6
        assert grad[c] == pytest.approx(fd, rel=1e-5, abs=1e-6)


def test_it_recovers_the_two_link_gravity_field_and_its_potential():
    q, g = _data(150, noise=0.01)
    gp = GradientFieldGP().fit(q, g)
    assert gp.fit(q, g) is gp
    grid = np.stack(np.meshgrid(np.linspace(-1, 1, 15), np.linspace(-1, 1, 15)), -1).reshape(-1, 2)
    err = gp.gradient(grid) - gravity(grid)
    assert np.sqrt(np.mean(err ** 2)) < 0.01  # N m, against 2.4 N m of gravity
    dv = gp.potential(grid) - potential(grid)
    assert np.ptp(dv) < 0.01  # J: V up to its constant
    assert np.allclose(gp.noise_std_ * gp.scale_, 0.01, rtol=0.35)  # the noise it was given, per joint


def test_its_field_is_the_gradient_of_its_potential():
    q, g = _data(80)
    gp = GradientFieldGP().fit(q, g)
    x = np.random.default_rng(4).uniform(-1, 1, size=(20, 2))
    h = 1e-5  # central differences: truncation ~1e-10, rounding of V's weighted sum ~1e-8
    fd = np.stack([(gp.potential(x + h * e) - gp.potential(x - h * e)) / (2 * h) for e in np.eye(2)], axis=1)
    assert np.allclose(gp.gradient(x), fd, rtol=0, atol=1e-6)  # N m, of 2.6


def test_its_loop_work_is_zero_where_per_joint_gps_and_a_planted_curl_are_not():
    """A planted curl k (-q2, q1) does 2 k pi r^2 around a circle of radius r (Stokes); the
    gradient field learns only the gradient part, so its loop work stays 0 (<= 1e-9 J),
    while one GP per joint learns the curl too."""
    k, r = 0.3, 0.6
    q, g = _data(150, curl=k)
    assert loop_work(lambda x: gravity(x) + k * np.stack([-x[:, 1], x[:, 0]], 1), radius=r) == pytest.approx(
        2 * k * np.pi * r ** 2, rel=1e-9)
    field = GradientFieldGP().fit(q, g)
    assert abs(loop_work(field.gradient, radius=r)) <= 1e-9
    per_joint = PerJointGP().fit(q, g)
    w = loop_work(per_joint.gradient, radius=r)
    assert w == pytest.approx(2 * k * np.pi * r ** 2, rel=0.1)
    # without the curl the per-joint GPs' loop work is small but not zero (their errors are not a gradient)
    q0, g0 = _data(150)
    assert 1e-9 < abs(loop_work(PerJointGP().fit(q0, g0).gradient, radius=r)) < 0.05
    assert abs(loop_work(GradientFieldGP().fit(q0, g0).gradient, radius=r)) <= 1e-9


@pytest.mark.parametrize("q, g, named", [
    (np.zeros((5, 2)), np.zeros((5, 3)), "one shape"),
    (np.zeros(5), np.zeros(5), "one shape"),
    (np.zeros((1, 2)), np.zeros((1, 2)), "at least 2 samples"),
    (np.full((5, 2), np.nan), np.zeros((5, 2)), "finite"),
])
def test_bad_input_is_refused_in_one_line(q, g, named):
    with pytest.raises(ValueError, match=named):
        GradientFieldGP().fit(q, g)


def test_an_unfitted_model_and_a_wrong_pose_say_how_to_fix():
    with pytest.raises(RuntimeError, match="call fit"):
        GradientFieldGP().gradient(np.zeros((1, 2)))
    gp = GradientFieldGP(optimize=False).fit(*_data(10))
    with pytest.raises(ValueError, match="2 joint angles"):
        gp.potential(np.zeros((1, 3)))


def test_the_hyperparameters_come_from_an_evenly_spaced_subset_and_agree_with_all():
    q, g = _data(330)
    sub, full = GradientFieldGP().fit(q, g), GradientFieldGP(hyper_max_samples=None).fit(q, g)
    assert (sub.hyper_samples_, full.hyper_samples_) == (200, 330)
    assert np.allclose(sub.lengthscale_, full.lengthscale_, rtol=0.15)
    assert len(sub.alpha_) == len(full.alpha_) == 660  # both condition on every sample
    grid = np.random.default_rng(5).uniform(-1, 1, size=(50, 2))
    assert np.sqrt(np.mean((sub.gradient(grid) - full.gradient(grid)) ** 2)) < 0.005  # N m


def test_each_joint_gets_its_own_noise():
    """Unequal noise per joint (0.005 and 0.03 N m): a layout slip between the Gram's noise
    and its gradient would give both joints one level."""
    rng = np.random.default_rng(6)
    q = rng.uniform(-1.2, 1.2, size=(200, 2))
    g = gravity(q) + np.array([0.005, 0.03]) * rng.standard_normal((200, 2))
    gp = GradientFieldGP(hyper_max_samples=None).fit(q, g)
    assert np.allclose(gp.noise_std_ * gp.scale_, [0.005, 0.03], rtol=0.3)


@pytest.mark.parametrize("m", [0, 1, -3, 2.5, True])
def test_a_bad_subset_size_is_refused(m):
    with pytest.raises(ValueError, match="hyper_max_samples"):
        GradientFieldGP(hyper_max_samples=m)
