"""The numpy parts of rendering at the tip (docs/arm.md section 9): the analytic chain
gravity, the tip force from joint torques, the 2 x 2 stiffness fit and its principal axes.

Oracles: the two-link gravity and Jacobian written out by hand here; planted matrices and
forces (seeded) that the fit must recover, and cases where it must refuse or differ."""
import math

import numpy as np
import pytest

from controllers import (ChainGravity, GainError, PlanarChain, SignalError, angle_difference, principal_axes,
                         rendered_tip_stiffness, tip_forces)

L1, L2 = 0.20, 0.15  # m, models/arm2.xml
CHAIN = PlanarChain(((0.0, -L1), (0.0, -L2)))
G1, G2 = 1.6010, 0.2958  # N m, docs/arm.md section 1


def _K(k_stiff, k_soft, deg):
    a = math.radians(deg)
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return R @ np.diag([k_stiff, k_soft]) @ R.T


def test_chain_gravity_is_the_two_link_holding_torque_scaled():
    q = np.array([0.7, -1.1])
    exact = np.array([G1 * math.sin(q[0]) + G2 * math.sin(q.sum()), G2 * math.sin(q.sum())])
    np.testing.assert_allclose(ChainGravity((G1, G2))(q, None), exact, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ChainGravity((G1, G2), 1.1)(q, None), 1.1 * exact, rtol=1e-15)
    # tau_ff = -grad U (central differences)
    ff, h = ChainGravity((G1, G2), 0.9), 1e-6
    grad = [(ff.potential(q + h * e) - ff.potential(q - h * e))[0] / (2 * h) for e in np.eye(2)]
    np.testing.assert_allclose(-np.array(grad), ff(q), atol=1e-8)
    with pytest.raises(GainError, match="mass_scale"):
        ChainGravity((G1, G2), 0.0)


def test_tip_forces_invert_j_transpose():
    rng = np.random.default_rng(0)
    q = np.column_stack([rng.uniform(-1, 1, 50), rng.uniform(-1.4, -0.4, 50)])
    f = rng.normal(size=(50, 2))
    tau = np.array([CHAIN.jacobian(qi).T @ fi for qi, fi in zip(q, f)])
    np.testing.assert_allclose(tip_forces(CHAIN, q, tau), f, atol=1e-12)
    with pytest.raises(SignalError, match="singularity"):
        tip_forces(CHAIN, [[0.3, 0.0]], [[0.1, 0.1]])


@pytest.mark.parametrize("deg", [30.0, -45.0, 89.0, 0.0])
def test_principal_axes_recover_the_planted_angle(deg):
    w, angle = principal_axes(_K(150.0, 60.0, deg))
    np.testing.assert_allclose(w, [60.0, 150.0], rtol=1e-12)
    assert abs(angle_difference(angle, deg)) < 1e-9


def test_angle_difference_is_modulo_180():
    assert angle_difference(89.0, -89.0) == pytest.approx(-2.0)
    assert angle_difference(10.0, 190.0) == pytest.approx(0.0)


def _probe_samples(K, rng, friction=0.0):
    """Lines through 0 in four directions, out and back (the scenario's protocol), with a
    Coulomb-like force of ``friction`` N along the motion and 0.01 N noise."""
    x, v = [], []
    s = np.concatenate([np.linspace(0, 1, 50), np.linspace(1, -1, 100), np.linspace(-1, 0, 50)])
    ds = np.sign(np.gradient(s))
    for deg in (0, 45, 90, 135):
        d = 0.02 * np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])
        x.append(s[:, None] * d)
        v.append(ds[:, None] * d / 0.02)
    x, v = np.concatenate(x), np.concatenate(v)
    return x, x @ K.T + np.array([0.3, -0.2]) + friction * v + rng.normal(0, 0.01, x.shape)


def test_fit_recovers_a_full_matrix_and_its_offset():
    K = _K(150.0, 60.0, 30.0)
    x, f = _probe_samples(K, np.random.default_rng(1))
    fit = rendered_tip_stiffness(x, f, np.zeros(2))
    np.testing.assert_allclose(fit.K, K, atol=0.5)
    np.testing.assert_allclose(fit.offsets[0], [0.3, -0.2], atol=0.01)
    assert abs(angle_difference(fit.angle, 30.0)) < 0.2 and fit.asymmetry < 0.5


def test_friction_along_the_motion_cancels_out_and_back():
    """1.5 N of friction, more than the 1.2 N of the soft spring at 2 cm: out and back
    along the same lines it cancels in the least squares (the samples are symmetric)."""
    K = _K(150.0, 60.0, 30.0)
    x, f = _probe_samples(K, np.random.default_rng(2), friction=1.5)
    fit = rendered_tip_stiffness(x, f, np.zeros(2))
    assert np.max(np.abs(fit.eigenvalues / [60.0, 150.0] - 1)) < 0.01
    assert fit.rms_residual > 1.0  # the friction is in the residual, not in K


def test_planted_rotation_is_recovered_at_its_angle_not_at_30():
    x, f = _probe_samples(_K(150.0, 60.0, -45.0), np.random.default_rng(3))
    fit = rendered_tip_stiffness(x, f, np.zeros(2))
    assert abs(angle_difference(fit.angle, -45.0)) < 0.2
    assert abs(angle_difference(fit.angle, 30.0)) > 70.0


def test_one_line_cannot_give_a_matrix():
    x = np.column_stack([np.linspace(-0.02, 0.02, 40), np.zeros(40)])
    with pytest.raises(SignalError, match="two directions"):
        rendered_tip_stiffness(x, x * 100.0, np.zeros(2))


def test_branch_offsets_are_recovered_per_line_and_direction():
    """Friction of 2 N on the 90-degree line and 0.3 N on the others, along the motion:
    one offset per line and direction of motion recovers each branch's +-level and K."""
    K = _K(150.0, 60.0, -45.0)
    x, f0 = _probe_samples(K, np.random.default_rng(4))
    v = np.tile(np.sign(np.gradient(np.concatenate([np.linspace(0, 1, 50), np.linspace(1, -1, 100),
                                                      np.linspace(-1, 0, 50)]))), 4)
    line = np.repeat(np.arange(4), 200)
    d = np.array([[math.cos(math.radians(a)), math.sin(math.radians(a))] for a in (0, 45, 90, 135)])[line]
    level = np.where(line == 2, 2.0, 0.3)
    fit = rendered_tip_stiffness(x, f0 + (level * v)[:, None] * d, np.zeros(2), branches=2 * line + (v < 0))
    assert fit.offsets.shape == (8, 2)
    np.testing.assert_allclose(fit.offsets[4] - fit.offsets[5], [0.0, 4.0], atol=0.02)  # the 90-degree line
    assert np.max(np.abs(fit.eigenvalues / [60.0, 150.0] - 1)) < 0.01


def test_the_chains_points_are_its_joints_and_its_tip():
    """PlanarChain.points: the origin, joint 2 at R(q1) offset_1, the tip (two-link closed form)."""
    chain = PlanarChain(((0.0, -0.20), (0.0, -0.15)))
    q = np.array([0.7, -1.1])
    pts = chain.points(q)
    elbow = 0.20 * np.array([np.sin(q[0]), -np.cos(q[0])])
    tip = elbow + 0.15 * np.array([np.sin(q.sum()), -np.cos(q.sum())])
    assert pts.shape == (3, 2) and np.allclose(pts[0], 0) and np.allclose(pts[1], elbow, atol=1e-15)
    assert np.allclose(pts[2], tip, atol=1e-15) and np.allclose(pts[2], chain.tip(q), atol=1e-15)
