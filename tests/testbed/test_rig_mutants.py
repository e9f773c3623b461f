"""Rig's set-up and readouts against closed form and planted cases (issue 22, tools/mutants.py on
testbed/rig.py).  Each test names the defects it kills."""
import numpy as np
import pytest


def test_a_throw_without_a_side_strikes_towards_positive_theta(rig):
    """Kills throw_mallet's default side (+1, MalletThrow's default too) changed: the mallet flies
    along +tangent at the given speed from the striker's -tangent side, as side=+1 does."""
    rig.reset(0.2)
    rig.throw_mallet(2.0)
    a, v = rig.ids.mallet_qpos, rig.ids.mallet_dof
    q, qd = rig.data.qpos[a:a + 3].copy(), rig.data.qvel[v:v + 3].copy()
    np.testing.assert_allclose(qd, 2.0 * rig.tangent(0.2), rtol=0, atol=1e-12)
    rig.reset(0.2)
    rig.throw_mallet(2.0, 1.0)
    np.testing.assert_array_equal(rig.data.qpos[a:a + 3], q)
    np.testing.assert_array_equal(rig.data.qvel[v:v + 3], qd)
    assert np.dot(q - rig.data.xipos[rig.ids.pad_body], rig.tangent(0.2)) < 0  # it starts behind the striker


def test_a_thrown_mallet_does_not_spin(rig):
    """Kills the thrown mallet's angular velocity set to 1 rad/s instead of 0 (MalletThrow: it
    moves at speed along the tangent, a translation), even after a spinning flight before."""
    v = rig.ids.mallet_dof
    rig.data.qvel[v + 3:v + 6] = (3.0, -2.0, 1.0)
    rig.throw_mallet(1.5, -1.0)
    np.testing.assert_array_equal(rig.data.qvel[v + 3:v + 6], 0.0)
    assert np.linalg.norm(rig.data.qvel[v:v + 3]) == pytest.approx(1.5, rel=1e-12)


def test_reset_without_an_angle_is_the_hanging_rest(rig):
    """Kills reset()'s default angle 0 changed (to +-1 rad): the load hangs at theta = 0 at rest
    with the motor where the spring holds no gravity torque (sin 0 = 0)."""
    rig.reset(0.7, theta_dot=1.0)
    rig.reset()
    assert rig.theta() == 0.0 and rig.theta_dot() == 0.0
    assert rig.theta_motor() == 0.0 and rig.spring_torque() == 0.0
